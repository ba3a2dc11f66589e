"""The models and thresholds an evaluation compares on the same recorded runs.

A *variant* is a set of action models: the graph's own (``shipped``), or each action
fitted again on its first two trials (the paper's demonstration and repetition) and
refined with k nominal executions (``trials-2`` ... ``trials-6``, for k = 0 .. 4). A
*detector* is a variant, a way of setting thresholds and the run length e:

* one of the threshold rules of :mod:`cip_bt.learning.thresholds` on the Mahalanobis
  distance, or
* :data:`BASELINE`, what a user would try first: a fixed threshold per modality on the
  raw deviation from the mean (m and quaternion units, N and Nm, m), set to
  :data:`BASELINE_MARGIN` times the largest deviation of the training trials.

The runs are recorded once, tracking the graph's own models; every variant is measured
on those same states.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from cip_bt.evaluation.detect import deviation
from cip_bt.evaluation.runs import Record
from cip_bt.graph import TaskGraph
from cip_bt.learning import ActionModel, min_trial_steps
from cip_bt.learning.thresholds import rule_thresholds

__all__ = [
    "BASELINE",
    "BASELINE_MARGIN",
    "Detector",
    "refined_variants",
    "thresholds_of",
]

BASELINE = "fixed-raw"
"""The baseline's name among the rules."""

BASELINE_MARGIN = 1.5
"""The baseline's threshold: this many times the largest raw deviation in training."""


@dataclass(frozen=True)
class Detector:
    """A variant of the models, a threshold rule (or :data:`BASELINE`) and e."""

    variant: str
    rule: str
    consecutive: int

    @property
    def key(self) -> str:
        """A stable name, e.g. ``shipped/eq4-floor/e30``."""
        return f"{self.variant}/{self.rule}/e{self.consecutive}"


def thresholds_of(models: Mapping[str, ActionModel], rule: str) -> dict[str, np.ndarray]:
    """Epsilon per action, (M,) in the order of the models' layout, that ``rule`` makes."""
    out = {}
    for name, model in models.items():
        if rule == BASELINE:
            trials = np.stack(model.trials)
            largest = deviation(trials, np.broadcast_to(model.mean, trials.shape)).max(axis=(0, 1))
            # a modality that never deviated in training still needs a positive threshold
            out[name] = BASELINE_MARGIN * np.maximum(largest, 1e-9)
        else:
            eps = rule_thresholds(rule, model.mean, model.whitening, model.trials)
            out[name] = np.array([eps[n] for n in model.layout.modalities])
    return out


def calibration_trials(records: Sequence[Record], action: str) -> list[np.ndarray]:
    """The states of each start of ``action`` in ``records``, in order (one per run)."""
    trials = []
    for record in records:
        rows = [i for i, name in enumerate(record.actions) if name == action]
        if rows and not record.error:
            trials.append(record.states[rows])
    return trials


def refined_variants(
    graph: TaskGraph, calibration: Sequence[Record], *, refinements: int
) -> dict[str, dict[str, ActionModel]]:
    """``trials-(2 + k)`` for k = 0 .. ``refinements``: each action fitted on its first
    two trials, then refined with the k first nominal executions that ran it.

    An action too short to be fitted (fewer steps than :func:`min_trial_steps`: the
    head of a split close to its action's start) keeps the graph's model in every
    variant; it is shorter than e, so no threshold of it ever fires.

    Raises:
        ValueError: fewer calibration executions of an action than ``refinements``.
    """
    variants: dict[str, dict[str, ActionModel]] = {}
    for name, action in graph.actions.items():
        shipped = action.model
        if shipped.n_steps < min_trial_steps(shipped.rate_hz):
            for k in range(refinements + 1):
                variants.setdefault(f"trials-{2 + k}", {})[name] = shipped
            continue
        model = ActionModel.fit(
            list(shipped.trials[:2]),
            rate_hz=shipped.rate_hz,
            components_per_second=shipped.components_per_second,
            seed=shipped.seed,
            noise_floor=shipped.noise_floor,
        )
        extra = calibration_trials(calibration, name)
        if len(extra) < refinements:
            raise ValueError(
                f"action {name} ran in {len(extra)} calibration executions; "
                f"{refinements} refinements need as many"
            )
        for k in range(refinements + 1):
            if k:
                model = model.refine(extra[k - 1])
            variants.setdefault(f"trials-{2 + k}", {})[name] = model
    return variants
