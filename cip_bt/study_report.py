"""The study's plots (like Figs. 14 and 15 of the paper) and its markdown report."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from cip_bt.study import StudyResult

_COLOURS = {"CIP": "tab:green", "SBP": "tab:blue", "UIP": "tab:orange"}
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


def _save(figure: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(figure)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    return path


def plot_success(result: StudyResult, path: str | Path) -> Path:
    """Success rate per task and method, as bars (Fig. 14)."""
    rates = result.success_rates()
    methods = result.config.methods
    tasks = result.config.tasks
    figure = Figure(figsize=(6.5, 3.6))
    ax = figure.subplots()
    width = 0.8 / len(methods)
    for k, method in enumerate(methods):
        xs = np.arange(len(tasks)) + (k - (len(methods) - 1) / 2) * width
        values = [100 * rates[t][method] for t in tasks]
        bars = ax.bar(xs, values, width, label=method, color=_COLOURS.get(method))
        for bar, value in zip(bars, values, strict=True):
            ax.text(
                bar.get_x() + bar.get_width() / 2,
                value + 1,
                f"{value:.0f}",
                ha="center",
                va="bottom",
                fontsize=8,
            )
    ax.set_xticks(np.arange(len(tasks)), [t.replace("-", " ") for t in tasks])
    ax.set_ylabel("successful programs [%]")
    ax.set_ylim(0, 110)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(
        f"{result.config.users} simulated users, "
        f"{result.config.executions} executions per condition"
    )
    return _save(figure, Path(path))


def plot_decision_states(result: StudyResult, path: str | Path) -> Path:
    """Distances of decision states to the ground truth per task and method (Fig. 15)."""
    from scipy.stats import gaussian_kde

    errors = result.decision_state_errors()
    tasks = result.config.tasks
    methods = [m for m in ("CIP", "UIP") if m in result.config.methods]
    figure = Figure(figsize=(7.0, 2.4 * len(tasks) + 0.4))
    axes = figure.subplots(len(tasks), max(1, len(methods)), squeeze=False)
    for row, task in enumerate(tasks):
        for col, method in enumerate(methods):
            ax = axes[row, col]
            cm = 100 * np.array(errors[task]["methods"][method]["distances_m"])
            if len(cm) >= 2 and np.ptp(cm) > 0:
                grid = np.linspace(0, max(cm.max() * 1.2, 1.0), 200)
                ax.plot(grid, gaussian_kde(cm)(grid), color="tab:blue")
            ax.plot(cm, np.zeros_like(cm), "|", color="tab:green", markersize=14)
            ax.set_title(f"{task}: {method}", fontsize=9)
            ax.set_xlabel("distance to ground truth [cm]", fontsize=8)
            ax.set_ylabel("density", fontsize=8)
    return _save(figure, Path(path))


def _fmt_p(p: float) -> str:
    return "< .001" if p < 0.001 else f"{p:.3f}"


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


def _why(program, execution: dict[str, Any]) -> str:
    condition = execution["condition"]
    if program.method == "SBP":
        transitions = execution.get("transitions", [])
        if not transitions:
            reason = execution.get("reason") or "no anomaly"
            return f"{condition}: no switch to the other solution ({reason})"
        t = transitions[0]
        phase = t.get("entry_phase", "?")
        return f"{condition}: entered the alternative in its phase '{phase}'" + (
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


def _sbp_switches(programs) -> str:
    """What SBP's switches did, in figures: entry phases, turns, near or uncertain."""
    phases: Counter = Counter()
    turns, totals, entry_m, nearest_m, entry_d, nearest_d = [], [], [], [], [], []
    for program in programs:
        for execution in program.executions:
            for t in execution.get("transitions", []):
                phases[t.get("entry_phase", "?")] += 1
                turns.append(t.get("turn_done_deg", 0.0))
                totals.append(t.get("turn_total_deg", np.nan))
                entry_m.append(t.get("entry_distance_m", np.nan))
                entry_d.append(t.get("entry_mahalanobis", np.nan))
                nearest_m.append(t.get("nearest_holding_m", np.nan))
                nearest_d.append(t.get("nearest_holding_mahalanobis", np.nan))
    if not turns:
        return "No execution switched solutions."
    described = ", ".join(f"{n} times in its phase '{p}'" for p, n in phases.most_common())
    text = f"The switches entered the alternative solution {described}."
    total = float(np.nanmedian(totals)) if np.isfinite(totals).any() else np.nan
    if not total < TURN_WORTH_TELLING_DEG:  # NaN (older results) tells the turn too
        turn = float(np.median(turns))
        text += (
            f" At the entry its hand had turned by {turn:.0f} degrees (median) since its grasp"
            + (f", of the {total:.0f} degrees it turns while holding" if np.isfinite(total) else "")
            + (", so the turn was still ahead" if turn < TURN_WORTH_TELLING_DEG else "")
            + "."
        )
    text += (
        " Median distances from the measured position: to the entry state "
        f"{100 * np.nanmedian(entry_m):.1f} cm (Mahalanobis {np.nanmedian(entry_d):.0f}), "
        f"to the alternative's nearest state while holding the object "
        f"{100 * np.nanmedian(nearest_m):.1f} cm (Mahalanobis {np.nanmedian(nearest_d):.0f})."
    )
    if np.nanmedian(entry_m) > np.nanmedian(nearest_m) + 0.02:
        text += (
            " The entry lay further away than a state that holds the object, but where "
            "the alternative's spread is wide: the Mahalanobis distance favours uncertain "
            "states, the perceptual aliasing of Sect. 6.6.1."
        )
    else:
        text += " The nearest state in Mahalanobis distance was also a near one."
    return text


