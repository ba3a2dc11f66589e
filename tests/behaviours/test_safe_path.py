"""The safe path of the policies: up, across at the clearance height, down; never
faster than its limits, ending exactly at the goal."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.behaviours import PathLimits, safe_path
from cip_bt.state import CONTROL_RATE_HZ, quat_angle

DOWN = np.array([0.0, 1.0, 0.0, 0.0])
TURNED = np.array([0.0, 0.0, 1.0, 0.0])  # down, turned by 180 degrees about z


def pose(x, y, z, q=DOWN):
    return np.array([x, y, z, *q])


def test_it_rises_crosses_and_descends():
    limits = PathLimits(clearance=0.3, speed=0.2)
    path = safe_path(pose(0.5, -0.25, 0.06), pose(0.25, 0.0, 0.11, TURNED), limits=limits)
    np.testing.assert_allclose(path[-1, :3], (0.25, 0.0, 0.11), atol=1e-12)
    assert abs(np.dot(path[-1, 3:], TURNED)) == pytest.approx(1.0)
    moved = np.linalg.norm(path[:, :2] - (0.5, -0.25), axis=1) > 1e-9
    first_across = int(np.argmax(moved))
    # straight up until the clearance, only then across, and across at that height
    np.testing.assert_allclose(path[:first_across, :2], [[0.5, -0.25]] * first_across)
    assert path[first_across - 1, 2] == pytest.approx(0.3)
    at_goal = np.linalg.norm(path[:, :2] - (0.25, 0.0), axis=1) < 1e-9
    crossing = ~at_goal & moved
    np.testing.assert_allclose(path[crossing, 2], 0.3)
    assert np.all(np.diff(path[: first_across, 2]) > 0)


def test_it_never_moves_or_turns_faster_than_its_limits():
    limits = PathLimits(clearance=0.25, speed=0.1, turn_speed=0.5)
    start = pose(0.45, 0.0, 0.30)
    path = safe_path(start, pose(0.2, 0.3, 0.12, TURNED), limits=limits)
    rows = np.vstack([start, path])
    step = np.linalg.norm(np.diff(rows[:, :3], axis=0), axis=1)
    assert step.max() <= limits.speed / CONTROL_RATE_HZ * (1 + 1e-9)
    turn = quat_angle(rows[1:, 3:], rows[:-1, 3:])
    assert turn.max() <= limits.turn_speed / CONTROL_RATE_HZ * (1 + 1e-6)
    # one hemisphere: no target flips from q to -q
    assert np.all(np.sum(rows[1:, 3:] * rows[:-1, 3:], axis=1) > 0)


def test_a_high_start_crosses_at_its_own_height_and_a_null_path_is_the_goal():
    path = safe_path(pose(0.4, 0.0, 0.5), pose(0.2, 0.0, 0.5), limits=PathLimits(clearance=0.2))
    np.testing.assert_allclose(path[:, 2], 0.5)
    still = safe_path(pose(0.4, 0.0, 0.5), pose(0.4, 0.0, 0.5), limits=PathLimits())
    assert still.shape == (1, 7)
    np.testing.assert_allclose(still[0], pose(0.4, 0.0, 0.5))


@pytest.mark.parametrize(
    "field, value", [("clearance", -0.1), ("speed", 0.0), ("turn_speed", float("nan"))]
)
def test_limits_out_of_range_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=field):
        PathLimits(**{field: value})
