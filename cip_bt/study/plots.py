"""The study's figures: success rates (like Fig. 14) and decision-state distances (Fig. 15)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cip_bt.study.results import StudyResult

_COLOURS = {"CIP": "tab:green", "SBP": "tab:blue", "UIP": "tab:orange"}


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
