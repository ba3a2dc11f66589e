"""What makes an anomaly (Sect. 4.2): thresholds per modality and the run length e.

A modality is anomalous when its Mahalanobis distance exceeds its threshold epsilon for
:data:`DEFAULT_CONSECUTIVE` steps in a row. A *threshold rule* turns an action's
training trials into the thresholds; the rules are named (:data:`THRESHOLD_RULES`):

``eq4``
    The paper's Eqs. 3-4 alone: the largest distance of any training sample.
``eq4-floor`` (the default, :data:`DEFAULT_THRESHOLD_RULE`)
    Eq. 4, never below :data:`MIN_THRESHOLDS` (a chi-square quantile per modality).
``predictive``
    Eq. 4 with the floor, inflated for few trials by ``sqrt((n + 1) / (n - 1))``: the
    trials pulled the mean towards themselves, so a training sample's residual has the
    variance ``(1 - 1/n) sigma^2`` and a new sample's ``(1 + 1/n) sigma^2`` (the
    Student-t predictive argument; one trial is treated as two). The inflation
    vanishes as trials accumulate.
``chi2-action``
    Eq. 4 with a floor that is the chi-square quantile of the per-step predictive
    distribution at a chance :data:`ACTION_FALSE_ALARM` per action, Bonferroni-split
    over its N steps: ``sqrt(chi2.ppf(1 - alpha / N, k))``.

The model computes the thresholds; the monitor counts the runs.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy.stats import chi2

from cip_bt.learning.distance import distances
from cip_bt.state import BASE_LAYOUT, StateLayout, layout_of_width

__all__ = [
    "ACTION_FALSE_ALARM",
    "DEFAULT_CONSECUTIVE",
    "DEFAULT_THRESHOLD_RULE",
    "MIN_THRESHOLDS",
    "MIN_THRESHOLD_PROBABILITY",
    "THRESHOLD_RULES",
    "check_rule",
    "min_thresholds",
    "rule_thresholds",
    "thresholds",
]

DEFAULT_CONSECUTIVE = 30
"""Steps in a row over threshold that make an anomaly (the paper's e)."""

MIN_THRESHOLD_PROBABILITY = 1e-3
"""The chance per step that a sample of the learned distribution itself exceeds the least
threshold of its modality."""

ACTION_FALSE_ALARM = 1e-2
"""The ``chi2-action`` rule's chance that one sample of a whole action, drawn from the
learned distribution, exceeds the threshold somewhere."""



def min_thresholds(layout: StateLayout = BASE_LAYOUT) -> dict[str, float]:
    """The least threshold of each modality of ``layout`` (see :data:`MIN_THRESHOLDS`):
    the same chi-square quantile for a modality of k dimensions whatever sensor it is
    (the vision modality's two chromaticity dimensions get the gripper's 3.72)."""
    return {
        name: float(math.sqrt(chi2.ppf(1.0 - MIN_THRESHOLD_PROBABILITY, k)))
        for name, k in zip(layout.modalities, layout.sizes, strict=True)
    }


MIN_THRESHOLDS: dict[str, float] = min_thresholds(BASE_LAYOUT)
"""The least anomaly threshold epsilon of each modality, in Mahalanobis units.

For a sample of the learned Gaussian the squared distance of a modality with k
dimensions follows a chi-square law with k degrees of freedom; these are its
``1 - MIN_THRESHOLD_PROBABILITY`` quantiles (pose 4.93, wrench 4.74, gripper 3.72).
Eq. 4 takes the largest distance of the training trials; with two nearly identical
trials that maximum can fall below what the model's own spread produces, and sensor
noise alone would then fire. The floor grows with the number of dimensions because a
seven-dimensional pose deviates further than a two-dimensional gripper by chance."""

DEFAULT_THRESHOLD_RULE = "eq4-floor"
"""The rule models are fitted with unless told otherwise."""


def _largest(mean: np.ndarray, whitening: np.ndarray, trials: Sequence[np.ndarray]) -> np.ndarray:
    """Eq. 4 per modality: the largest distance over all steps of all trials, (M,)."""
    return distances(mean, whitening, np.stack(trials)).max(axis=(0, 1))


def _eq4(largest: np.ndarray, n_trials: int, n_steps: int, layout: StateLayout) -> np.ndarray:
    return largest


def _eq4_floor(
    largest: np.ndarray, n_trials: int, n_steps: int, layout: StateLayout
) -> np.ndarray:
    return np.maximum(largest, list(_least(layout)))


def _predictive(
    largest: np.ndarray, n_trials: int, n_steps: int, layout: StateLayout
) -> np.ndarray:
    n = max(n_trials, 2)
    return _eq4_floor(largest, n_trials, n_steps, layout) * math.sqrt((n + 1) / (n - 1))


def _chi2_action(
    largest: np.ndarray, n_trials: int, n_steps: int, layout: StateLayout
) -> np.ndarray:
    level = 1.0 - ACTION_FALSE_ALARM / max(n_steps, 1)
    floor = [math.sqrt(chi2.ppf(level, k)) for k in layout.sizes]
    return np.maximum(largest, floor)


@functools.cache
def _least(layout: StateLayout) -> tuple[float, ...]:
    return tuple(min_thresholds(layout).values())


_RULES: dict[str, Callable[[np.ndarray, int, int, StateLayout], np.ndarray]] = {
    "eq4": _eq4,
    "eq4-floor": _eq4_floor,
    "predictive": _predictive,
    "chi2-action": _chi2_action,
}

THRESHOLD_RULES: tuple[str, ...] = tuple(_RULES)
"""The rule names; their order is their code in saved arrays (new rules go at the end)."""


def check_rule(rule: object, name: str = "threshold_rule") -> str:
    """``rule`` if it names a threshold rule.

    Raises:
        TypeError: not a str.
        ValueError: not one of :data:`THRESHOLD_RULES` (the message lists them).
    """
    if not isinstance(rule, str):
        raise TypeError(f"{name} must be a str, got {type(rule).__name__}")
    if rule not in _RULES:
        raise ValueError(f"{name} must be one of {', '.join(THRESHOLD_RULES)}; got {rule!r}")
    return rule


def rule_thresholds(
    rule: str, mean: np.ndarray, whitening: np.ndarray, trials: Sequence[np.ndarray]
) -> dict[str, float]:
    """The thresholds ``rule`` makes of an action's training ``trials`` (each (N, D) on
    the time axis of ``mean``), per modality name of the layout of width D.

    Raises:
        TypeError, ValueError: ``rule`` is not a rule's name.
    """
    make = _RULES[check_rule(rule, "rule")]
    layout = layout_of_width(mean.shape[-1], where="mean")
    values = make(_largest(mean, whitening, trials), len(trials), len(mean), layout)
    return {name: float(value) for name, value in zip(layout.modalities, values, strict=True)}


def thresholds(
    mean: np.ndarray, whitening: np.ndarray, trials: Sequence[np.ndarray], *, floor: bool = True
) -> dict[str, float]:
    """Eqs. 3-4: per modality the largest distance over all steps of all trials, never
    below :data:`MIN_THRESHOLDS` when ``floor`` (False: Eq. 4's value alone)."""
    return rule_thresholds("eq4-floor" if floor else "eq4", mean, whitening, trials)
