"""The study's markdown report: success rates with intervals, the tests beside the
paper's, what each method did, the variants and the sweeps.

:func:`report` reads a :class:`~cip_bt.study.results.StudyResult` or its plain form
(results.json), with the variants and sweeps to show beside it; :func:`folder_report`
reads all of them from a study's output folder (``results.json``,
``variants/NAME/results.json``, ``sweeps/NAME/sweep.json``), which is how
``docs/study/report.md`` is made.

The paper's findings (:data:`PAPER_MCNEMAR`, and the early presses in
:mod:`~cip_bt.study.report_mechanisms`) are here for the comparison alone: nothing that
runs a study reads them.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from cip_bt.study.report_extras import sweeps_section, variants_section
from cip_bt.study.report_mechanisms import (
    first_press,
    population_section,
    presses_section,
    switches,
    switches_section,
    thresholds_section,
)
from cip_bt.study.report_outcomes import (
    decision_states_section,
    effort_section,
    failures,
    failures_section,
)
from cip_bt.study.report_text import fmt_p, rate_cell, table
from cip_bt.study.results import StudyResult
from cip_bt.study.statistics import fewest_discordant

PAPER_MCNEMAR = {
    "reorientation": {"CIP vs SBP": (0.05, "CIP"), "CIP vs UIP": (0.001, "CIP")},
    "contact-sorting": {"CIP vs UIP": (0.001, "CIP"), "SBP vs UIP": (0.001, "SBP")},
}
"""The paper's significant McNemar post hocs (Sect. 6.5.1): per task and pair, the bound
its p-value lies below and the better method; a pair not listed was not reported
significant. For comparison only."""
PAPER_PARTICIPANTS = 21
"""The participants of the paper's study (Sect. 6.3), each of whom used every method."""
SIGNIFICANCE = 0.05
"""A Holm-adjusted p below this counts as a significant difference."""


def report(
    result: StudyResult | Mapping[str, Any],
    *,
    variants: Mapping[str, StudyResult | Mapping[str, Any]] | None = None,
    sweeps: Mapping[str, Mapping[str, Any]] | None = None,
) -> str:
    """The markdown report of a study (or its results.json read as a dict)."""
    result = _study(result)
    shown = {name: _study(v) for name, v in (variants or {}).items()}
    sections = (
        _header(result),
        _protocols(result),
        _successes(result),
        _tests(result),
        _against_the_paper(result),
        presses_section(result),
        switches_section(result),
        thresholds_section(result),
        population_section(result),
        decision_states_section(result),
        effort_section(result),
        failures_section(result),
        variants_section(result, shown),
        sweeps_section(sweeps or {}),
    )
    executions = sum(p.runs for p in result.programs)
    closing = [
        "",
        f"Wall time {result.seconds / 60:.1f} min for {executions} task executions.",
        "",
    ]
    return "\n".join([line for section in sections for line in section] + closing)


def folder_report(folder: str | Path) -> str:
    """The report of the study in ``folder`` with the variants and sweeps found there."""
    folder = Path(folder)
    data = json.loads((folder / "results.json").read_text())
    variants = {
        path.parent.name: json.loads(path.read_text())
        for path in sorted((folder / "variants").glob("*/results.json"))
    }
    sweeps = {
        path.parent.name: json.loads(path.read_text())
        for path in sorted((folder / "sweeps").glob("*/sweep.json"))
    }
    return report(data, variants=variants, sweeps=sweeps)


def _study(result: StudyResult | Mapping[str, Any]) -> StudyResult:
    return result if isinstance(result, StudyResult) else StudyResult.from_dict(result)


def _header(result: StudyResult) -> list[str]:
    config = result.config
    return [
        "# Simulated user study: CIP, SBP and UIP",
        "",
        f"{config.users} simulated users programmed {', '.join(config.tasks)} with "
        f"{', '.join(config.methods)} ({config.protocol} protocol); every program was then "
        f"executed {config.executions} times on each condition of its task with fresh "
        f"placements (seed {config.seed}). A program succeeds when every execution reaches "
        "the goal, judged by the scene's success check alone.",
        "",
        "How the users differ, what a UIP user sees, each method's protocol within the "
        "common budget, and SBP's entry point are documented in `cip_bt/study/users.py`, "
        "`perception.py`, `programming.py` (with `pressing.py`) and "
        "`cip_bt/teaching/sbp/entry.py`; every user's parameters are in "
        "results.json.",
    ]


