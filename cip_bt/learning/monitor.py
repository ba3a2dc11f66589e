"""On-line anomaly detection against an action model (Sect. 4.2).

At every step t of an execution the monitor computes, per modality i, the ratio
``D_M(i, t) / epsilon_i`` of the Mahalanobis distance (Eq. 2) to the action's threshold
(Eqs. 3-4). A modality whose ratio exceeds 1 for ``consecutive`` (the paper's e = 30)
calls in a row raises an :class:`Anomaly`.

The monitor fires once and then latches: the firing call and every later call return
the same record (also kept in :attr:`AnomalyMonitor.anomaly`) without evaluating the
measurement, until :meth:`AnomalyMonitor.reset`. A caller that halts the robot on a
non-None result therefore never misses the anomaly by calling once too often.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from operator import truediv
from typing import Any

import numpy as np

from cip_bt.learning.action_model import ActionModel
from cip_bt.learning.thresholds import DEFAULT_CONSECUTIVE
from cip_bt.validation import check_scalar

__all__ = ["DEFAULT_CONSECUTIVE", "Anomaly", "AnomalyMonitor"]


@dataclass(frozen=True)
class Anomaly:
    """A detected anomaly.

    Attributes:
        t_thresh: the first step of the run over threshold that fired.
        t_anomaly: the step at which the run reached ``consecutive`` steps.
        modality: the modality that fired; of several firing at once, the one with the
            largest ratio.
        ratios: ``D_M / epsilon`` of every modality at ``t_anomaly``.
    """

    t_thresh: int
    t_anomaly: int
    modality: str
    ratios: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Return a plain dictionary (ints, str, floats), e.g. for YAML or a blackboard."""
        return {
            "t_thresh": self.t_thresh,
            "t_anomaly": self.t_anomaly,
            "modality": self.modality,
            "ratios": dict(self.ratios),
        }


class AnomalyMonitor:
    """Watches one execution of an action, one call per control step.

    Call :meth:`update` once per control step with the step index on the model's time
    axis. The modalities are those of the model's layout: a vision model's monitor
    watches the vision modality under the same rules. Runs count calls, not step
    numbers: a run is broken only by a call whose ratio is at most 1. A model shorter
    than ``consecutive`` steps (a short part after a split) can never fire.

    Args:
        model: the action model being executed.
        consecutive: how many calls in a row a modality must be over its threshold.

    Attributes:
        model: the action model.
        consecutive: the run length that fires.
        anomaly: the latched :class:`Anomaly`, or None while nothing has fired.
    """

    def __init__(self, model: ActionModel, *, consecutive: int = DEFAULT_CONSECUTIVE) -> None:
        check_scalar(consecutive, "consecutive", int, min_val=1)
        self.model = model
        self.consecutive = int(consecutive)
        self.anomaly: Anomaly | None = None
        self._names = names = tuple(model.layout.modalities)
        self._indices = tuple(range(len(names)))
        self._no_runs = (0,) * len(names)
        self._thresholds = [model.thresholds[name] for name in names]
        self._runs = [0] * len(names)
        self._starts = [0] * len(names)
        self._ratios = [0.0] * len(names)
        # Built now, not at step 0; the model's arrays are read-only, so they stay valid.
        self._distances = model.step_distances

    def reset(self) -> None:
        """Forget all runs and any latched anomaly, for a new execution."""
        self.anomaly = None
        self._runs = [0] * len(self._names)
        self._starts = [0] * len(self._names)
        self._ratios = [0.0] * len(self._names)

    @property
    def ratios(self) -> dict[str, float]:
        """``D_M / epsilon`` per modality at the last evaluated step."""
        return dict(zip(self._names, self._ratios, strict=True))

    @property
    def runs(self) -> dict[str, int]:
        """Length of the current run over threshold per modality."""
        return dict(zip(self._names, self._runs, strict=True))

    def update(self, t: int, x: np.ndarray) -> Anomaly | None:
        """Check the measurement ``x`` at step ``t`` of the action.

        Args:
            t: the step of the model's time axis, in [0, n_steps).
            x: the measured state sample, shape (D,) of the model's layout.

        Returns:
            The :class:`Anomaly` on the step it fires and on every later call until
            :meth:`reset`; otherwise None.

        Raises:
            TypeError: ``t`` not an int.
            ValueError: ``t`` not in [0, n_steps), ``x`` not shape (D,), NaN or inf in
                ``x``, or its quaternion's norm far from 1. Nothing changes.
        """
        return self._judge(t, self._distances.at(t, x))

    def update_measured(self, t: int, x: np.ndarray) -> Anomaly | None:
        """:meth:`update` for a sample known to be a float64 array of D finite numbers
        (what :class:`~cip_bt.behaviours.robot_io.RobotIO` passes on): the same result,
        without checking the shape and finiteness again. ValueError for a step out of
        range or a quaternion far from unit, as :meth:`update`."""
        return self._judge(t, self._distances.at_finite(t, x))

    def _judge(self, t: int, distances: tuple[float, ...]) -> Anomaly | None:
        if self.anomaly is not None:
            return self.anomaly
        self._ratios = ratios = list(map(truediv, distances, self._thresholds))
        runs, starts = self._runs, self._starts
        if max(ratios) <= 1.0:  # the usual step: no modality over threshold, every run ends
            runs[:] = self._no_runs
            return None
        fired = -1
        for i, ratio in zip(self._indices, ratios, strict=True):
            if ratio <= 1.0:
                runs[i] = 0
                continue
            if not runs[i]:
                starts[i] = t
            runs[i] += 1
            if runs[i] >= self.consecutive and (fired < 0 or ratio > ratios[fired]):
                fired = i
        if fired >= 0:
            self.anomaly = Anomaly(
                t_thresh=starts[fired],
                t_anomaly=t,
                modality=self._names[fired],
                ratios=dict(zip(self._names, ratios, strict=True)),
            )
        return self.anomaly
