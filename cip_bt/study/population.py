"""How much the simulated users' demonstrations differ, beyond time warping.

For every task and condition, the first demonstration of each user (from home, the
recorded 15-D series) is compared with every other user's by DTW
(:func:`cip_bt.learning.align.dtw_path`), with its own robot repetition, and, where a
user demonstrated the same solution several times (SBP), with each of their other
demonstrations of it (every pair; those are stored aligned onto the first, so DTW finds
what is left beyond the alignment). The distance is the accumulated cost along the
warping path divided by the path's length: the mean distance between matched samples
once time is warped away. Two measures:

* ``position_mm``: on the hand's position alone, in millimetres;
* ``floor_units``: on all 15 dimensions, each divided by its sensor-resolution floor
  (:data:`~cip_bt.learning.noise.DEFAULT_NOISE_FLOOR`), so that metres, quaternion
  components, newtons and the gripper weigh as the sensors tell them apart.

Users who differ only in timing would be near 0 apart, like a demonstration and its
repetition; distances between users well above that show they differ in the motion.
How far one user's own demonstrations lie apart tells how much of that is the user's
habits (a :class:`~cip_bt.sim.manner.Manner`) and how much is drawn anew each time.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from typing import Any

import numpy as np

from cip_bt.learning.align import dtw_path
from cip_bt.learning.noise import DEFAULT_NOISE_FLOOR
from cip_bt.study.results import ProgramResult

DOWNSAMPLE = 2
"""Every second sample (25 Hz) goes into the DTW: a tenth of the cost, the same picture
for motions of several seconds."""


def dtw_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean distance between the samples DTW matches (cost over path length)."""
    ia, _, cost = dtw_path(a, b)
    return float(cost / len(ia))


def _measures(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    a, b = a[::DOWNSAMPLE], b[::DOWNSAMPLE]
    return {
        "position_mm": dtw_distance(1000.0 * a[:, :3], 1000.0 * b[:, :3]),
        "floor_units": dtw_distance(a / DEFAULT_NOISE_FLOOR, b / DEFAULT_NOISE_FLOOR),
    }


def _summary(values: list[float]) -> dict[str, Any]:
    if not values:
        return {"n": 0}
    return {
        "n": len(values),
        "min": float(np.min(values)),
        "median": float(np.median(values)),
        "max": float(np.max(values)),
    }


def demonstration_spread(programs: Iterable[ProgramResult]) -> dict[str, Any]:
    """Per task and condition, DTW distances between users and within a user.

    Each program's ``series`` maps a condition to ``(demonstration, repetition, *more
    demonstrations)``; SBP's are used where the study ran SBP (it demonstrates every
    condition from home), else CIP's (the nominal condition).
    """
    by_method: dict[str, dict[tuple[str, str], dict[int, Any]]] = {"CIP": {}, "SBP": {}}
    for p in programs:
        if p.method in by_method:
            for condition, pair in p.series.items():
                by_method[p.method].setdefault((p.task, condition), {})[p.user] = pair
    chosen = {**by_method["CIP"], **by_method["SBP"]}
    out: dict[str, Any] = {}
    for (task, condition), by_user in sorted(chosen.items()):
        pairs = {
            "between_users": [
                (by_user[u][0], by_user[v][0])
                for u, v in itertools.combinations(sorted(by_user), 2)
            ],
            "within_user": [(trials[0], trials[1]) for trials in by_user.values()],
            "between_demonstrations": [
                pair
                for trials in by_user.values()
                for pair in itertools.combinations([trials[0], *trials[2:]], 2)
            ],
        }
        entry: dict[str, Any] = {"users": len(by_user)}
        for group, found in pairs.items():
            values: dict[str, list[float]] = {"position_mm": [], "floor_units": []}
            for a, b in found:
                for key, value in _measures(a, b).items():
                    values[key].append(value)
            entry[group] = {k: _summary(v) for k, v in values.items()}
        entry["demonstrations"] = _summary([len(t) - 1 for t in by_user.values()])
        out.setdefault(task, {})[condition] = entry
    return out
