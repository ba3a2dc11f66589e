"""Tests of the scripted demonstrator and the robot repetition."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.sim import demonstrate, make_world, replay
from cip_bt.state import CONTROL_RATE_HZ, HOLDING, MOVING

ALL_CONDITIONS = [
    ("box-sorting", "wide-light"), ("box-sorting", "wide-heavy"),
    ("box-sorting", "small-light"), ("box-sorting", "small-heavy"),
    ("reorientation", "aligned"), ("reorientation", "rotated"),
    ("contact-sorting", "free"), ("contact-sorting", "occupied"),
]


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize(("scene", "condition"), ALL_CONDITIONS)
def test_the_demonstrator_solves_every_condition(demo, scene, condition, seed):
    measured, targets, success = demo(scene, condition, seed)
    assert success
    assert measured.shape == targets.shape
    # Short tasks: a simulated user study runs thousands of them.
    assert 8.0 <= len(measured) / CONTROL_RATE_HZ <= 12.5


@pytest.mark.slow
def test_the_same_seed_gives_the_same_recording_and_another_seed_differs(demo):
    first = demo("reorientation", "rotated", 1)[0]
    with make_world("reorientation", condition="rotated", seed=1) as world:
        world.reset(seed=2)
        demonstrate(world, seed=2)
        world.reset(seed=1)
        again = demonstrate(world, seed=1)
    assert np.array_equal(first, again)
    other = demo("reorientation", "rotated", 2)[0]
    assert len(other) != len(first) or not np.array_equal(other, first)


@pytest.mark.slow
def test_the_robot_repetition_differs_from_the_demonstration_but_succeeds(demo):
    shown = demo("box-sorting", "wide-light", 0)[0]
    with make_world("box-sorting", condition="wide-light", seed=0) as world:
        repeated = replay(world, shown)
        assert world.success()
    assert repeated.shape == shown.shape
    gap = np.linalg.norm(repeated[:, :3] - shown[:, :3], axis=1)
    assert 0.0 < gap.max() < 0.01


@pytest.mark.slow
def test_it_continues_from_where_an_anomaly_stopped_the_robot_pressing(demo):
    """The nominal placing, repeated with target I occupied, stops on contact."""
    nominal = demo("contact-sorting", "free", 0)[0]
    with make_world("contact-sorting", condition="occupied", seed=0) as world:
        for row in nominal:
            world.robot.command(row)
            world.step()
            if world.robot.measure()[9] > 8.0:
                break
        else:
            pytest.fail("no contact force")
        world.robot.hold()
        assert world.robot.measure()[14] == HOLDING
        rest = demonstrate(world, seed=1)
        assert world.success()
    assert len(rest) / CONTROL_RATE_HZ < 8.0


@pytest.mark.slow
def test_it_continues_from_where_an_anomaly_stopped_the_robot_mid_grasp(demo):
    """The nominal grasp, repeated on the rotated block, stops while closing."""
    nominal = demo("reorientation", "aligned", 0)[0]
    with make_world("reorientation", condition="rotated", seed=0) as world:
        for k, row in enumerate(nominal):
            world.robot.command(row)
            world.step()
            if k > 10 and world.robot.measure()[14] == MOVING:
                break
        world.robot.hold()
        demonstrate(world, seed=1)
        assert world.success()


@pytest.mark.slow
def test_it_opens_and_regrasps_after_closing_on_nothing():
    with make_world("box-sorting", condition="small-light", seed=0) as world:
        target = world.robot.measure()
        target[14] = HOLDING
        for _ in range(50):
            world.robot.command(target)
            world.step()
        world.robot.hold()
        demonstrate(world, seed=0)
        assert world.success()


def test_replay_rejects_a_bad_series():
    with make_world("box-sorting") as world:
        with pytest.raises(ValueError, match=r"targets must have shape \(N, 15\)"):
            replay(world, world.robot.measure())


@pytest.mark.slow
def test_after_the_task_is_done_only_the_retreat_is_left(demo):
    nominal = demo("box-sorting", "wide-light", 0)[0]
    released = int(np.flatnonzero(nominal[:, 14] == HOLDING)[-1]) + 20
    with make_world("box-sorting", condition="wide-light", seed=0) as world:
        for row in nominal[:released]:
            world.robot.command(row)
            world.step()
        world.robot.hold()
        assert world.success()
        rest = demonstrate(world, seed=3)
        assert world.success()
    assert np.all(rest[:, 14] != HOLDING)
    np.testing.assert_allclose(rest[-1, :3], [0.45, 0.0, 0.30], atol=0.015)
