"""Tests of the impedance controller: model agreement, the control law, tracking."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pybullet as pb
import pytest

from cip_bt.sim import demonstrate, make_world
from cip_bt.state import quat_from_axis_angle, quat_multiply

RNG_CONFIGS = 6


@pytest.fixture(scope="module")
def world():
    with make_world("box-sorting") as w:
        yield w


def _configurations(world, count):
    rng = np.random.default_rng(7)
    model = world.robot.model
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    return [rng.uniform(lower + 0.1 * (upper - lower), upper - 0.1 * (upper - lower))
            for _ in range(count)]


def test_pinocchio_and_pybullet_agree_on_pose_and_jacobian(world):
    robot, client = world.robot, world.client
    tcp_link = 11
    for q in _configurations(world, RNG_CONFIGS):
        for index, joint in enumerate(robot._read[:9]):
            pb.resetJointState(robot.body, joint, q[index], physicsClientId=client)
        position, rotation = robot.controller.forward(q)
        state = pb.getLinkState(robot.body, tcp_link, computeForwardKinematics=True,
                                physicsClientId=client)
        np.testing.assert_allclose(position, state[4], atol=1e-6)
        pb_rotation = np.array(pb.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        np.testing.assert_allclose(rotation, pb_rotation, atol=1e-6)
        linear, angular = pb.calculateJacobian(
            robot.body, tcp_link, [0.0, 0.0, 0.0], list(q), [0.0] * 9, [0.0] * 9,
            physicsClientId=client,
        )
        jac = robot.controller.frame_jacobian(q)
        np.testing.assert_allclose(jac[:3], np.array(linear), atol=1e-6)
        np.testing.assert_allclose(jac[3:], np.array(angular), atol=1e-6)
        mass = pin.crba(robot.model, robot.controller.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        pb_mass = np.array(pb.calculateMassMatrix(robot.body, list(q), physicsClientId=client))
        np.testing.assert_allclose(mass, pb_mass, atol=1e-6)
    world.reset()


@pytest.mark.slow
def test_expansion_within_a_tick_matches_the_full_law():
    """Along a fast demonstration with a quarter turn, the per-step first-order law
    stays within a fraction of a newton metre of the full law at the same state."""
    with make_world("reorientation", condition="rotated") as world:
        controller = world.robot.controller
        begin, step = controller.begin_tick, controller.step_torque
        tick = {}
        differences = []

        def recording_begin(q, v, **setpoint):
            tick.update(setpoint)
            begin(q, v, **setpoint)

        def comparing_step(k, qv):
            fast = np.array(step(k, qv))
            saved = {name: np.copy(getattr(controller, name)) for name in
                     ("damping", "projector", "cartesian_mass")}
            move = tick["steps"][k]
            fingers = world.robot
            exact = controller.exact_torque(
                np.r_[qv[:7], fingers._q[7:]], np.r_[qv[7:], fingers._v[7:]],
                position_d=tick["position_d"] + move[:3],
                rotation_d=pin.exp3(move[3:]) @ tick["rotation_d"],
                velocity_d=tick["velocity_d"], acceleration_d=tick["acceleration_d"],
            )
            for name, value in saved.items():
                setattr(controller, name, value)
            differences.append(np.abs(fast - exact))
            return fast.tolist()

        controller.begin_tick, controller.step_torque = recording_begin, comparing_step
        demonstrate(world, seed=0)
        assert world.success()
    differences = np.array(differences)
    assert differences.max() < 0.6
    assert differences.mean() < 0.05


def test_holding_still_keeps_the_pose_and_reads_no_wrench(world):
    world.reset()
    start = world.robot.measure()
    for _ in range(50):
        world.step()
    end = world.robot.measure()
    assert np.linalg.norm(end[:3] - start[:3]) < 5e-4
    assert np.max(np.abs(end[7:10])) < 0.2
    assert np.max(np.abs(end[10:13])) < 0.05


def _run_to(world, target, ticks):
    speeds = []
    previous = world.robot.setpoint[0]
    for _ in range(ticks):
        world.robot.command(target)
        world.step()
        current = world.robot.setpoint[0]
        speeds.append(np.linalg.norm(current - previous) / world.period)
        previous = current
    return np.array(speeds)


def test_a_far_jump_is_interpolated_and_reached_smoothly(world):
    world.reset()
    target = world.robot.measure()
    target[0] += 0.10
    target[2] -= 0.05
    speeds = _run_to(world, target, 75)
    limits = world.config.setpoint
    assert speeds.max() <= limits.max_linear_speed + 1e-9
    # The speed rises and falls at the acceleration limit (braking to a standstill
    # in whole ticks may exceed it by a fraction of a tick's worth).
    change = np.max(np.abs(np.diff(speeds)))
    assert change <= 1.25 * limits.max_linear_acceleration * world.period
    assert np.linalg.norm(world.robot.measure()[:3] - target[:3]) < 2e-3
    assert np.max(np.abs(world.robot.joint_velocities)) < 0.05


def test_a_quarter_turn_is_reached(world):
    world.reset()
    target = world.robot.measure()
    turn = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.pi / 2)
    target[3:7] = quat_multiply(turn, target[3:7])
    for _ in range(100):
        world.robot.command(target)
        world.step()
    measured = world.robot.measure()[3:7]
    angle = 2.0 * np.arccos(min(1.0, abs(float(np.dot(measured, target[3:7])))))
    assert np.degrees(angle) < 2.0


def test_hold_stops_at_the_measured_pose(world):
    world.reset()
    target = world.robot.measure()
    target[1] += 0.2
    for _ in range(10):
        world.robot.command(target)
        world.step()
    world.robot.hold()
    held = world.robot.measure()
    for _ in range(40):
        world.step()
    assert np.linalg.norm(world.robot.measure()[:3] - held[:3]) < 0.01


@pytest.mark.slow
@pytest.mark.parametrize(
    ("scene", "condition"),
    [("box-sorting", "wide-heavy"), ("reorientation", "rotated"),
     ("contact-sorting", "free")],
)
def test_quasi_static_tracking_error_on_demonstrator_paths(demo, scene, condition):
    measured, targets, _ = demo(scene, condition, 0)
    error = np.linalg.norm(measured[:, :3] - targets[:, :3], axis=1)
    assert error.max() <= 0.01


@pytest.mark.parametrize(
    "position", [(1.4, -0.3, 0.6), (0.6, 1.0, 0.9), (0.35, 0.3, 1.2)]
)
def test_an_unreachable_target_is_approached_calmly_and_left_again(world, position):
    world.reset()
    home = world.robot.measure()
    target = home.copy()
    target[:3] = position
    target[3:7] = quat_multiply(quat_from_axis_angle(np.array([1.0, 1.0, 0.0]), 1.0), home[3:7])
    for _ in range(150):
        world.robot.command(target)
        world.step()
    assert np.max(np.abs(world.robot.joint_velocities)) < 0.5
    for _ in range(200):
        world.robot.command(home)
        world.step()
    assert np.linalg.norm(world.robot.measure()[:3] - home[:3]) < 0.002
