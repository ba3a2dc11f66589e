"""Rate-limited interpolation from commanded targets to controller setpoints.

A target arrives once per 50 Hz tick. Within the tick the setpoint moves on a straight
line (and a constant-rate rotation) towards it, at most at the configured speed. The
speed rises and falls with the configured acceleration, so a far target (a 10 cm jump,
a 90 degree turn) gives a smooth start and a smooth stop. The braking distance is
measured beyond the motion of the target itself, so a target that moves smoothly
below the speed limit is tracked one tick behind without distortion.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from cip_bt.sim.config import SetpointParams


def _limited_speed(
    *,
    distance: float,
    target_speed: float,
    previous_speed: float,
    max_speed: float,
    max_acceleration: float,
    period: float,
) -> float:
    """The speed of the next period towards a target ``distance`` away."""
    # The fastest speed from which steps of falling speed (by a T each) still stop
    # within the distance: a T^2 n (n + 1) / 2 <= distance at speed n a T.
    unit = max_acceleration * period
    steps = math.sqrt(0.25 + 2.0 * distance / (unit * period)) - 0.5
    braking = unit * steps + target_speed
    allowed = min(max_speed, previous_speed + max_acceleration * period, braking)
    return min(distance / period, allowed)


class SetpointInterpolator:
    """Turns 50 Hz pose targets into per-physics-step setpoints.

    Args:
        params: speed and acceleration limits.
        period: the tick period [s].
        substeps: physics steps per tick.
    """

    def __init__(self, *, params: SetpointParams, period: float, substeps: int) -> None:
        self.params = params
        self.period = period
        self.substeps = substeps
        self._fractions = np.arange(1, substeps + 1, dtype=np.float64) / substeps
        self.position = np.zeros(3)
        self.rotation = np.eye(3)
        self.goal_position = np.zeros(3)
        self.goal_rotation = np.eye(3)
        self._last_goal_position = np.zeros(3)
        self._last_goal_rotation = np.eye(3)
        self._speed = 0.0
        self._angular_speed = 0.0
        self._velocity = np.zeros(6)

    def reset(self, *, position: np.ndarray, rotation: np.ndarray) -> None:
        """Stop at ``position`` (3,) and ``rotation`` (3, 3): setpoint and goal both."""
        self.position = np.array(position, dtype=np.float64)
        self.rotation = np.array(rotation, dtype=np.float64)
        self.goal_position = self.position.copy()
        self.goal_rotation = self.rotation.copy()
        self._last_goal_position = self.position.copy()
        self._last_goal_rotation = self.rotation.copy()
        self._speed = 0.0
        self._angular_speed = 0.0
        self._velocity = np.zeros(6)

    def set_goal(self, *, position: np.ndarray, rotation: np.ndarray) -> None:
        """Set the pose to move towards from the next tick on."""
        self.goal_position = np.array(position, dtype=np.float64)
        self.goal_rotation = np.array(rotation, dtype=np.float64)

    def _limited_step(
        self,
        delta: np.ndarray,
        moved: np.ndarray,
        previous: float,
        max_speed: float,
        max_acceleration: float,
    ) -> tuple[np.ndarray, float]:
        """The step along ``delta`` for one tick, and its speed.

        ``moved`` is how far the goal itself moved since the last tick.
        """
        period = self.period
        distance = _norm(delta)
        speed = _limited_speed(
            distance=distance,
            target_speed=_norm(moved) / period,
            previous_speed=previous,
            max_speed=max_speed,
            max_acceleration=max_acceleration,
            period=period,
        )
        if distance == 0.0:
            return np.zeros(3), speed
        return delta * (speed * period / distance), speed

    def advance(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Move one tick towards the goal.

        Returns:
            ``position`` (3,) and ``rotation`` (3, 3): the setpoint at the start of the
            tick; ``steps`` (substeps, 6): the displacement from there at each physics
            step, [linear; rotation vector in the world frame]; ``velocity`` (6,) and
            ``acceleration`` (6,): the setpoint's velocity in this tick and its change
            from the last tick, per second [linear; angular].
        """
        p = self.params
        goal_rotation = self.goal_rotation
        step, speed = self._limited_step(
            self.goal_position - self.position, self.goal_position - self._last_goal_position,
            self._speed, p.max_linear_speed, p.max_linear_acceleration,
        )
        rotvec = pin.log3(goal_rotation.dot(self.rotation.T))
        turned = pin.log3(goal_rotation.dot(self._last_goal_rotation.T))
        turn, rate = self._limited_step(
            rotvec, turned, self._angular_speed, p.max_angular_speed,
            p.max_angular_acceleration,
        )
        motion = np.concatenate([step, turn])
        steps = self._fractions[:, None] * motion
        position, rotation = self.position, self.rotation
        self.position = position + step
        if rate > 0.0:
            self.rotation = pin.exp3(turn).dot(rotation)
        self._speed = speed
        self._angular_speed = rate
        self._last_goal_position = self.goal_position
        self._last_goal_rotation = goal_rotation
        velocity = motion / self.period
        acceleration = (velocity - self._velocity) / self.period
        self._velocity = velocity
        return position, rotation, steps, velocity, acceleration


def _norm(vector: np.ndarray) -> float:
    """Euclidean norm of a 3-vector (math.hypot is cheaper than numpy for one)."""
    x, y, z = vector.tolist()
    return math.hypot(x, y, z)
