"""The study's markdown report: success rates, tests, decision states, effort, and why.

:func:`report` reads a :class:`~cip_bt.study.results.StudyResult` or its plain form
(results.json); the figures of SBP's switches come as :class:`~cip_bt.study.switches.Switch`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from typing import Any

import numpy as np

from cip_bt.study.results import ProgramResult, StudyResult
from cip_bt.study.switches import Switch

PAPER_FINDING = (
    "only programs made with CIP reliably solved both tasks; UIP failed often on both; "
    "SBP failed mainly on task 1 (Reorientation), by entering the alternative solution "
    "at a wrong step"
)
PAPER_EXPECTATION = {
    ("reorientation", "CIP"): "high",
    ("reorientation", "SBP"): "low",
    ("reorientation", "UIP"): "low",
    ("contact-sorting", "CIP"): "high",
    ("contact-sorting", "SBP"): "high",
    ("contact-sorting", "UIP"): "low",
}
"""The paper's finding (Sect. 6.5.1, 6.6.1) as expectations: high means reliably
solved, low means failing often."""
HIGH = 0.8
"""A success rate at or above this counts as reliably solved."""
TURN_WORTH_TELLING_DEG = 10.0
"""SBP's switches are told in turns only when the alternative turns more than this."""


def report(result: StudyResult | Mapping[str, Any]) -> str:
    """The markdown report of a study, or of its results.json read as a dict."""
    if not isinstance(result, StudyResult):
        result = StudyResult.from_dict(result)
    sections = (
        _successes(result),
        _tests(result),
        _decision_states(result),
        _effort(result),
        _failure_reasons(result),
        _presses(result),
        _against_the_paper(result),
    )
    executions = sum(p.runs for p in result.programs)
    closing = [
        "",
        "Every outcome comes from the mechanisms: the decision a state made, the entry "
        "step a switch chose, or the anomaly that stopped an execution; nothing is set "
        "per task or method.",
        "",
        f"Wall time {result.seconds / 60:.1f} min for {executions} task executions.",
        "",
    ]
    return "\n".join([line for section in sections for line in section] + closing)


def _fmt_p(p: float) -> str:
    return "< .001" if p < 0.001 else f"{p:.3f}"


def _successes(result: StudyResult) -> list[str]:
    config = result.config
    rates = result.success_rates()
    lines = [
        "# Simulated user study: CIP, SBP and UIP",
        "",
        f"{config.users} simulated users programmed {', '.join(config.tasks)} with "
        f"{', '.join(config.methods)}; every program was executed {config.executions} "
        f"times on each condition of its task with fresh placements (seed {config.seed}). "
        "A program succeeds when every execution reaches the goal, judged by the scene's "
        "success check alone.",
        "",
        "## Successful programs",
        "",
        "| task | " + " | ".join(config.methods) + " |",
        "|---|" + "---|" * len(config.methods),
    ]
    for task in config.tasks:
        cells = " | ".join(f"{100 * rates[task][m]:.0f} %" for m in config.methods)
        lines.append(f"| {task} | {cells} |")
    return lines + ["", "![success rates](success_rates.png)"]


def _tests(result: StudyResult) -> list[str]:
    lines = ["", "## Tests (Sect. 6.1.4)", ""]
    for task, test in result.tests().items():
        lines.append(f"- **{task}**: Cochran's Q = {test['cochran_q']:.2f}, p {_fmt_p(test['p'])}")
        for pair, values in test["mcnemar"].items():
            counts = ", ".join(f"{k}: {v}" for k, v in values.items() if k != "p")
            lines.append(f"  - McNemar {pair}: {counts}; p {_fmt_p(values['p'])}")
    return lines


def _cm(value: float | None) -> str:
    return f"{100 * value:.1f} cm" if value is not None else "-"


def _decision_states(result: StudyResult) -> list[str]:
    lines = [
        "",
        "## Where decision states went (Sect. 6.5.1, Fig. 15)",
        "",
        "Ground truth: the mean end-effector position of the decision states of all "
        "successful CIP and UIP programs of a task.",
        "",
        "| task | method | decision states | mean distance | median distance |",
        "|---|---|---|---|---|",
    ]
    for task, entry in result.decision_state_errors().items():
        for method, values in entry["methods"].items():
            n = len(values["distances_m"])
            lines.append(
                f"| {task} | {method} | {n} | {_cm(values['mean_m'])} | {_cm(values['median_m'])} |"
            )
    return lines + ["", "![decision states](decision_states.png)"]


def _effort(result: StudyResult) -> list[str]:
    lines = [
        "",
        "## Effort per program",
        "",
        "| task | method | demonstrations | interactions | programming runs |",
        "|---|---|---|---|---|",
    ]
    for task, methods in result.effort().items():
        for method, values in methods.items():
            lines.append(
                f"| {task} | {method} | {values['demonstrations']:.1f} | "
                f"{values['interactions']:.1f} | {values['programming_runs']:.1f} |"
            )
    return lines


def _failure_reasons(result: StudyResult) -> list[str]:
    lines = ["", "## Why programs failed", ""]
    for task in result.config.tasks:
        for method in result.config.methods:
            reasons = _failures(result, task, method)
            if not reasons:
                continue
            lines.append(f"- **{task}, {method}** ({sum(reasons.values())} failed):")
            for reason, count in reasons.most_common():
                lines.append(f"  - {count} x {reason}")
    return lines


