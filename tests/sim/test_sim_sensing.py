"""Tests of what the method senses: wrench with load and contact, width, grasp status."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cip_bt.sim import make_world, replay
from cip_bt.sim.demonstrator import Style, _Executor, _grasp, is_held
from cip_bt.sim.scenes import object_pose
from cip_bt.sim.sensors import WristSensor
from cip_bt.state import CONTROL_RATE_HZ, HOLDING, MOVING, NO_OBJECT, quat_multiply

GRAVITY = 9.81


def _runs(series):
    """The run-length encoding of a series of values."""
    return [value for value, _ in itertools.groupby(series)]


def _carrying_fz(measured, targets):
    """Mean f_z while the box is held high and the commanded motion is still."""
    speed = np.r_[np.inf, np.linalg.norm(np.diff(targets[:, :3], axis=0), axis=1) * CONTROL_RATE_HZ]
    still = (measured[:, 14] == HOLDING) & (measured[:, 2] > 0.13) & (speed < 0.005)
    assert still.sum() >= 3
    return float(measured[still, 9].mean())


def _held_width(measured):
    return float(np.median(measured[measured[:, 14] == HOLDING, 13]))


def test_the_filter_in_blocks_equals_the_step_by_step_filter():
    sensor = WristSensor(hand_mass=1.0, hand_com=np.zeros(3), link_com=np.zeros(3),
                         cutoff_frequency=15.0, time_step=0.001)
    sensor.reset(rotation=np.eye(3))
    rng = np.random.default_rng(0)
    raws = [tuple(rng.normal(size=6)) for _ in range(20)]
    expected = sensor.filtered.copy()
    for raw in raws:
        expected = expected + sensor.alpha * (np.asarray(raw) - expected)
    sensor.update(raws)
    np.testing.assert_allclose(sensor.filtered, expected, atol=1e-12)


def test_the_hands_weight_is_removed_in_any_orientation():
    with make_world("box-sorting") as world:
        for turn in (0.0, 0.6, -0.9):
            target = world.robot.measure()
            c, s = np.cos(turn / 2), np.sin(turn / 2)
            # Tilt about the world x axis, then hold still.
            tilt = np.array([c, s, 0.0, 0.0])
            target[3:7] = quat_multiply(tilt, target[3:7])
            for _ in range(100):
                world.robot.command(target)
                world.step()
            wrench = world.robot.measure()[7:13]
            assert np.max(np.abs(wrench[:3])) < 0.25, wrench
            assert np.max(np.abs(wrench[3:])) < 0.05, wrench


@pytest.mark.slow
def test_a_heavy_box_changes_fz_by_its_extra_weight(demo):
    light = _carrying_fz(*demo("box-sorting", "wide-light", 0)[:2])
    heavy = _carrying_fz(*demo("box-sorting", "wide-heavy", 0)[:2])
    expected = (0.75 - 0.25) * GRAVITY
    assert light < 0.0
    assert light - heavy == pytest.approx(expected, rel=0.15)
    assert light - heavy >= 3.0


@pytest.mark.slow
def test_a_small_box_changes_the_finger_distance_by_the_width_difference(demo):
    wide = _held_width(demo("box-sorting", "wide-light", 0)[0])
    small = _held_width(demo("box-sorting", "small-light", 0)[0])
    assert wide - small == pytest.approx(0.065 - 0.045, abs=0.002)
    assert wide - small >= 0.015
    assert wide <= 0.08


@pytest.mark.slow
def test_the_rotated_block_is_grasped_over_its_long_edge(demo):
    aligned = _held_width(demo("reorientation", "aligned", 0)[0])
    rotated = _held_width(demo("reorientation", "rotated", 0)[0])
    # The fingers' collision margins make the reading 1-2 mm wider than the object.
    assert 0.040 <= aligned <= 0.0425
    assert 0.068 <= rotated <= 0.0705
    assert rotated - aligned == pytest.approx(0.028, abs=0.002)


@pytest.mark.slow
def test_grasp_status_runs_through_grasp_and_release(demo):
    measured = demo("box-sorting", "small-heavy", 0)[0]
    assert _runs(measured[:, 14]) == [NO_OBJECT, MOVING, HOLDING, MOVING, NO_OBJECT]


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_grasp_status_holds_steady_while_a_turned_block_rocks_in_the_fingers(demo, seed):
    # Carried over its long edge and turned, the block moves the fingers a little; h
    # must not flicker, or a replay of the series would read it as a release.
    measured, _, _ = demo("reorientation", "rotated", seed)
    assert _runs(measured[:, 14]) == [NO_OBJECT, MOVING, HOLDING, MOVING, NO_OBJECT]
    with make_world("reorientation", condition="rotated", seed=seed) as world:
        repeated = replay(world, measured)
        for _ in range(25):
            world.step()
        assert _runs(repeated[:, 14]) == [NO_OBJECT, MOVING, HOLDING, MOVING, NO_OBJECT]
        assert world.success()


def test_closing_on_nothing_ends_with_no_object():
    with make_world("box-sorting") as world:
        target = world.robot.measure()
        target[14] = HOLDING
        statuses = []
        for _ in range(60):
            world.robot.command(target)
            world.step()
            statuses.append(world.robot.measure()[14])
        assert _runs(statuses) == [MOVING, NO_OBJECT]
        assert world.robot.measure()[13] < world.config.gripper.empty_width


@pytest.mark.slow
def test_lowering_onto_the_occupied_target_pushes_back_clearly(demo):
    nominal = demo("contact-sorting", "free", 0)[0]
    with make_world("contact-sorting", condition="free", seed=0) as world:
        free = replay(world, nominal)
        world.reset("occupied")
        occupied = replay(world, nominal)
    holding = nominal[:, 14] == HOLDING
    assert np.max(free[holding, 9]) < 2.0
    # The held block meets the other one 2 cm early; the spring presses it down.
    assert np.max(occupied[holding, 9]) > 10.0


def _box_in_hand(world):
    return object_pose(world.client, world.task().object_id).position - world.robot.measure()[:3]


@pytest.mark.slow
def test_a_heavy_box_does_not_slip_in_a_fast_jerky_move():
    with make_world("box-sorting", condition="wide-heavy", seed=0) as world:
        run = _Executor(world, Style.draw(0))
        _grasp(run, world, world.task())
        assert is_held(world, world.task())
        target = world.robot.measure()
        target[2] += 0.12
        for _ in range(40):
            world.robot.command(target)
            world.step()
        before = _box_in_hand(world)
        # A far jump: the setpoint accelerates at its limit, to its top speed.
        target[1] += 0.3
        for _ in range(60):
            world.robot.command(target)
            world.step()
        after = _box_in_hand(world)
        assert is_held(world, world.task())
    assert np.linalg.norm(after - before) < 0.002
