"""What makes an anomaly (Sect. 4.2): thresholds per modality and the run length e.

A modality is anomalous when its Mahalanobis distance exceeds its threshold epsilon
(Eqs. 3-4: the largest distance of any training sample, never below
:data:`MIN_THRESHOLDS` unless a model is made without the floor) for
:data:`DEFAULT_CONSECUTIVE` steps in a row. The model computes the thresholds; the monitor
counts the runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.stats import chi2

from cip_bt.learning.distance import distances
from cip_bt.state import MODALITIES

__all__ = ["DEFAULT_CONSECUTIVE", "MIN_THRESHOLDS", "MIN_THRESHOLD_PROBABILITY", "thresholds"]

DEFAULT_CONSECUTIVE = 30
"""Steps in a row over threshold that make an anomaly (the paper's e)."""

MIN_THRESHOLD_PROBABILITY = 1e-3
"""The chance per step that a sample of the learned distribution itself exceeds the least
threshold of its modality."""

MIN_THRESHOLDS: dict[str, float] = {
    name: float(math.sqrt(chi2.ppf(1.0 - MIN_THRESHOLD_PROBABILITY, part.stop - part.start)))
    for name, part in MODALITIES.items()
}
"""The least anomaly threshold epsilon of each modality, in Mahalanobis units.

For a sample of the learned Gaussian the squared distance of a modality with k
dimensions follows a chi-square law with k degrees of freedom; these are its
``1 - MIN_THRESHOLD_PROBABILITY`` quantiles (pose 4.93, wrench 4.70, gripper 3.72).
Eq. 4 takes the largest distance of the training trials; with two nearly identical
trials that maximum can fall below what the model's own spread produces, and sensor
noise alone would then fire. The floor grows with the number of dimensions because a
seven-dimensional pose deviates further than a two-dimensional gripper by chance."""

_NAMES = tuple(MODALITIES)


def thresholds(
    mean: np.ndarray, whitening: np.ndarray, trials: Sequence[np.ndarray], *, floor: bool = True
) -> dict[str, float]:
    """Eqs. 3-4: per modality the largest distance over all steps of all trials, never
    below :data:`MIN_THRESHOLDS` when ``floor`` (False: Eq. 4's value alone)."""
    largest = distances(mean, whitening, np.stack(trials)).max(axis=(0, 1))
    return {
        name: max(float(value), MIN_THRESHOLDS[name]) if floor else float(value)
        for name, value in zip(_NAMES, largest, strict=True)
    }
