"""The report's sections on UIP: when users pressed, by their belief and against what they
could see, against t_sense and against the paper's early presses; and the uip-belief
sweep, the share of users who believe the robot tells what they see.

The paper's early presses (:data:`~cip_bt.study.report_paper.PAPER_EARLY`) appear only
as the comparison they are: what probability this study's press model gives them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cip_bt.study.report_paper import PAPER_EARLY
from cip_bt.study.report_text import median, table
from cip_bt.study.results import ProgramResult, StudyResult, before_close, first_press

Firsts = list[tuple[ProgramResult, dict[str, Any]]]
"""UIP programs with their first press."""


def presses_section(result: StudyResult) -> list[str]:
    """When UIP users pressed, against what they saw and against t_sense."""
    if "UIP" not in result.config.methods:
        return []
    lines = ["", "## UIP: when users pressed the button", ""]
    lines.append(
        "Each user presses at the cue of their belief (when the robot can tell the "
        "conditions apart: sight, the difference in their view; touch, the robot "
        "touching what differs; lift; place, the arm lowering to put the object down) "
        "plus a reaction time. Offsets are press tick minus t_sense (the tick at which a "
        "monitored execution of the same placement, unseen, first crossed a threshold), "
        "in seconds. t_sense is the monitor's view (e steps over a threshold that the "
        "training spread widens); a decision state compares measured values with its "
        "branches' first mean samples in units of the sensor resolution, so a press "
        "somewhat before t_sense can still give a decision that tells the conditions "
        "apart (the uip-press sweep measures how far)."
    )
    for task in result.config.tasks:
        lines += ["", f"### {task}", ""] + _presses_of(result, task)
    return lines + ["", "![UIP presses](uip_presses.png)"]


def _firsts(result: StudyResult, task: str) -> Firsts:
    programs = [p for p in result.programs if p.task == task and p.method == "UIP"]
    return [(p, f) for p in programs for f in [first_press(p)] if f is not None]


def _presses_of(result: StudyResult, task: str) -> list[str]:
    programs = [p for p in result.programs if p.task == task and p.method == "UIP"]
    made = _firsts(result, task)
    rows = []
    for belief in sorted({f.get("belief", "-") for _, f in made}):
        group = [(p, f) for p, f in made if f.get("belief", "-") == belief]
        rows.append(
            [
                belief,
                len(group),
                sum(_seen_at_start(f) for _, f in group),
                sum(before_close(f) for _, f in group),
                sum(bool(f.get("early")) for _, f in group),
                _signed(median(f.get("offset_s") for _, f in group)),
                sum(p.success for p, _ in group),
            ]
        )
    head = [
        "belief",
        "users",
        "difference in sight from the start",
        "first press before closing",
        "before t_sense",
        "median offset [s]",
        "programs succeeded",
    ]
    lines = ["First presses by belief:", "", *table(head, rows), ""]
    lines += _early_lines(task, made)
    early = [p for p, f in made if f.get("early")]
    late = [p for p, f in made if f.get("early") is False]
    unsensed = [p for p, f in made if "early" not in f]
    retried = [p for p in programs if _pressed(p) > 1]
    lines.append(
        f"- Programs whose first press came before t_sense: {sum(p.success for p in early)} "
        f"of {len(early)} succeeded; after it: {sum(p.success for p in late)} of {len(late)}; "
        f"without a t_sense (the unseen monitored execution of that placement sensed "
        f"nothing): {sum(p.success for p in unsensed)} of {len(unsensed)}."
    )
    lines.append(
        f"- Users who pressed again after a failed check: {len(retried)} "
        f"({sum(p.success for p in retried)} of their programs succeeded); users who never "
        f"pressed: {len(programs) - len(made)}."
    )
    return lines


def _pressed(program: ProgramResult) -> int:
    return sum(bool(r.get("pressed")) for r in program.details.get("presses", []))


def _seen_at_start(press: Mapping[str, Any]) -> bool:
    """Was what differs in the user's sight at the first view of the execution?"""
    return press.get("cue_ticks", {}).get("seen") == 0


def _signed(value: float) -> str:
    return "-" if not np.isfinite(value) else f"{value:+.2f}"


def early_count(task: str, made: Firsts) -> tuple[int, str]:
    """How many first presses came as early as the paper's measure for ``task`` says."""
    measure = PAPER_EARLY[task][2]
    if measure == "close":
        return sum(before_close(f) for _, f in made), "before the fingers were seen to close"
    return sum(bool(f.get("early")) for _, f in made), "before t_sense"


def _early_lines(task: str, made: Firsts) -> list[str]:
    """Our early presses beside the paper's, and the paper's count's probability here."""
    if task not in PAPER_EARLY or not made:
        return []
    count, of, _, words = PAPER_EARLY[task]
    ours, what = early_count(task, made)
    share = ours / len(made)
    return [
        f"- First presses {what}: {ours} of {len(made)}. The paper: {count} of {of} "
        f"participants {words} (a comparison only: no simulated user is told when to "
        f"press). Were each of {of} participants this early with probability "
        f"{share:.2f}, as here, {count} or more of them would be with probability "
        f"{_tail(count, of, share)} (binomial)."
    ]


def _tail(count: int, of: int, share: float) -> str:
    """P(X >= count) for X binomial(of, share), as a short number."""
    from scipy.stats import binom

    p = float(binom.sf(count - 1, of, share))
    return f"{p:.2g}" if p >= 1e-3 else f"{p:.1e}"


def belief_sweep_section(data: Mapping[str, Any] | None) -> list[str]:
    """The uip-belief sweep: early first presses and success against the share of sight
    believers, beside the paper's early shares."""
    if not data:
        return []
    lines = [
        "",
        "### How many believe the robot tells what they see (the uip-belief sweep)",
        "",
        f"The share of users who believe the robot can tell the conditions apart as soon "
        f"as they can see them, the other beliefs sharing the rest equally (the default "
        f"study: 1/4 each, no belief preferred); {data['users']} users, "
        f"{data['executions']} executions per condition, {data['protocol']} protocol (one "
        f"press, no retry). The paper's early shares are marked on the figure as a "
        f"comparison: no simulated user is told when to press.",
        "",
    ]
    rows = []
    for point in data["points"]:
        presses = point.get("first_presses", {})
        row = [f"{point['value']:.2f}"]
        for task in ("reorientation", "contact-sorting"):
            counts = presses.get(task)
            key = "before_close" if PAPER_EARLY[task][2] == "close" else "before_t_sense"
            row.append(f"{counts[key]}/{counts['n']}" if counts else "-")
            cell = point["successes"].get(task, {}).get("UIP")
            row.append(f"{cell['successes']}/{cell['programs']}" if cell else "-")
        rows.append(row)
    head = [
        "sight share",
        "reorientation: before closing",
        "UIP succeeded",
        "contact-sorting: before t_sense",
        "UIP succeeded",
    ]
    marks = ", ".join(f"{t} {c}/{n} {PAPER_EARLY[t][3]}" for t, (c, n, _, _) in PAPER_EARLY.items())
    return lines + table(head, rows) + [
        "",
        f"The paper: {marks}.",
        "",
        "![uip-belief](uip_belief.png)",
    ]
