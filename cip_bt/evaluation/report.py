"""evaluation.json, report.md and the figures of an evaluation."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from cip_bt.evaluation.detect import NAMES
from cip_bt.evaluation.metrics import FAULT_MODALITIES
from cip_bt.evaluation.plots import plot_curves, plot_roc
from cip_bt.sim.faults import UNITS

__all__ = ["GOAL_DETECTION", "GOAL_HELD_OUT", "meets_goal", "report_text", "write_outputs"]

GOAL_HELD_OUT = 0.10
"""The goal: at most this many false alarms on held-out demonstrations, at two trials."""

GOAL_DETECTION = 0.95
"""The goal: at least this many faults detected above the smallest magnitude."""


def _pct(value: float | None) -> str:
    return (
        "-"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else f"{100 * value:.0f} %"
    )


def _num(value: float | None, digits: int = 2) -> str:
    return (
        "-"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else f"{value:.{digits}f}"
    )


def meets_goal(table: dict[str, Any]) -> bool:
    """Held-out false alarms and detection above the smallest magnitude both on goal."""
    held = table["held_out"].get("false_alarm_rate")
    found = table["faults_above_smallest"].get("detection_rate")
    return (
        held is not None and found is not None and held <= GOAL_HELD_OUT and found >= GOAL_DETECTION
    )


def _detection_table(table: dict[str, Any]) -> list[str]:
    lines = [
        "| fault | magnitude | runs | detected | false alarm before onset | delay median | "
        "delay p90 | attribution (modalities) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for kind, rows in table["faults"].items():
        for magnitude, s in rows["levels"].items():
            lines.append(
                f"| {kind} | {float(magnitude):g} {UNITS[kind]} | {s.get('injected', 0)} | "
                f"{_pct(s.get('detection_rate'))} | {_pct(s.get('false_alarm_rate'))} | "
                f"{_num(s.get('delay_median_s'))} s | {_num(s.get('delay_p90_s'))} s | "
                f"{_pct(s.get('attribution'))} ({', '.join(FAULT_MODALITIES[kind])}) |"
            )
    return lines


def _by_modality(summary: dict[str, Any]) -> str:
    shares = summary.get("by_modality") or {}
    return ", ".join(f"{m} {_pct(v)}" for m, v in shares.items())


def _shares(summary: dict[str, Any]) -> str:
    shares = summary.get("by_modality") or {}
    return ", ".join(_pct(v) for v in shares.values()) or "-"


def _alarm_lines(table: dict[str, Any]) -> list[str]:
    nominal, held = table["nominal"], table["held_out"]
    return [
        f"- nominal executions: {nominal['runs']} runs, false alarms in "
        f"{_pct(nominal.get('false_alarm_rate'))} of runs, "
        f"{_num(nominal.get('false_alarms_per_minute'))} per minute "
        f"(by modality: {_by_modality(nominal)})",
        f"- held-out demonstrations of other users: {held.get('runs', 0)} demonstrations, "
        f"false alarms in {_pct(held.get('false_alarm_rate'))}, "
        f"{_num(held.get('false_alarms_per_minute'))} per minute "
        f"(by modality: {_by_modality(held)})",
    ]


def _auc_lines(table: dict[str, Any]) -> list[str]:
    rows = table["auc"].values()
    names = [n for n in NAMES if any(row[n] is not None for row in rows)] + ["any"]
    header = "| fault | " + " | ".join(names) + " |"
    lines = [header, "|---" * (len(names) + 1) + "|"]
    for kind, row in table["auc"].items():
        lines.append(f"| {kind} | " + " | ".join(_num(row[n]) for n in names) + " |")
    return lines


def _rules_lines(result: dict[str, Any], variant: str, e: int) -> list[str]:
    rules = result["config"]["rules"]
    sensed = result["detectors"][result["default_detector"]]["held_out"].get("by_modality", {})
    lines = [
        f"| rule | nominal false alarms | per minute | held-out false alarms "
        f"({', '.join(sensed)}) | detected above smallest | detected, all | AUC (any) | goal |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for rule in rules:
        t = result["detectors"].get(f"{variant}/{rule}/e{e}")
        if t is None:
            continue
        every = [s["all"] for s in t["faults"].values()]
        found = sum((s.get("detection_rate") or 0) * s.get("injected", 0) for s in every)
        injected = sum(s.get("injected", 0) for s in every)
        aucs = [row["any"] for row in t["auc"].values() if row["any"] is not None]
        lines.append(
            f"| {rule} | {_pct(t['nominal'].get('false_alarm_rate'))} | "
            f"{_num(t['nominal'].get('false_alarms_per_minute'))} | "
            f"{_pct(t['held_out'].get('false_alarm_rate'))} ({_shares(t['held_out'])}) | "
            f"{_pct(t['faults_above_smallest'].get('detection_rate'))} | "
            f"{_pct(found / injected if injected else None)} | "
            f"{_num(sum(aucs) / len(aucs) if aucs else None)} | "
            f"{'met' if meets_goal(t) else 'not met'} |"
        )
    return lines


def _curve_lines(result: dict[str, Any], points: list[tuple[Any, str]], label: str) -> list[str]:
    rules = result["config"]["rules"]
    lines = [
        f"| rule | {label} | nominal false alarms | held-out false alarms | "
        "detected above smallest |",
        "|---|---|---|---|---|",
    ]
    for rule in rules:
        for x, template in points:
            t = result["detectors"].get(template.format(rule=rule))
            if t is None:
                continue
            lines.append(
                f"| {rule} | {x} | {_pct(t['nominal'].get('false_alarm_rate'))} | "
                f"{_pct(t['held_out'].get('false_alarm_rate'))} | "
                f"{_pct(t['faults_above_smallest'].get('detection_rate'))} |"
            )
    return lines


def report_text(result: dict[str, Any]) -> str:
    """report.md: what ran, the detection table, AUCs, the rules, the learning curves."""
    config, default = result["config"], result["default_detector"]
    table = result["detectors"][default]
    runs = result["runs"]
    variants = [f"trials-{2 + k}" for k in range(config["refinements"] + 1)]
    trial_points = [(v.split("-")[1], f"{v}/{{rule}}/e30") for v in variants]
    e_points = [(e, f"{result['two_trials']}/{{rule}}/e{e}") for e in config["consecutive"]]
    lines = [
        "# How good is the anomaly detection?",
        "",
        f"`cip-bt evaluate --runs {config['runs']} --seed {config['seed']}` "
        f"(nominal {config['nominal']}, held-out {config['held_out']} per tree); "
        f"{result['seconds']['total']:.0f} s.",
        "",
        "| tree | nominal | faulted | held-out | calibration | simulation errors | paths |",
        "|---|---|---|---|---|---|---|",
        *(
            f"| {tree} | {c['nominal']} | {c['faulted']} | {c['held_out']} | {c['calibration']} | "
            f"{c['simulation_errors']} | "
            + "; ".join(f"{cond}: {' -> '.join(p)}" for cond, p in c["paths"].items())
            + " |"
            for tree, c in runs.items()
        ),
        "",
        f"## Detection (the graphs' own models, rule and e: `{default}`)",
        "",
        *_alarm_lines(table),
        "",
        *_detection_table(table),
        "",
        "## AUC of the sustained peak of D / epsilon, per modality",
        "",
        *_auc_lines(table),
        "",
        "![ROC](roc.png)",
        "",
        "## Threshold rules side by side, at two trials (`trials-2`, e = 30)",
        "",
        f"Goal: held-out false alarms <= {_pct(GOAL_HELD_OUT)}, detection above the smallest "
        f"magnitude >= {_pct(GOAL_DETECTION)}.",
        "",
        *_rules_lines(result, result["two_trials"], 30),
        "",
        "The same on the graphs' own models (`shipped`, e = 30):",
        "",
        *_rules_lines(result, "shipped", 30),
        "",
        "## Learning curves",
        "",
        "Against the number of trials (the first two, then k nominal executions as refinements):",
        "",
        *_curve_lines(result, trial_points, "trials"),
        "",
        "![trials](curve_trials.png)",
        "",
        "Against e, at two trials:",
        "",
        *_curve_lines(result, e_points, "e"),
        "",
        "![e](curve_e.png)",
        "",
    ]
    return "\n".join(lines)


def write_outputs(result: dict[str, Any], outcomes: dict[str, Any], out: Path) -> None:
    """Write evaluation.json, report.md, roc.png, curve_trials.png and curve_e.png."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "evaluation.json").write_text(
        json.dumps(result, indent=1, allow_nan=False, default=_plain) + "\n"
    )
    (out / "report.md").write_text(report_text(result))
    plot_roc(outcomes[result["default_detector"]], out / "roc.png")
    config = result["config"]
    rules = config["rules"]
    variants = [f"trials-{2 + k}" for k in range(config["refinements"] + 1)]
    plot_curves(
        result["detectors"],
        {r: [(2 + k, f"{v}/{r}/e30") for k, v in enumerate(variants)] for r in rules},
        xlabel="trials",
        path=out / "curve_trials.png",
    )
    plot_curves(
        result["detectors"],
        {
            r: [(e, f"{result['two_trials']}/{r}/e{e}") for e in config["consecutive"]]
            for r in rules
        },
        xlabel="e (steps in a row)",
        path=out / "curve_e.png",
    )


def _plain(value: Any) -> Any:
    raise TypeError(f"not JSON: {type(value).__name__}")
