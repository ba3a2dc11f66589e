"""A task's policies at an anomaly: which one for which action, and the poses they use.

:class:`TaskPolicies` says what the robot does at an anomaly while its question waits
(:mod:`cip_bt.behaviours.at_anomaly`): a ``default`` for the task, overridden per
action by name. An override of an action holds for the parts it is later split into
(an extension splits ``s1`` into ``s1A`` and ``s1B``; the edit log says so). The poses
are named: ``start`` is taught (the first action's first sample, where every run
begins); the others are configured here, a position and optionally an orientation (the
hand keeps its own without one).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from cip_bt.behaviours import POLICIES, PathLimits
from cip_bt.errors import GraphError
from cip_bt.graph import TaskGraph, ancestry, split_parents

TAUGHT_POSES = ("start",)
"""Pose names the task knows from what was taught: ``start``, the first action's first
sample (where the robot waits between runs)."""


@dataclass(frozen=True)
class NamedPose:
    """A pose the policies can go to.

    Attributes:
        position: x, y, z [m], in the robot's frame.
        orientation: a unit quaternion (qw, qx, qy, qz), or None: the hand keeps the
            orientation it has when it sets off.
    """

    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        position = tuple(float(v) for v in self.position)
        if len(position) != 3 or not all(map(math.isfinite, position)):
            raise ValueError(f"position must be 3 finite numbers, got {self.position!r}")
        object.__setattr__(self, "position", position)
        if self.orientation is not None:
            q = tuple(float(v) for v in self.orientation)
            norm = math.sqrt(sum(v * v for v in q)) if len(q) == 4 else 0.0
            if len(q) != 4 or not all(map(math.isfinite, q)) or abs(norm - 1.0) > 1e-3:
                raise ValueError(
                    f"orientation must be a unit quaternion (qw, qx, qy, qz), got "
                    f"{self.orientation!r}"
                )
            object.__setattr__(self, "orientation", q)

    def goal(self) -> np.ndarray:
        """Position and quaternion (7,); NaN for an orientation left to the hand."""
        q = self.orientation if self.orientation is not None else (math.nan,) * 4
        return np.array([*self.position, *q])


@dataclass(frozen=True)
class TaskPolicies:
    """What the robot does at an anomaly while the question waits (see the module).

    Attributes:
        default: the task's policy: ``hold`` (as CIP does: wait where it stopped),
            ``retreat`` or ``reject``.
        actions: per action name, the policy that overrides the default.
        poses: the configured poses by name (``start`` is taught, never configured).
        retreat_to: the pose ``retreat`` goes to (``start`` or a configured one).
        reject_to: the pose where ``reject`` lets the part go (a configured one).
        limits: how the safe paths are shaped (clearance height, speeds).
    """

    default: str = "hold"
    actions: Mapping[str, str] = field(default_factory=dict)
    poses: Mapping[str, NamedPose] = field(default_factory=dict)
    retreat_to: str = "safe"
    reject_to: str = "reject"
    limits: PathLimits = field(default_factory=PathLimits)

    def __post_init__(self) -> None:
        object.__setattr__(self, "actions", MappingProxyType(dict(self.actions)))
        object.__setattr__(self, "poses", MappingProxyType(dict(self.poses)))
        for where, policy in [("default", self.default), *self._overrides()]:
            if policy not in POLICIES:
                raise ValueError(f"{where}: {policy!r} is not a policy; policies: {POLICIES}")
        taught = sorted(set(self.poses) & set(TAUGHT_POSES))
        if taught:
            raise ValueError(f"poses: {taught[0]!r} is taught, not configured")
        used = self.used()
        if "retreat" in used and self.retreat_to not in (*self.poses, *TAUGHT_POSES):
            raise ValueError(
                f"retreat_to: no pose {self.retreat_to!r}; configure it under poses "
                f"(configured: {sorted(self.poses) or 'none'}) or retreat to start"
            )
        if "reject" in used and self.reject_to not in self.poses:
            raise ValueError(
                f"reject_to: no pose {self.reject_to!r}; configure where rejects go "
                f"under poses (configured: {sorted(self.poses) or 'none'})"
            )

    def _overrides(self) -> list[tuple[str, str]]:
        return [(f"actions.{name}", policy) for name, policy in self.actions.items()]

    def used(self) -> set[str]:
        """The policies the default and the overrides name."""
        return {self.default, *self.actions.values()}

    def with_changes(self, **changes: object) -> TaskPolicies:
        """A copy with some fields changed (checked again)."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def resolve(self, graph: TaskGraph) -> dict[str, str]:
        """The policy of every action of ``graph``: its override, the override of the
        action it was split from (and so on), or the default.

        Raises:
            GraphError: an override names an action the graph neither has nor had.
        """
        known = set(graph.actions) | {p for p, _ in split_parents(graph.edits).values()}
        unknown = sorted(set(self.actions) - known)
        if unknown:
            raise GraphError(
                f"actions.{unknown[0]}: {graph.name!r} (revision {graph.revision}) has no "
                f"action {unknown[0]!r} and had none; actions: {', '.join(graph.actions)}"
            )
        out = {}
        for name in graph.actions:
            chosen = next(
                (self.actions[a] for a in ancestry(graph.edits, name) if a in self.actions),
                self.default,
            )
            out[name] = chosen
        return out

    def goals(self, graph: TaskGraph) -> dict[str, np.ndarray]:
        """Every pose's goal (7,) by name, the taught ``start`` included."""
        first = graph.outgoing(graph.start.id)[0]
        goals = {name: pose.goal() for name, pose in self.poses.items()}
        goals["start"] = np.array(first.model.mean[0, :7], dtype=np.float64)
        return goals
