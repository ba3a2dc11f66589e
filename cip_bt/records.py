"""Plain records that behaviours publish and the graph and teaching layers consume.

They carry no behaviour and import nothing above :mod:`cip_bt.state`, so behaviours,
the task graph and the teaching sessions can all speak them without depending on one
another.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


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


@dataclass(frozen=True)
class RetryRecord:
    """A loop restarted by a back edge: the task tries again from an earlier node.

    Attributes:
        loop: id of the node the loop restarts from.
        action: the back edge that led there.
        retry: which retry of that back edge this is in the run (1 for the first).
        retries: the back edge's retry limit.
    """

    loop: str
    action: str
    retry: int
    retries: int

    def to_dict(self) -> dict[str, Any]:
        """Plain types for logs and YAML."""
        return {
            "loop": self.loop,
            "action": self.action,
            "retry": int(self.retry),
            "retries": int(self.retries),
        }


@dataclass(frozen=True)
class RetryLimitRecord:
    """A back edge came round once more after its last retry: the task failed there.

    The robot was held where the back edge ended.

    Attributes:
        loop: id of the node the loop would have restarted from.
        action: the back edge.
        retries: its retry limit, all of them used.
    """

    loop: str
    action: str
    retries: int

    def to_dict(self) -> dict[str, Any]:
        """Plain types for logs and YAML."""
        return {"loop": self.loop, "action": self.action, "retries": int(self.retries)}

    def describe(self) -> str:
        """One line for a person."""
        return (
            f"retry limit reached: {self.action} led back to {self.loop} once more after "
            f"{self.retries} retries"
        )


@dataclass(frozen=True)
class PolicyRecord:
    """What a policy did with the robot after an anomaly, while the question waits.

    Published when the policy takes the robot (``status`` "running", before its first
    command) and again when it ends ("done", or "stopped" when it was stopped or a
    fault ended it). The robot is held at the end either way.

    Attributes:
        policy: the policy ("retreat" or "reject").
        action: the action whose anomaly it answered.
        t_anomaly: the step of that anomaly.
        pose: the named pose the policy went to last ("safe", "start", ...).
        status: "running", "done" or "stopped".
        measurements: the samples measured while the policy moved the robot, one per
            tick, shape (M, 15): what happened after the anomaly. Never a completion of
            the action: a policy does not resume it.
    """

    policy: str
    action: str
    t_anomaly: int
    pose: str
    status: str
    measurements: np.ndarray = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """Plain types for logs and YAML (the measurements summarised by their count)."""
        return {
            "policy": self.policy,
            "action": self.action,
            "t_anomaly": int(self.t_anomaly),
            "pose": self.pose,
            "status": self.status,
            "n_measurements": int(len(self.measurements)),
        }

    def describe(self) -> str:
        """One line for a person."""
        verb = {"reject": "rejected the part", "retreat": "retreated"}.get(self.policy, self.policy)
        return f"{verb} after the anomaly in {self.action}; at {self.pose} ({self.status})"
