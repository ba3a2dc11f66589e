"""Plots of actions and executions, in the style of Fig. 6 of the paper.

* :func:`plot_action`: per chosen dimension, the mean with a band of +- 2 sigma and the
  trials over it (Fig. 6b, f, j).
* :func:`plot_execution`: commanded (the mean) against measured, and the distance to
  threshold ratio D/epsilon per modality, with the first crossing t_thresh and the
  anomaly t_anomaly marked (Fig. 6e, i).
* :func:`plot_ratio_runs`: D/epsilon per modality of one action run unmonitored in
  each condition (which sensor tells the conditions apart).
* :func:`plot_camera_views`: what a world's camera sees in each condition, the watched
  object outlined, with its feature.

Dimensions are named as the model's layout names them (``cr``, ``cg``: a camera's
chromaticity, in the vision layout).

Figures are drawn with matplotlib's object interface on the Agg canvas, so plotting
needs no display and leaves pyplot's global state alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cip_bt.figures import save_figure
from cip_bt.learning import ActionModel
from cip_bt.records import AnomalyRecord
from cip_bt.state import VISION_LAYOUT, StateLayout

DEFAULT_DIMENSIONS = ("z", "fz", "g")
"""Height, vertical force and finger distance: where box sorting shows its anomalies."""

_UNITS = {
    "x": "m",
    "y": "m",
    "z": "m",
    "fx": "N",
    "fy": "N",
    "fz": "N",
    "tx": "Nm",
    "ty": "Nm",
    "tz": "Nm",
    "g": "m",
    "h": "",
    "cr": "",
    "cg": "",
}


def _indices(dimensions: Sequence[str], layout: StateLayout) -> list[int]:
    names = layout.dimension_names
    unknown = [d for d in dimensions if d not in names]
    if unknown:
        raise ValueError(f"dimensions must be among {names}, got {unknown}")
    return [names.index(d) for d in dimensions]


def _label(index: int, layout: StateLayout) -> str:
    name = layout.dimension_names[index]
    unit = _UNITS.get(name, "")
    return f"{name} [{unit}]" if unit else name


def plot_action(
    model: ActionModel,
    path: str | Path,
    *,
    dimensions: Sequence[str] = DEFAULT_DIMENSIONS,
    title: str = "",
) -> Path:
    """Mean +- 2 sigma of ``dimensions`` with the aligned trials; returns the file."""
    indices = _indices(dimensions, model.layout)
    seconds = np.arange(model.n_steps) / model.rate_hz
    std = model.std
    figure = Figure(figsize=(7.0, 1.9 * len(indices) + 0.6))
    axes = figure.subplots(len(indices), 1, sharex=True, squeeze=False)[:, 0]
    for ax, index in zip(axes, indices, strict=True):
        mean = model.mean[:, index]
        ax.fill_between(
            seconds,
            mean - 2 * std[:, index],
            mean + 2 * std[:, index],
            color="tab:blue",
            alpha=0.2,
            linewidth=0,
            label="mean +- 2 sigma",
        )
        for k, trial in enumerate(model.trials):
            ax.plot(
                seconds,
                trial[:, index],
                color="0.45",
                linewidth=0.8,
                label="trials" if k == 0 else None,
            )
        ax.plot(seconds, mean, color="tab:blue", linewidth=1.6, label="mean")
        ax.set_ylabel(_label(index, model.layout))
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    figure.suptitle(title or f"action: {model.n_steps} steps, {len(model.trials)} trials")
    figure.tight_layout()
    return save_figure(figure, path, tight=False)


def plot_execution(
    model: ActionModel,
    anomaly: AnomalyRecord,
    path: str | Path,
    *,
    dimensions: Sequence[str] = DEFAULT_DIMENSIONS,
) -> Path:
    """Commanded against measured up to the anomaly, and D/epsilon per modality."""
    indices = _indices(dimensions, model.layout)
    measured = anomaly.measurements
    steps = len(measured)
    seconds = np.arange(steps) / model.rate_hz
    ratios = ratio_series(model, np.vstack([measured, model.mean[steps:]]))[:steps]
    figure = Figure(figsize=(7.0, 1.9 * (len(indices) + 1) + 0.6))
    axes = figure.subplots(len(indices) + 1, 1, sharex=True, squeeze=False)[:, 0]
    marks = (
        (anomaly.t_thresh, "t_thresh", "tab:orange"),
        (anomaly.t_anomaly, "t_anomaly", "tab:red"),
    )
    for ax, index in zip(axes[:-1], indices, strict=True):
        ax.plot(seconds, model.mean[:steps, index], color="tab:blue", label="commanded (mean)")
        ax.plot(seconds, measured[:, index], color="black", linewidth=1.0, label="measured")
        ax.set_ylabel(_label(index, model.layout))
        ax.grid(alpha=0.3)
    ratio_ax = axes[-1]
    for k, name in enumerate(model.layout.modalities):
        ratio_ax.plot(seconds, ratios[:, k], label=name)
    ratio_ax.axhline(1.0, color="0.3", linestyle="--", linewidth=1.0, label="threshold")
    ratio_ax.set_ylabel("D / epsilon")
    top = float(ratios.max())
    if top > 10.0:  # far over, as another colour is: a log scale keeps every modality seen
        ratio_ax.set_yscale("log")
        ratio_ax.set_ylim(1e-2, 2.0 * top)
    else:
        ratio_ax.set_ylim(0.0, float(np.clip(top * 1.1, 2.0, 10.0)))
    ratio_ax.grid(alpha=0.3)
    for ax in axes:
        for step, name, colour in marks:
            ax.axvline(
                step / model.rate_hz,
                color=colour,
                linewidth=1.0,
                label=name if ax is axes[0] else None,
            )
    axes[0].legend(loc="best", fontsize=8)
    ratio_ax.legend(loc="best", fontsize=8)
    ratio_ax.set_xlabel("time [s]")
    figure.suptitle(
        f"{anomaly.action}: {anomaly.modality} anomaly at step {anomaly.t_anomaly} "
        f"(over threshold from step {anomaly.t_thresh})"
    )
    figure.tight_layout()
    return save_figure(figure, path, tight=False)


def ratio_series(model: ActionModel, series: np.ndarray) -> np.ndarray:
    """D / epsilon per step and modality of ``series`` (N, D) on ``model``'s axis, (N, M)."""
    distances = model.mahalanobis_series(series)
    return distances / np.array([model.thresholds[m] for m in model.layout.modalities])