def report(result: StudyResult, data: dict[str, Any]) -> str:
    """The markdown report: success rates, tests, decision-state errors, effort, why."""
    config = result.config
    rates = data["success_rates"]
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
        lines.append(
            f"| {task} | "
            + " | ".join(f"{100 * rates[task][m]:.0f} %" for m in config.methods)
            + " |"
        )
    lines += ["", "![success rates](success_rates.png)", "", "## Tests (Sect. 6.1.4)", ""]
    for task, test in data["tests"].items():
        lines.append(f"- **{task}**: Cochran's Q = {test['cochran_q']:.2f}, p {_fmt_p(test['p'])}")
        for pair, values in test["mcnemar"].items():
            counts = ", ".join(f"{k}: {v}" for k, v in values.items() if k != "p")
            lines.append(f"  - McNemar {pair}: {counts}; p {_fmt_p(values['p'])}")
    lines += ["", "## Where decision states went (Sect. 6.5.1, Fig. 15)", ""]
    lines.append(
        "Ground truth: the mean end-effector position of the decision states of all "
        "successful CIP and UIP programs of a task."
    )
    lines.append("")
    lines.append("| task | method | decision states | mean distance | median distance |")
    lines.append("|---|---|---|---|---|")
    for task, entry in data["decision_state_errors"].items():
        for method, values in entry["methods"].items():
            n = len(values["distances_m"])
            mean = f"{100 * values['mean_m']:.1f} cm" if values["mean_m"] is not None else "-"
            median = f"{100 * values['median_m']:.1f} cm" if values["median_m"] is not None else "-"
            lines.append(f"| {task} | {method} | {n} | {mean} | {median} |")
    lines += ["", "![decision states](decision_states.png)", "", "## Effort per program", ""]
    lines.append("| task | method | demonstrations | interactions | programming runs |")
    lines.append("|---|---|---|---|---|")
    for task, methods in data["effort"].items():
        for method, values in methods.items():
            lines.append(
                f"| {task} | {method} | {values['demonstrations']:.1f} | "
                f"{values['interactions']:.1f} | {values['programming_runs']:.1f} |"
            )
    lines += ["", "## Why programs failed", ""]
    for task in config.tasks:
        for method in config.methods:
            reasons = _failures(result, task, method)
            if not reasons:
                continue
            lines.append(f"- **{task}, {method}** ({sum(reasons.values())} failed):")
            for reason, count in reasons.most_common():
                lines.append(f"  - {count} x {reason}")
    uip = [p for p in result.programs if p.method == "UIP" and p.details]
    if uip:
        lines += ["", "## UIP: when users pressed the button", ""]
        for task in config.tasks:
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
    lines += ["", "## Against the paper", "", f"The paper found that {PAPER_FINDING}.", ""]
    for task in config.tasks:
        for method in config.methods:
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
    lines += [
        "",
        "Every outcome comes from the mechanisms: the decision a state made, the entry "
        "step a switch chose, or the anomaly that stopped an execution; nothing is set "
        "per task or method.",
        "",
        f"Wall time {result.seconds / 60:.1f} min for {data['executions_total']} task executions.",
        "",
    ]
    return "\n".join(lines)
