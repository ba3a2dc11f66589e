"""The evaluation's figures: ROC curves per modality, learning curves over trials and e."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from cip_bt.evaluation.detect import NAMES
from cip_bt.evaluation.metrics import roc_points
from cip_bt.figures import save_figure

__all__ = ["plot_curves", "plot_roc"]


def plot_roc(rows: dict[str, Any], path: Path) -> Path:
    """One panel per modality the runs sense (and any): the ROC of each fault kind
    against the nominal runs, the score being the sustained peak of D / epsilon."""
    sensed = [c for c in range(len(NAMES)) if any(len(r["peak"]) > c for r in rows["nominal"])]
    panels = [*sensed, len(NAMES)]
    figure = Figure(figsize=(2.75 * len(panels), 3.2))
    axes = figure.subplots(1, len(panels))
    for column, ax in zip(panels, axes, strict=True):
        for kind, faulted in rows["faulted"].items():
            fpr, tpr = roc_points(rows["nominal"], faulted, column)
            ax.plot(fpr, tpr, label=kind)
        ax.plot([0, 1], [0, 1], color="0.7", linestyle=":")
        ax.set_title([*NAMES, "any modality"][column])
        ax.set_xlabel("false positive rate")
        ax.set_aspect("equal")
    axes[0].set_ylabel("true positive rate")
    axes[-1].legend(fontsize=7, loc="lower right")
    return save_figure(figure, path)


def plot_curves(
    tables: dict[str, dict[str, Any]],
    series: dict[str, list[tuple[Any, str]]],
    *,
    xlabel: str,
    path: Path,
) -> Path:
    """False alarms (nominal, held-out) and detections above the smallest magnitude
    against x, one line per rule; ``series`` maps a rule to its (x, detector key)."""
    figure = Figure(figsize=(11, 3.2))
    axes = figure.subplots(1, 3)
    panels = (
        ("nominal executions: false alarms", lambda t: t["nominal"]["false_alarm_rate"]),
        ("held-out demonstrations: false alarms", lambda t: t["held_out"].get("false_alarm_rate")),
        (
            "faults above the smallest: detected",
            lambda t: t["faults_above_smallest"].get("detection_rate"),
        ),
    )
    for ax, (title, value) in zip(axes, panels, strict=True):
        for rule, points in series.items():
            xs = [x for x, _ in points]
            ys = [value(tables[key]) for _, key in points]
            ax.plot(
                xs, [100 * y if y is not None else float("nan") for y in ys], marker="o", label=rule
            )
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(xlabel)
        ax.set_ylim(-2, 102)
        ax.set_xticks([x for x, _ in next(iter(series.values()))])
    axes[0].set_ylabel("% of runs")
    axes[-1].legend(fontsize=7)
    return save_figure(figure, path)