def plot_ratio_runs(
    model: ActionModel, runs: dict[str, np.ndarray], path: str | Path, *, title: str = ""
) -> Path:
    """One panel per modality: D / epsilon over each run of ``runs`` (condition -> the
    series measured running ``model`` unmonitored), log scale, the threshold at 1."""
    names = list(model.layout.modalities)
    figure = Figure(figsize=(7.0, 1.7 * len(names) + 0.6))
    axes = figure.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for condition, series in runs.items():
        ratios = ratio_series(model, series)
        seconds = np.arange(len(series)) / model.rate_hz
        for k, ax in enumerate(axes):
            ax.plot(seconds, np.maximum(ratios[:, k], 1e-3), label=condition)
    for ax, name in zip(axes, names, strict=True):
        ax.axhline(1.0, color="0.3", linestyle="--", linewidth=1.0)
        ax.set_yscale("log")
        ax.set_ylabel(f"{name}\nD / epsilon")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    figure.suptitle(title or "D / epsilon per modality, the action run unmonitored")
    figure.tight_layout()
    return save_figure(figure, path, tight=False)


def plot_camera_views(
    views: dict[str, tuple[np.ndarray, np.ndarray]], path: str | Path
) -> Path:
    """The camera's frame in each condition (colours, and the watched object's mask
    outlined), titled with the feature ``(cr, cg)`` the frame gives."""
    from cip_bt.vision import chromaticity

    figure = Figure(figsize=(3.4 * len(views), 3.0))
    axes = figure.subplots(1, len(views), squeeze=False)[0]
    for ax, (condition, (rgb, mask)) in zip(axes, views.items(), strict=True):
        ax.imshow(rgb, interpolation="nearest")
        ax.contour(mask, levels=[0.5], colors="yellow", linewidths=0.8)
        cr, cg = chromaticity(rgb, mask)
        ax.set_title(f"{condition}: (cr, cg) = ({cr:.3f}, {cg:.3f})", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    height, width = next(iter(views.values()))[1].shape
    names = ", ".join(VISION_LAYOUT.dimension_names[-2:])
    figure.suptitle(f"the camera's {width} x {height} frames; the feature ({names})", fontsize=9)
    figure.tight_layout()
    return save_figure(figure, path, tight=False)
