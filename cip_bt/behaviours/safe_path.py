"""The safe path a policy moves the robot along: up, across at a clearance height, down.

A policy takes the robot from wherever an anomaly stopped it to a named pose. A
straight line could sweep the hand (and what it holds) through the fixtures it was
working among, so the path goes first straight up to a clearance height (the
highest of the given clearance, the start and the goal), then across at that height,
turning the hand on the way, and last straight down to the goal. Each segment follows
a minimum-jerk profile at no more than the given speed, one target per 50 Hz tick,
which the robot's own controller (the impedance controller in simulation) follows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cip_bt.state import (
    CONTROL_RATE_HZ,
    ORIENTATION,
    POSITION,
    quat_angle,
    quat_continuous,
    quat_slerp,
)
from cip_bt.validation import check_scalar

DEFAULT_CLEARANCE = 0.25
"""The height [m] a safe path crosses at, unless start or goal are higher."""
DEFAULT_SPEED = 0.25
"""The largest speed [m/s] along a safe path (the minimum-jerk peak)."""
DEFAULT_TURN_SPEED = 0.8
"""The largest turning rate [rad/s] along a safe path."""


@dataclass(frozen=True)
class PathLimits:
    """How a safe path is shaped.

    Attributes:
        clearance: the height the path crosses at [m], unless start or goal are higher.
        speed: the largest speed along the path [m/s].
        turn_speed: the largest turning rate [rad/s].
    """

    clearance: float = DEFAULT_CLEARANCE
    speed: float = DEFAULT_SPEED
    turn_speed: float = DEFAULT_TURN_SPEED

    def __post_init__(self) -> None:
        check_scalar(self.clearance, "clearance", float, min_val=0.0, max_val=2.0)
        check_scalar(self.speed, "speed", float, min_val=0.01, max_val=1.0)
        check_scalar(self.turn_speed, "turn_speed", float, min_val=0.05, max_val=5.0)


def safe_path(start: np.ndarray, goal: np.ndarray, *, limits: PathLimits) -> np.ndarray:
    """The poses (N, 7) of a safe path from ``start`` to ``goal``, one per tick.

    Args:
        start: the pose the robot is at, position (3,) then quaternion (4,).
        goal: the pose to reach, the same way.
        limits: clearance and speeds.

    Returns:
        Position and quaternion per tick, the first one tick after ``start``, the last
        equal to ``goal`` (the quaternion on ``start``'s hemisphere); at least one row.
    """
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    p0, q0 = start[POSITION], start[ORIENTATION]
    p1, q1 = goal[POSITION], goal[ORIENTATION]
    height = max(limits.clearance, float(p0[2]), float(p1[2]))
    above_start = np.array([p0[0], p0[1], height])
    above_goal = np.array([p1[0], p1[1], height])
    legs = [
        (p0, above_start, q0, q0),
        (above_start, above_goal, q0, q1),
        (above_goal, p1, q1, q1),
    ]
    rows = [_segment(a, b, qa, qb, limits) for a, b, qa, qb in legs]
    path = np.concatenate([r for r in rows if len(r)] or [goal[None, :7]])
    # never a jump between q and -q from one target to the next
    path[:, ORIENTATION] = quat_continuous(path[:, ORIENTATION], q0)
    return path


def _segment(
    a: np.ndarray, b: np.ndarray, qa: np.ndarray, qb: np.ndarray, limits: PathLimits
) -> np.ndarray:
    """One straight segment with a minimum-jerk profile; empty if it has no length."""
    distance = float(np.linalg.norm(b - a))
    angle = float(quat_angle(qa, qb))
    if distance < 1e-6 and angle < 1e-6:
        return np.zeros((0, 7))
    # a minimum-jerk profile peaks at 1.875 times its mean speed
    seconds = 1.875 * max(distance / limits.speed, angle / limits.turn_speed)
    ticks = max(1, math.ceil(seconds * CONTROL_RATE_HZ))
    s = np.arange(1, ticks + 1) / ticks
    blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
    poses = np.empty((ticks, 7))
    poses[:, POSITION] = a + blend[:, None] * (b - a)
    poses[:, ORIENTATION] = quat_slerp(qa, qb, blend)
    return poses

