"""The anomaly monitor applied afterwards to a recorded run, for any thresholds.

:func:`scores` gives, per tick and modality, the distance D of the measured state to
the running action's model (Mahalanobis, Eq. 2) or the raw deviation (the baseline).
:func:`first_anomaly` then finds what :class:`~cip_bt.learning.AnomalyMonitor` would
have raised with thresholds epsilon per action and run length e: the first tick at
which a modality has been over its threshold for e ticks in a row within one start of
an action (each action's monitor starts afresh); of several modalities firing at once,
the one with the largest ratio. :func:`sustained_peak` is the ROC score: the largest
ratio D / epsilon held for e ticks in a row, so that the monitor fires exactly when
the thresholds, scaled by c, leave a peak above c.

The columns are the modalities of the tree's layout, the first M of :data:`NAMES`
(pose, wrench, gripper, then vision for a tree taught with a camera): every layout
extends the ones before it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from cip_bt.learning import ActionModel
from cip_bt.learning.distance import distances
from cip_bt.state import LAYOUTS, ORIENTATION, layout_of_width, quat_align

__all__ = ["NAMES", "Detection", "first_anomaly", "raw_deviation", "scores", "segment_starts"]

NAMES = tuple(dict.fromkeys(m for layout in LAYOUTS.values() for m in layout.modalities))
"""The modalities of every layout, in order; a tree's columns are the first of them."""
if any(tuple(layout.modalities) != NAMES[: len(layout.modalities)] for layout in LAYOUTS.values()):
    raise ImportError("every state layout must begin with the modalities of the ones before it")


@dataclass(frozen=True)
class Detection:
    """The first anomaly of a run: the tick it fired, its modality, the run's start."""

    tick: int
    modality: str
    t_thresh: int


def segment_starts(actions: list[str]) -> np.ndarray:
    """True at each tick where an action starts (a new monitor), (T,)."""
    starts = np.ones(len(actions), dtype=bool)
    starts[1:] = [a != b for a, b in zip(actions[1:], actions[:-1], strict=True)]
    return starts


def scores(
    actions: list[str], steps: np.ndarray, states: np.ndarray, models: Mapping[str, ActionModel]
) -> np.ndarray:
    """Mahalanobis distance per tick and modality of the models' layout, (T, M)."""
    width = len(next(iter(models.values())).layout.modalities) if models else 3
    out = np.zeros((len(actions), width))
    names = np.array(actions)
    for name in dict.fromkeys(actions):
        rows = np.flatnonzero(names == name)
        model = models[name]
        at = steps[rows]
        out[rows] = distances(model.mean[at], model.whitening[at], states[rows])
    return out


def raw_deviation(
    actions: list[str], steps: np.ndarray, states: np.ndarray, models: Mapping[str, ActionModel]
) -> np.ndarray:
    """Euclidean deviation from the mean per tick and modality, in the state's own units
    (m and quaternion units, N and Nm, m and grasp status, chromaticity), (T, M)."""
    means = np.stack([models[a].mean[s] for a, s in zip(actions, steps, strict=True)])
    return deviation(states, means)


def deviation(states: np.ndarray, means: np.ndarray) -> np.ndarray:
    """Euclidean deviation of ``states`` from ``means`` per modality of their layout,
    (..., M)."""
    x = np.array(states, dtype=np.float64, copy=True)
    x[..., ORIENTATION] = quat_align(x[..., ORIENTATION], means[..., ORIENTATION])
    diff = x - means
    parts = layout_of_width(x.shape[-1], where="states").modalities.values()
    return np.stack([np.linalg.norm(diff[..., part], axis=-1) for part in parts], axis=-1)


def ratios(score: np.ndarray, actions: list[str], eps: Mapping[str, np.ndarray]) -> np.ndarray:
    """``score / epsilon`` of each tick's action, (T, M)."""
    table = np.stack([eps[a] for a in actions]) if actions else np.zeros((0, len(NAMES)))
    return score / table


def run_lengths(over: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Length of the run over threshold ending at each tick, per column, (T, k); a run
    ends below threshold and at the start of an action."""
    t = np.arange(len(over))[:, None]
    reset = np.where(~over, t, np.where(starts[:, None], t - 1, -1))
    last = np.maximum.accumulate(reset, axis=0)
    return np.where(over, t - last, 0)


def first_anomaly(ratio: np.ndarray, starts: np.ndarray, consecutive: int) -> Detection | None:
    """What the monitor raises first on ``ratio`` (T, M), or None."""
    if len(ratio) == 0:
        return None
    runs = run_lengths(ratio > 1.0, starts)
    fired = runs >= consecutive
    any_fired = fired.any(axis=1)
    if not any_fired.any():
        return None
    tick = int(np.argmax(any_fired))
    candidates = np.flatnonzero(fired[tick])
    best = int(candidates[np.argmax(ratio[tick, candidates])])
    return Detection(tick=tick, modality=NAMES[best], t_thresh=tick - consecutive + 1)


def sustained_peak(ratio: np.ndarray, starts: np.ndarray, consecutive: int) -> np.ndarray:
    """Per modality the largest c such that ``ratio > c`` for ``consecutive`` ticks in a
    row within one start of an action, (M,); 0 where no start is that long."""
    peak = np.zeros(ratio.shape[1])
    bounds = [*np.flatnonzero(starts), len(ratio)]
    for begin, end in zip(bounds[:-1], bounds[1:], strict=True):
        if end - begin < consecutive:
            continue
        windows = np.lib.stride_tricks.sliding_window_view(ratio[begin:end], consecutive, axis=0)
        peak = np.maximum(peak, windows.min(axis=-1).max(axis=0))
    return peak
