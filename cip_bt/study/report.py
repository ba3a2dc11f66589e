"""The study's markdown report: success rates with intervals, each protocol's tests
beside the paper's, what each method did, the variants, the sweeps, and how the study
reproduces.

:func:`report` reads a :class:`~cip_bt.study.results.StudyResult` or its plain form
(results.json), with the variants, sweeps and check to show beside it;
:func:`folder_report` reads all of them from a study's output folder (``results.json``,
``variants/NAME/results.json``, ``sweeps/NAME/sweep.json``, ``check.json``), which is how
``docs/study/report.md`` is made.

The paper's findings (:mod:`~cip_bt.study.report_paper`) are here for the comparison
alone: nothing that runs a study reads them.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from cip_bt.study.config import SWEEP_NAMES
from cip_bt.study.report_extras import not_run_section, sweeps_section, variants_section
from cip_bt.study.report_mechanisms import population_section, thresholds_section
from cip_bt.study.report_outcomes import (
    decision_states_section,
    effort_section,
    failures_section,
)
from cip_bt.study.report_protocols import protocols_section
from cip_bt.study.report_repro import environment_section, size_section
from cip_bt.study.report_sbp import arrivals_section, demonstrations_line, switches_section
from cip_bt.study.report_text import rate_cell, table
from cip_bt.study.report_uip import belief_sweep_section, presses_section
from cip_bt.study.results import StudyResult

PROTOCOL_VARIANTS = {"paper": "paper", "paper-63": "paper, 63 users"}
"""Variants that run another protocol (by folder name), and their label beside the
default's: the report tests them protocol by protocol, not as a change of the default."""


def report(
    result: StudyResult | Mapping[str, Any],
    *,
    variants: Mapping[str, StudyResult | Mapping[str, Any]] | None = None,
    sweeps: Mapping[str, Mapping[str, Any]] | None = None,
    check: Mapping[str, Any] | None = None,
) -> str:
    """The markdown report of a study (or its results.json read as a dict)."""
    result = _study(result)
    shown = {name: _study(v) for name, v in (variants or {}).items()}
    sweeps = sweeps or {}
    protocols = [(f"{result.config.protocol} ({result.config.users} users)", result)]
    protocols += [
        (f"{label} ({shown[name].config.users} users)", shown[name])
        for name, label in PROTOCOL_VARIANTS.items()
        if name in shown
    ]
    changed = {k: v for k, v in shown.items() if k not in PROTOCOL_VARIANTS}
    sections = (
        _header(result),
        _protocols(result),
        _successes(result),
        protocols_section(protocols),
        presses_section(result),
        belief_sweep_section(sweeps.get("uip-belief")),
        switches_section(result),
        arrivals_section(result),
        demonstrations_line(result),
        thresholds_section(result),
        population_section(result),
        decision_states_section(result),
        effort_section(result),
        failures_section(result),
        variants_section(result, changed),
        sweeps_section({k: v for k, v in sweeps.items() if k != "uip-belief"}),
        not_run_section(shown, sweeps, list(SWEEP_NAMES)) if shown or sweeps else [],
        environment_section(result, check),
        size_section(protocols) if len(protocols) > 1 else [],
    )
    executions = sum(p.runs for p in result.programs)
    closing = [
        "",
        f"Wall time {result.seconds / 60:.1f} min for {executions} task executions.",
        "",
    ]
    return "\n".join([line for section in sections for line in section] + closing)


def folder_report(folder: str | Path) -> str:
    """The report of the study in ``folder`` with the variants, sweeps and check found
    there."""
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
    check_path = folder / "check.json"
    check = json.loads(check_path.read_text()) if check_path.exists() else None
    return report(data, variants=variants, sweeps=sweeps, check=check)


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
    """Each method's protocol, as this study ran it."""
    config = result.config
    lines = ["", "## Protocols", ""]
    lines += _paper_protocol() if config.protocol == "paper" else _equal_protocol(result)
    lines += [
        "",
        "A UIP user presses at the visible event (a cue) where they believe the robot can "
        "tell the conditions apart: when they can see what differs (the turned block, "
        "the block on target I; from their own viewpoint, so the arm may hide it), when "
        "the robot touches it, when it lifts the object, or when it lowers it to put it "
        f"down (a user parameter); plus a reaction time ({_reaction()}); never from what "
        "the robot senses. Evaluations of UIP programs are not monitored either; CIP's "
        "and SBP's are (SBP switches at anomalies). Every evaluation runs with the user "
        "absent: nobody answers an anomaly or presses a button then.",
    ]
    changed = _settings(config)
    if changed:
        lines += ["", "Settings that differ from the default study: " + "; ".join(changed) + "."]
    return lines


def _equal_protocol(result: StudyResult) -> list[str]:
    budget = result.config.budget
    return [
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
        "- **SBP**: each condition's solution up front, from the user's several "
        "demonstrations of it; the user checks the pool in rounds and replaces the "
        "solution of a condition that failed with as many new demonstrations.",
        "- **UIP**: one demonstration; executions in rounds, none monitored: the first one "
        "of the other condition with the finger on the button, the rest checks; after a "
        "failed check the next execution of that condition is again one with a press, at "
        "the next cue after the user's in the check they watched.",
    ]


def _paper_protocol() -> list[str]:
    return [
        "The paper's protocols: each method as the paper's participants used it, with no "
        "check and no retry.",
        "",
        "- **CIP**: one demonstration; one monitored execution of the other condition, "
        "at whose anomaly the user answers.",
        "- **SBP**: each condition's solution from the user's several demonstrations of "
        "it; no checking.",
        "- **UIP**: one demonstration; one execution of the other condition during which "
        "the user presses the button, and nothing else.",
    ]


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
    if config.sight_share is not None:
        out.append(f"a share {config.sight_share:g} of users believes in sight")
    if config.sbp_timeout is not None:
        out.append(f"SBP's switches may take {config.sbp_timeout:g} s to arrive")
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