def _protocols(result: StudyResult) -> list[str]:
    """Each method's protocol within the common budget, as this study ran it."""
    config, budget = result.config, result.config.budget
    paper = config.protocol == "paper"
    lines = [
        "",
        "## Protocols",
        "",
        f"Every user has the same allowance whatever the method: {budget.demonstrations} "
        f"demonstrations and {budget.executions} programming executions, run in rounds "
        "(one execution per condition, the other condition first); a user stops after "
        f"{budget.clean_rounds} clean rounds in a row (every condition visibly done: the "
        "scene's goal reached, the robot never stopped), when their patience (the rounds "
        f"they run at most, a user parameter{_patience(result)}) runs out, or when the "
        "budget does.",
        "",
        "- **CIP**: one demonstration; monitored executions in rounds; at every anomaly the "
        "user answers (extend, or refine where the running action would still put the "
        "object right).",
        "- **SBP**: one demonstration per condition up front; "
        + (
            "no checking (the paper's protocol)."
            if paper
            else "the user checks the pool "
            "in rounds and replaces the solution of a condition that failed."
        ),
        "- **UIP**: one demonstration; "
        + (
            "one execution of the other condition during which the user presses the "
            "button, and nothing else (the paper's protocol)."
            if paper
            else "executions "
            "in rounds, none monitored: the first one of the other condition with the "
            "finger on the button, the rest checks; after a failed check the next "
            "execution of that condition is again one with a press, at a later cue."
        ),
        "",
        "A UIP user presses at a visible event (a cue: the hand reaches the object, the "
        "fingers close, the object is lifted, the arm heads for the target, the arm "
        f"lowers; a retry may wait for the set-down) plus a reaction time ({_reaction()}), "
        "never from what the robot senses. Evaluations of UIP programs "
        "are not monitored either; CIP's and SBP's are (SBP switches at anomalies).",
    ]
    changed = _settings(config)
    if changed:
        lines += ["", "Settings that differ from the default study: " + "; ".join(changed) + "."]
    return lines


def _reaction() -> str:
    """The reaction-time distribution, as perception.py draws it."""
    from cip_bt.study.perception import REACTION_TIME

    return f"{REACTION_TIME.describe()} s"


def _patience(result: StudyResult) -> str:
    values = [u["patience"] for u in result.users if "patience" in u]
    return f": {min(values)} to {max(values)} here" if values else ""


def _settings(config: Any) -> list[str]:
    out = []
    if not config.threshold_floor:
        out.append("thresholds of pure Eq. 3-4 (no floor)")
    if config.exclude_visited:
        out.append("SBP excludes visited solutions")
    if config.sbp_noise_floor_scale != 1.0:
        out.append(f"SBP's noise floor x {config.sbp_noise_floor_scale:g}")
    if config.spacing is not None:
        out.append(f"targets {100 * config.spacing:.0f} cm apart")
    if config.consecutive != 30:
        out.append(f"e = {config.consecutive}")
    if abs(config.alpha - 1 / 3) > 1e-12:
        out.append(f"alpha = {config.alpha:.3g}")
    if config.press_offset is not None:
        out.append(f"UIP presses imposed at t_sense {config.press_offset:+g} s")
    out += [f"every user's {name} = {value}" for name, value in config.fixed]
    return out


def _successes(result: StudyResult) -> list[str]:
    successes = result.successes()
    rows = [
        [task, *(rate_cell(successes[task][m]) for m in result.config.methods)]
        for task in result.config.tasks
    ]
    return [
        "",
        "## Successful programs",
        "",
        "Rate (successful/programs; 95 % Wilson interval in %).",
        "",
        *table(["task", *result.config.methods], rows),
        "",
        "![success rates](success_rates.png)",
    ]


def _tests(result: StudyResult) -> list[str]:
    lines = ["", "## Tests (Sect. 6.1.4) beside the paper's", ""]
    rows = []
    for task, test in result.tests().items():
        lines.append(f"- **{task}**: Cochran's Q = {test['cochran_q']:.2f}, p {fmt_p(test['p'])}")
        for pair, values in test["mcnemar"].items():
            counts = " / ".join(str(v) for k, v in values.items() if k.startswith("only"))
            paper = PAPER_MCNEMAR.get(task, {}).get(pair)
            rows.append(
                [
                    task,
                    pair,
                    counts,
                    fmt_p(values["p"]),
                    fmt_p(values["p_holm"]),
                    f"{_paper_p(paper[0])} ({paper[1]} better)"
                    if paper
                    else "not reported significant",
                ]
            )
    head = ["task", "McNemar", "only first / only second", "p", "p (Holm)", "the paper"]
    return lines + ["", *table(head, rows), "", *_h11_note()]


