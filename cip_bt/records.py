"""Plain records that behaviours publish and the graph and teaching layers consume.

They carry no behaviour and import nothing above :mod:`cip_bt.state`, so behaviours,
the task graph and the teaching sessions can all speak them without depending on one
another.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cip_bt.validation import check_scalar


def plain(value: Any) -> Any:
    """``value`` with numpy scalars and arrays, tuples and keys made plain for YAML/JSON."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def split_step(t_thresh: int, *, consecutive: int, alpha: float) -> int:
    """The step where a decision state goes, Eq. 5: ``t_alpha = t_thresh + alpha * e``.

    Rounded to the nearest step; with ``0 < alpha < 1`` it lies in
    ``[t_thresh, t_anomaly]`` where ``t_anomaly = t_thresh + e - 1``.

    Raises:
        TypeError: ``t_thresh`` or ``consecutive`` not an int, ``alpha`` not a number.
        ValueError: ``alpha`` not in (0, 1), ``consecutive`` below 1.
    """
    check_scalar(t_thresh, "t_thresh", int)
    check_scalar(alpha, "alpha", float, min_val=0, max_val=1, include_boundaries="neither")
    check_scalar(consecutive, "consecutive", int, min_val=1)
    return int(t_thresh) + min(int(round(alpha * consecutive)), consecutive - 1)


@dataclass(frozen=True)
class AnomalyRecord:
    """An anomaly sensed while an action executed (Sect. 4.2), as the guard publishes it.

    Attributes:
        action: name of the action that was executing.
        t_thresh: first step of the run of distances over the threshold.
        t_anomaly: the step at which the anomaly fired and the robot was held.
        t_alpha: the step where a decision state would split the action (Eq. 5).
        modality: the modality that fired ("pose", "wrench" or "gripper").
        ratios: D/epsilon of every modality at ``t_anomaly``.
        measurements: the samples this execution measured in the action, steps
            ``0 .. t_anomaly``, shape (t_anomaly + 1, 15).
    """

    action: str
    t_thresh: int
    t_anomaly: int
    t_alpha: int
    modality: str
    ratios: dict[str, float]
    measurements: np.ndarray = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """Plain types for logs and YAML (the measurements are summarised by their count)."""
        return {
            "action": self.action,
            "t_thresh": int(self.t_thresh),
            "t_anomaly": int(self.t_anomaly),
            "t_alpha": int(self.t_alpha),
            "modality": self.modality,
            "ratios": {k: round(float(v), 4) for k, v in self.ratios.items()},
            "n_measurements": int(len(self.measurements)),
        }

    def describe(self) -> str:
        """One line for a person: where, what and how far over the thresholds."""
        ratios = ", ".join(f"{k} {v:.2f}" for k, v in self.ratios.items())
        return (
            f"anomaly in {self.action} at step {self.t_anomaly} "
            f"(over threshold since step {self.t_thresh}), modality {self.modality}; "
            f"D/epsilon: {ratios}"
        )


@dataclass(frozen=True)
class FaultRecord:
    """A fault inside a behaviour: the robot raised, measured NaN, or a model failed.

    Attributes:
        node: name of the behaviour where it happened.
        step: the action step (or -1 outside an action).
        reason: a one-line description, including the exception's message; when the
            hold that followed failed too, it says both.
        call: what failed: the robot call ``"measure"``, ``"command"`` or ``"hold"``,
            ``"monitor"`` (the anomaly monitor), or ``"node"`` (the code of a node
            hosting cip_bt behaviours in another runtime, such as BehaviorTree.CPP).
    """

    node: str
    step: int
    reason: str
    call: str

    def to_dict(self) -> dict[str, Any]:
        """Plain types for logs and YAML."""
        return {
            "node": self.node,
            "step": int(self.step),
            "call": self.call,
            "reason": self.reason,
        }


@dataclass(frozen=True)
class DecisionRecord:
    """A choice made in a decision state (Eq. 6).

    Attributes:
        decision: id of the decision state.
        modality: the modality compared.
        chosen: name of the chosen outgoing action.
        distances: Euclidean distance to each outgoing action's first mean sample.
        measured: the measured modality values the choice was made on.
    """

    decision: str
    modality: str
    chosen: str
    distances: dict[str, float]
    measured: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        """Plain types for logs and YAML."""
        return {
            "decision": self.decision,
            "modality": self.modality,
            "chosen": self.chosen,
            "distances": {k: float(v) for k, v in self.distances.items()},
            "measured": [float(v) for v in self.measured],
        }
