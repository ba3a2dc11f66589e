"""The report's sections on outcomes: where decision states went, the effort and the
budget, and the reason behind every failed program."""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from typing import Any

from cip_bt.study.report_text import cm, table
from cip_bt.study.results import ProgramResult, StudyResult, first_press
from cip_bt.teaching import Switch


def decision_states_section(result: StudyResult) -> list[str]:
    """Distances of decision states to the ground truth (Sect. 6.5.1, Fig. 15)."""
    lines = [
        "",
        "## Where decision states went (Sect. 6.5.1, Fig. 15)",
        "",
        "Ground truth: where the robot could first sense the condition, the median hand "
        "position at t_sense over the UIP users' first presses (without UIP runs: the "
        "paper's mean of the successful CIP decision states). The paper's mean of all "
        "successful decision states would move with the UIP users who press late and "
        "still succeed.",
        "",
    ]
    rows = []
    for task, entry in result.decision_state_errors().items():
        for method, values in entry["methods"].items():
            n = len(values["distances_m"])
            rows.append([task, method, n, cm(values["mean_m"]), cm(values["median_m"])])
    head = ["task", "method", "decision states", "mean distance", "median distance"]
    return lines + table(head, rows) + ["", "![decision states](decision_states.png)"]


def effort_section(result: StudyResult) -> list[str]:
    """Demonstrations, interactions, programming executions, and why users stopped."""
    budget = result.config.budget
    lines = [
        "",
        "## Effort and the budget",
        "",
        f"Budget for every user and method: {budget.demonstrations} demonstrations, "
        f"{budget.executions} programming executions; stop after {budget.clean_rounds} "
        "clean rounds in a row. Interactions: answers to the robot (CIP), button presses "
        "(UIP), replaced solutions (SBP).",
        "",
    ]
    rows = []
    for task, methods in result.effort().items():
        for method, v in methods.items():
            stopped = ", ".join(f"{k} {n}" for k, n in v["stopped"].items())
            rows.append(
                [
                    task,
                    method,
                    f"{v['demonstrations']:.1f}",
                    f"{v['interactions']:.1f}",
                    f"{v['programming_runs']:.1f}",
                    stopped,
                ]
            )
    head = [
        "task",
        "method",
        "demonstrations",
        "interactions",
        "programming executions",
        "users stopped because",
    ]
    return lines + table(head, rows)


def failures_section(result: StudyResult) -> list[str]:
    """Why the failed programs failed, counted per task and method."""
    lines = ["", "## Why programs failed", ""]
    for task in result.config.tasks:
        for method in result.config.methods:
            reasons = failures(result, task, method)
            if not reasons:
                continue
            lines.append(f"- **{task}, {method}** ({sum(reasons.values())} failed):")
            for reason, count in reasons.most_common():
                lines.append(f"  - {count} x {reason}")
    if len(lines) == 3:
        lines.append("No program failed.")
    return lines


def failures(result: StudyResult, task: str, method: str) -> Counter:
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
            reasons[why(program, execution)] += 1
    return reasons


def why(program: ProgramResult, execution: Mapping[str, Any]) -> str:
    """One failed execution of a program, told from what it did."""
    condition = execution["condition"]
    if program.method == "SBP":
        own = [Switch.from_dict(t) for t in execution.get("transitions", [])]
        if not own:
            reason = execution.get("reason") or "no anomaly"
            return f"{condition}: no switch to the other solution ({reason})"
        phase = own[0].entry_phase
        return f"{condition}: entered the alternative in its phase '{phase}'" + (
            f", then {execution['reason']}" if execution.get("reason") else ""
        )
    path = "-".join(execution.get("path") or []) or "no decision"
    anomaly = execution.get("anomaly")
    if program.method == "UIP":
        press = first_press(program)
        if press is None:
            base = f"{condition}: no press; chose {path}"
        else:
            base = f"{condition}: first press {_when(press)} (cue {press['cue']}); chose {path}"
    else:
        base = f"{condition}: chose {path}"
        longest = execution.get("longest_over")
        if not anomaly and longest:
            runs = ", ".join(f"{m} {n}" for m, n in longest.items() if n)
            base += f", no anomaly (longest runs over threshold: {runs or 'none'} steps)"
    return base + (f", {anomaly} anomaly" if anomaly else ", goal missed")


def _when(press: Mapping[str, Any]) -> str:
    """A press against t_sense, or that the unseen monitored execution sensed nothing."""
    if "early" not in press:
        return "without a t_sense (its monitored execution sensed nothing)"
    return "before t_sense" if press["early"] else "after t_sense"