def _h11_note() -> list[str]:
    return [
        "The paper's text marks H1.1 (CIP programs are more often successful than SBP's) "
        "as not holding for task 1 and holding for task 2, while the significant SBP vs "
        "CIP difference it reports is in task 1, and its explanation (SBP needs the "
        "precise entry point in task 1) also points to task 1. The text contradicts itself; "
        "we read the marks as swapped: H1.1 holds for task 1 (reorientation) and not for "
        "task 2, which is how the table above states the paper's finding.",
    ]


def _paper_p(bound: float) -> str:
    return "p < " + f"{bound:g}".replace("0.", ".", 1)


def _implied(bound: float) -> str:
    """What a significant McNemar difference at ``bound`` says about the paper's rates."""
    count = fewest_discordant(bound)
    return (
        f"{_paper_p(bound)} needs at least {count} of its {PAPER_PARTICIPANTS} participants "
        f"successful with the better method only, so rates at least "
        f"{100 * count / PAPER_PARTICIPANTS:.0f} points apart"
    )


def _against_the_paper(result: StudyResult) -> list[str]:
    """Each pairwise finding of the paper beside ours; departures told from figures."""
    bounds = sorted({b for pairs in PAPER_MCNEMAR.values() for b, _ in pairs.values()})
    lines = [
        "",
        "## Against the paper, point by point",
        "",
        "What the paper's significant differences imply for its rates (under the exact "
        "McNemar test used here, which puts every discordant pair on one side at best): "
        + "; ".join(_implied(b) for b in reversed(bounds))
        + ". A pair not reported significant fell short of that, by its count or its split.",
        "",
    ]
    tests = result.tests()
    for task in result.config.tasks:
        for pair, values in tests[task]["mcnemar"].items():
            lines.append(_point(result, task, pair, values))
    return lines


def _point(result: StudyResult, task: str, pair: str, values: Mapping[str, Any]) -> str:
    a, b = pair.split(" vs ")
    only_a, only_b = values[f"only {a}"], values[f"only {b}"]
    ours = None
    if values["p_holm"] < SIGNIFICANCE:
        ours = a if only_a > only_b else b
    paper = PAPER_MCNEMAR.get(task, {}).get(pair)
    said = f"{paper[1]} better ({_paper_p(paper[0])})" if paper else "no significant difference"
    found = f"{ours} better" if ours else "no significant difference"
    rates = result.success_rates()[task]
    line = (
        f"- **{task}, {pair}**: the paper: {said}; here: {found} "
        f"({only_a} / {only_b}, Holm p {fmt_p(values['p_holm'])}; "
        f"{100 * rates[a]:.0f} % vs {100 * rates[b]:.0f} %)"
    )
    if (paper[1] if paper else None) == ours:
        return line + ": as the paper."
    return line + ": a departure. " + " ".join(_account(result, task, m) for m in (a, b))


def _account(result: StudyResult, task: str, method: str) -> str:
    """A method's failures on a task, in figures."""
    programs = [p for p in result.programs if p.task == task and p.method == method]
    reasons = failures(result, task, method)
    failed = sum(not p.success for p in programs)
    text = f"{method} failed {failed} of {len(programs)}"
    if reasons:
        text += " (" + "; ".join(f"{n} x {r}" for r, n in reasons.most_common(3)) + ")"
    if method == "UIP":
        text += "; " + _uip_account(programs)
    if method == "SBP":
        found = [s for p in programs for s in switches(p)]
        holding = sum(s.entry_phase == "holding" for s in found)
        text += f"; {holding} of {len(found)} switches entered a state that holds the object"
    return text + "."


def _uip_account(programs: list[Any]) -> str:
    """How early UIP's first presses came, and what one press alone achieved."""
    firsts = [(p, first_press(p)) for p in programs]
    early = [p for p, f in firsts if f and f.get("early")]
    text = (
        f"{len(early)} first presses came before t_sense, "
        f"{sum(p.success for p in early)} of those programs succeeded"
    )
    single = [(p, f) for p, f in firsts if f and _presses(p) == 1 and p.success]
    text += f"; {len(single)} programs succeeded with their first press alone"
    ahead = [-f["offset_s"] for _, f in single if f.get("early")]
    if ahead:
        text += f", {len(ahead)} of them pressed before t_sense, by at most {max(ahead):.2f} s"
    return text


def _presses(program: Any) -> int:
    return sum(bool(r.get("pressed")) for r in program.details.get("presses", []))
