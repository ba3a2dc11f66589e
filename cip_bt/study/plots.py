"""The study's figures: success rates with their 95 % intervals (like Fig. 14),
decision-state distances (Fig. 15), UIP's presses against t_sense, and sweeps."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cip_bt.figures import save_figure
from cip_bt.study.results import StudyResult

_COLOURS = {"CIP": "tab:green", "SBP": "tab:blue", "UIP": "tab:orange"}


def plot_success(result: StudyResult, path: str | Path) -> Path:
    """Success rate per task and method, as bars with 95 % Wilson intervals (Fig. 14)."""
    successes = result.successes()
    methods = result.config.methods
    tasks = result.config.tasks
    figure = Figure(figsize=(6.5, 3.6))
    ax = figure.subplots()
    width = 0.8 / len(methods)
    for k, method in enumerate(methods):
        xs = np.arange(len(tasks)) + (k - (len(methods) - 1) / 2) * width
        values = [100 * successes[t][method]["rate"] for t in tasks]
        low = [
            v - 100 * successes[t][method]["ci95"][0] for t, v in zip(tasks, values, strict=True)
        ]
        high = [
            100 * successes[t][method]["ci95"][1] - v for t, v in zip(tasks, values, strict=True)
        ]
        bars = ax.bar(
            xs,
            values,
            width,
            label=method,
            color=_COLOURS.get(method),
            yerr=np.maximum([low, high], 0.0),  # a bound at 0 or n is the rate up to rounding
            capsize=3,
            error_kw={"elinewidth": 0.8},
        )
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
    return save_figure(figure, path)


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
    return save_figure(figure, path)


def plot_presses(result: StudyResult, path: str | Path) -> Path:
    """Every UIP press: its offset to t_sense, and whether the program succeeded."""
    tasks = result.config.tasks
    figure = Figure(figsize=(7.0, 1.4 + 1.1 * len(tasks)))
    ax = figure.subplots()
    for row, task in enumerate(tasks):
        for p in result.programs:
            if p.task != task or p.method != "UIP":
                continue
            for number, press in enumerate(p.details.get("presses", [])):
                if press.get("offset_s") is None:
                    continue
                marker = "o" if number == 0 else "^"
                colour = "tab:green" if p.success else "tab:red"
                jitter = 0.25 * ((p.user * 7919) % 11 / 10 - 0.5)
                ax.plot(press["offset_s"], row + jitter, marker, color=colour, markersize=5)
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.set_yticks(range(len(tasks)), [t.replace("-", " ") for t in tasks])
    ax.set_xlabel("press - t_sense [s] (o first press, ^ retry; green: program succeeded)")
    return save_figure(figure, path)


def plot_sweep(data: dict[str, Any], path: str | Path) -> Path:
    """Success rate against a sweep's values, per task and method, with 95 % intervals."""
    points = data["points"]
    values = [p["value"] for p in points]
    numeric = all(isinstance(v, (int, float)) for v in values)
    xs = np.array(values, dtype=float) if numeric else np.arange(len(values))
    figure = Figure(figsize=(6.5, 3.6))
    ax = figure.subplots()
    styles = {"reorientation": "-", "contact-sorting": "--"}
    for task in points[0]["successes"]:
        for method in points[0]["successes"][task]:
            cells = [p["successes"][task][method] for p in points]
            rate = np.array([100 * c["rate"] for c in cells])
            low = rate - [100 * c["ci95"][0] for c in cells]
            high = np.array([100 * c["ci95"][1] for c in cells]) - rate
            ax.errorbar(
                xs,
                rate,
                yerr=np.maximum([low, high], 0.0),
                capsize=3,
                linestyle=styles.get(task, "-"),
                marker="o",
                color=_COLOURS.get(method),
                label=f"{method}, {task}",
            )
    if not numeric:
        shown = data.get("none_label", "default")
        ax.set_xticks(xs, [shown if v is None else str(v) for v in values], fontsize=7)
    ax.set_xlabel(data["label"])
    ax.set_ylabel("successful programs [%]")
    ax.set_ylim(-5, 105)
    ax.legend(fontsize=7)
    ax.set_title(f"sweep {data['name']}: {data['users']} users, {data['protocol']} protocol")
    return save_figure(figure, path)


def plot_belief_sweep(
    data: dict[str, Any],
    path: str | Path,
    *,
    measures: Mapping[str, str],
    marks: Mapping[str, float],
) -> Path:
    """The uip-belief sweep: per task the share of first presses as early as
    ``measures`` names (``before_close`` or ``before_t_sense``), with 95 % Wilson
    intervals, and UIP's success rate, against the share of sight believers; ``marks``
    draws a comparison share per task as a dashed line."""
    points = data["points"]
    xs = np.array([p["value"] for p in points], dtype=float)
    figure = Figure(figsize=(9.0, 3.6))
    early_ax, success_ax = figure.subplots(1, 2)
    styles = {"reorientation": ("tab:orange", "-"), "contact-sorting": ("tab:purple", "--")}
    for task, key in measures.items():
        colour, style = styles.get(task, ("k", "-"))
        counts = [p.get("first_presses", {}).get(task, {"n": 0, key: 0}) for p in points]
        _rate_curve(early_ax, xs, [(c[key], c["n"]) for c in counts], colour, style, task)
        if task in marks:
            early_ax.axhline(100 * marks[task], color=colour, linestyle=":", linewidth=1.2)
        cells = [p["successes"].get(task, {}).get("UIP") for p in points]
        pairs = [(c["successes"], c["programs"]) if c else (0, 0) for c in cells]
        _rate_curve(success_ax, xs, pairs, colour, style, task)
    early_ax.set_ylabel("early first presses [%]")
    early_ax.set_title("before closing (reorientation), before t_sense (contact)", fontsize=8)
    success_ax.set_ylabel("successful UIP programs [%]")
    for ax in (early_ax, success_ax):
        ax.set_xlabel("share of users who believe the robot tells what they see")
        ax.set_ylim(-5, 105)
        ax.legend(fontsize=7)
    figure.suptitle(
        f"uip-belief: {data['users']} users, {data['protocol']} protocol; dotted: the paper",
        fontsize=9,
    )
    return save_figure(figure, path)


def _rate_curve(ax: Any, xs: np.ndarray, counts: list[tuple[int, int]], colour, style, label):
    """Rates of ``counts`` (k, n) with 95 % Wilson intervals; points with n = 0 left out."""
    from cip_bt.study.statistics import wilson

    keep = [i for i, (_, n) in enumerate(counts) if n]
    if not keep:
        return
    rate = np.array([100 * counts[i][0] / counts[i][1] for i in keep])
    bounds = np.array([wilson(*counts[i]) for i in keep]) * 100
    # at 0 or n successes a bound equals the rate up to rounding, which may fall outside
    below, above = np.maximum(rate - bounds[:, 0], 0.0), np.maximum(bounds[:, 1] - rate, 0.0)
    ax.errorbar(
        xs[keep], rate, yerr=[below, above], capsize=3,
        linestyle=style, marker="o", color=colour, label=label,
    )