def _presses(result: StudyResult) -> list[str]:
    uip = [p for p in result.programs if p.method == "UIP" and p.details]
    if not uip:
        return []
    lines = ["", "## UIP: when users pressed the button", ""]
    for task in result.config.tasks:
        ps = [p for p in uip if p.task == task]
        if not ps:
            continue
        early = [p for p in ps if p.details.get("early")]
        ok_early = sum(p.success for p in early)
        late = [p for p in ps if not p.details.get("early")]
        ok_late = sum(p.success for p in late)
        lines.append(
            f"- **{task}**: {len(early)} of {len(ps)} pressed before the robot could "
            f"sense the new condition ({ok_early} of them succeeded); {len(late)} after "
            f"({ok_late} succeeded)."
        )
    return lines


def _against_the_paper(result: StudyResult) -> list[str]:
    rates = result.success_rates()
    lines = ["", "## Against the paper", "", f"The paper found that {PAPER_FINDING}.", ""]
    for task in result.config.tasks:
        for method in result.config.methods:
            expected = PAPER_EXPECTATION.get((task, method))
            rate = rates[task][method]
            measured = "high" if rate >= HIGH else "low"
            line = f"- {task}, {method}: {100 * rate:.0f} %"
            if expected is None:
                lines.append(line + " (the paper has no figure for this)")
            elif expected == measured:
                lines.append(line + f", as the paper found ({expected})")
            else:
                lines.append(
                    line
                    + f": a departure (the paper: {expected}). "
                    + _departure(result, task, method, expected)
                )
    return lines


def _switches(execution: Mapping[str, Any]) -> list[Switch]:
    """The switches of one SBP execution, as results.json keeps them."""
    return [Switch.from_dict(t) for t in execution.get("transitions", [])]


def _failures(result: StudyResult, task: str, method: str) -> Counter:
    """Why the failed programs of one task and method failed, as counted reasons."""
    reasons: Counter = Counter()
    for program in result.programs:
        if program.task != task or program.method != method or program.success:
            continue
        if program.error and not program.executions:
            reasons[f"programming stopped: {program.error.split(':')[0]}"] += 1
            continue
        failed = [e for e in program.executions if not e["success"]]
        for execution in failed[:1]:
            reasons[_why(program, execution)] += 1
    return reasons


def _why(program: ProgramResult, execution: Mapping[str, Any]) -> str:
    condition = execution["condition"]
    if program.method == "SBP":
        switches = _switches(execution)
        if not switches:
            reason = execution.get("reason") or "no anomaly"
            return f"{condition}: no switch to the other solution ({reason})"
        return f"{condition}: entered the alternative in its phase '{switches[0].entry_phase}'" + (
            f", then {execution['reason']}" if execution.get("reason") else ""
        )
    path = "-".join(execution.get("path") or []) or "no decision"
    anomaly = execution.get("anomaly")
    if program.method == "UIP":
        early = program.details.get("early")
        when = "before" if early else "after"
        base = f"{condition}: pressed {when} the robot could sense it; chose {path}"
    else:
        base = f"{condition}: chose {path}"
    return base + (f", {anomaly} anomaly" if anomaly else ", goal missed")


def _departure(result: StudyResult, task: str, method: str, expected: str) -> str:
    """Why a measured rate differs from the paper's, from what the programs did."""
    programs = [p for p in result.programs if p.task == task and p.method == method]
    if expected == "high":
        reasons = _failures(result, task, method)
        listed = "; ".join(f"{n} x {r}" for r, n in reasons.most_common())
        extra = " " + _sbp_switches(programs) if method == "SBP" else ""
        return f"The failed programs: {listed}.{extra}"
    if method == "SBP":
        return _sbp_switches(programs)
    if method == "UIP":
        late = [p for p in programs if not p.details.get("early")]
        return (
            f"{len(late)} of {len(programs)} simulated users pressed after the robot could "
            "sense the new condition, and those programs decide on a sensed difference."
        )
    return "See the failure reasons above."


def _sbp_switches(programs: list[ProgramResult]) -> str:
    """What SBP's switches did, in figures: entry phases, turns, near or uncertain."""
    switches = [s for p in programs for e in p.executions for s in _switches(e)]
    if not switches:
        return "No execution switched solutions."
    phases = Counter(s.entry_phase for s in switches)
    described = ", ".join(f"{n} times in its phase '{p}'" for p, n in phases.most_common())
    text = f"The switches entered the alternative solution {described}."
    total = float(np.nanmedian([s.turn_total_deg for s in switches]))
    if total >= TURN_WORTH_TELLING_DEG:
        turn = float(np.median([s.turn_done_deg for s in switches]))
        text += (
            f" At the entry its hand had turned by {turn:.0f} degrees (median) since its "
            f"grasp, of the {total:.0f} degrees it turns while holding"
            + (", so the turn was still ahead" if turn < TURN_WORTH_TELLING_DEG else "")
            + "."
        )
    entry_m = np.nanmedian([s.entry_distance_m for s in switches])
    entry_d = np.nanmedian([s.entry_mahalanobis for s in switches])
    nearest_m = np.nanmedian([_known(s.nearest_holding_m) for s in switches])
    nearest_d = np.nanmedian([_known(s.nearest_holding_mahalanobis) for s in switches])
    text += (
        " Median distances from the measured position: to the entry state "
        f"{100 * entry_m:.1f} cm (Mahalanobis {entry_d:.0f}), "
        f"to the alternative's nearest state while holding the object "
        f"{100 * nearest_m:.1f} cm (Mahalanobis {nearest_d:.0f})."
    )
    if entry_m > nearest_m + 0.02:
        text += (
            " The entry lay further away than a state that holds the object, but where "
            "the alternative's spread is wide: the Mahalanobis distance favours uncertain "
            "states, the perceptual aliasing of Sect. 6.6.1."
        )
    else:
        text += " The nearest state in Mahalanobis distance was also a near one."
    return text


def _known(value: float | None) -> float:
    """NaN for a figure that is not known, so that medians pass over it."""
    return np.nan if value is None else value
