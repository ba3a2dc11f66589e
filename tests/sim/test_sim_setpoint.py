"""Tests of the rate-limited setpoint interpolation."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cip_bt.sim.config import load_robot_config
from cip_bt.sim.setpoint import SetpointInterpolator
from cip_bt.state import CONTROL_RATE_HZ

PERIOD = 1.0 / CONTROL_RATE_HZ


@pytest.fixture()
def interpolator():
    limits = load_robot_config().setpoint
    it = SetpointInterpolator(params=limits, period=PERIOD, substeps=20)
    it.reset(position=np.zeros(3), rotation=np.eye(3))
    return it


def test_a_smoothly_moving_goal_is_tracked_without_distortion(interpolator):
    """Demonstration speeds (here up to 0.4 m/s) pass through one tick behind."""
    times = np.arange(0, 150) * PERIOD
    # A minimum-jerk move of 0.5 m in 3 s peaks at 0.31 m/s.
    s = np.clip(times / 3.0, 0, 1)
    path = (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * np.array([0.5, 0.0, 0.0])
    reached = []
    for goal in path:
        interpolator.set_goal(position=goal, rotation=np.eye(3))
        interpolator.advance()
        reached.append(interpolator.position.copy())
    np.testing.assert_allclose(np.array(reached), path, atol=1e-9)


def test_steps_within_a_tick_are_linear_and_end_at_the_new_setpoint(interpolator):
    interpolator.set_goal(position=np.array([0.001, 0.0, 0.0]), rotation=np.eye(3))
    start, rotation, steps, velocity, _ = interpolator.advance()
    np.testing.assert_allclose(start, 0.0)
    np.testing.assert_allclose(rotation, np.eye(3))
    np.testing.assert_allclose(steps[-1, :3], [0.001, 0.0, 0.0])
    np.testing.assert_allclose(np.diff(steps[:, 0]), 0.001 / 20)
    np.testing.assert_allclose(velocity[:3], [0.05, 0.0, 0.0])


def test_a_far_turn_is_rate_limited_and_completed(interpolator):
    limits = interpolator.params
    goal = pin.exp3(np.array([0.0, 0.0, np.pi / 2]))
    interpolator.set_goal(position=np.zeros(3), rotation=goal)
    rates = []
    for _ in range(100):
        _, _, _, velocity, _ = interpolator.advance()
        rates.append(np.linalg.norm(velocity[3:]))
    assert max(rates) <= limits.max_angular_speed + 1e-9
    assert rates[0] <= limits.max_angular_acceleration * PERIOD + 1e-9
    np.testing.assert_allclose(interpolator.rotation, goal, atol=1e-9)


def test_reset_stops_at_once(interpolator):
    interpolator.set_goal(position=np.array([1.0, 0.0, 0.0]), rotation=np.eye(3))
    for _ in range(5):
        interpolator.advance()
    here = interpolator.position.copy()
    interpolator.reset(position=here, rotation=np.eye(3))
    _, _, steps, velocity, _ = interpolator.advance()
    np.testing.assert_allclose(steps, 0.0)
    np.testing.assert_allclose(velocity, 0.0)
