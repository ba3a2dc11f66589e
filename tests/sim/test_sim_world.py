"""Tests of the world: names, reset and seeds, determinism, faults, the Robot protocol."""

from __future__ import annotations

import sys

import numpy as np
import pybullet as pb
import pytest

import cip_bt.sim.world as world_module
from cip_bt.robot import Robot
from cip_bt.sim import SCENES, SimulationError, demonstrate, make_world, teach
from cip_bt.sim.scenes import object_pose
from cip_bt.state import STATE_DIM

CONDITIONS = {
    "box-sorting": ("wide-light", "wide-heavy", "small-light", "small-heavy"),
    "reorientation": ("aligned", "rotated"),
    "contact-sorting": ("free", "occupied"),
    "box-sorting-3": (
        "wide-light",
        "wide-heavy",
        "medium-light",
        "medium-heavy",
        "small-light",
        "small-heavy",
    ),
    "late-part": ("on-time", "late"),
    "colour-sorting": ("red", "blue"),
}


def test_scenes_and_conditions_are_as_published():
    assert set(SCENES) == set(CONDITIONS)
    for scene, conditions in CONDITIONS.items():
        with make_world(scene) as world:
            assert world.scene == scene
            assert world.conditions == conditions
            assert world.condition == conditions[0]


def test_unknown_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="valid scenes: box-sorting, reorientation"):
        make_world("sorting")
    with pytest.raises(ValueError, match="valid conditions: aligned, rotated"):
        make_world("reorientation", condition="upside-down")
    with make_world("contact-sorting") as world, pytest.raises(
        ValueError, match="valid conditions: free, occupied"
    ):
        world.reset("full")


def test_the_robot_implements_the_protocol_and_measures_15_values():
    with make_world("box-sorting") as world:
        assert isinstance(world.robot, Robot)
        sample = world.robot.measure()
        assert sample.shape == (STATE_DIM,)
        assert sample[14] == -1.0
        assert sample[13] == pytest.approx(0.08, abs=1e-3)
        np.testing.assert_allclose(sample[:3], [0.45, 0.0, 0.30], atol=1e-6)


def test_command_rejects_bad_targets():
    with make_world("box-sorting") as world:
        with pytest.raises(ValueError, match="target must have shape"):
            world.robot.command(np.zeros(14))
        bad = world.robot.measure()
        bad[0] = np.nan
        with pytest.raises(ValueError, match="NaN"):
            world.robot.command(bad)


def _run(world, ticks=40):
    target = world.robot.measure()
    target[0] += 0.05
    samples = []
    for _ in range(ticks):
        world.robot.command(target)
        world.step()
        samples.append(world.robot.measure())
    return np.array(samples)


def test_reset_with_a_seed_is_bitwise_deterministic():
    with make_world("box-sorting", seed=4) as world:
        first = _run(world)
        world.reset(seed=9)
        _run(world)
        world.reset("small-heavy")
        _run(world)
        world.reset("wide-light", seed=4)
        again = _run(world)
    with make_world("box-sorting", seed=4) as fresh:
        other = _run(fresh)
    assert np.array_equal(first, again)
    assert np.array_equal(first, other)


def test_the_seed_jitters_the_start_pose_by_a_few_millimetres():
    with make_world("reorientation", seed=0) as world:
        body = world.task().object_id
        first = object_pose(world.client, body)
        world.reset(seed=1)
        second = object_pose(world.client, body)
        world.reset(seed=0)
        again = object_pose(world.client, body)
    shift = np.linalg.norm(first.position[:2] - second.position[:2])
    assert 0.0 < shift < 0.01
    np.testing.assert_array_equal(first.position, again.position)


def test_reset_keeps_condition_and_seed_when_not_given():
    with make_world("reorientation", condition="rotated", seed=3) as world:
        world.reset()
        assert world.condition == "rotated"
        assert world.seed == 3
        assert world.time == 0.0


def test_the_robot_still_collides_with_the_scene_but_not_with_itself():
    """The robot's links are kept out of each other's broadphase pairs; pressing the
    hand onto the table must still meet the table (and nothing of the robot)."""
    with make_world("reorientation") as world:
        robot, client = world.robot, world.client
        target = robot.measure()
        target[2] = -0.03
        for _ in range(100):
            robot.command(target)
            world.step()
        contacts = pb.getContactPoints(bodyA=robot.body, physicsClientId=client)
        others = {point[2] for point in contacts}
        assert others and robot.body not in others
        assert robot.measure()[2] > 0.0
        # The table stops the hand: it pushes back on the wrist.
        assert robot.measure()[9] > 10.0


@pytest.mark.slow
def test_spinning_friction_the_solver_would_skip_is_dropped_and_changes_nothing():
    """With friction pyramids Bullet sets up spinning-friction rows but never solves
    them: the world zeroes the fingers' spinning friction, on every build, and a grasp
    with the URDF's value restored is bitwise the same."""
    assert not world_module.CONE_FRICTION
    with make_world("reorientation", condition="aligned") as world:
        robot, client = world.robot, world.client
        fingers = world.config.finger_joints

        def spinning():
            return [pb.getDynamicsInfo(robot.body, f, physicsClientId=client)[7] for f in fingers]

        assert spinning() == [0.0, 0.0]
        world.reset("rotated", seed=0)
        assert spinning() == [0.0, 0.0]
        dropped = demonstrate(world, seed=0)
        assert world.success()
        for finger in fingers:
            pb.changeDynamics(robot.body, finger, spinningFriction=0.1, physicsClientId=client)
        world.reset(seed=0)
        restored = demonstrate(world, seed=0)
        assert spinning() == [pytest.approx(0.1)] * 2
        np.testing.assert_array_equal(restored, dropped)


def test_a_blow_up_raises_simulation_error():
    with make_world("box-sorting") as world:
        pb.resetJointState(world.robot.body, 3, -1.0, targetVelocity=50.0,
                           physicsClientId=world.client)
        world.robot._read_state()
        with pytest.raises(SimulationError, match="rad/s"):
            world.step()


def test_a_closed_world_refuses_to_step():
    world = make_world("box-sorting")
    world.close()
    world.close()
    with pytest.raises(RuntimeError, match="closed"):
        world.step()


def test_teach_mode_needs_the_gui():
    with make_world("box-sorting") as world, pytest.raises(RuntimeError, match="gui=True"):
        teach(world)


def test_success_looks_at_the_objects_only():
    with make_world("box-sorting", condition="small-light") as world:
        assert not world.success()
        scene = world.scene_object()
        spot = scene.spots["small"]
        pb.resetBasePositionAndOrientation(
            scene.box, [spot[0], spot[1], scene.storage_top + 0.5 * scene.height],
            [0, 0, 0, 1], physicsClientId=world.client,
        )
        assert world.success()
        wide = scene.spots["wide"]
        pb.resetBasePositionAndOrientation(
            scene.box, [wide[0], wide[1], scene.storage_top + 0.5 * scene.height],
            [0, 0, 0, 1], physicsClientId=world.client,
        )
        assert not world.success()


def test_the_gui_paths_and_teach_mode_run_without_a_display(monkeypatch):
    """Headless, a GUI world connects like a DIRECT one; teach mode then floats the arm."""
    connect = pb.connect
    monkeypatch.setattr(world_module.pb, "connect", lambda mode: connect(pb.DIRECT))
    monkeypatch.setenv("DISPLAY", ":0")
    with make_world("reorientation", gui=True) as world:
        series = teach(world, max_duration=1.0, realtime=False)
        assert series.shape == (50, STATE_DIM)
        # Gravity compensated with zero stiffness: left alone, the arm stays put.
        assert np.max(np.abs(series[:, :3] - series[0, :3])) < 0.005
        assert not world.robot.controller.gravity_only
        world.reset("rotated")
        assert world.condition == "rotated"


def test_a_gui_without_a_display_is_refused_before_pybullet_would_exit(monkeypatch):
    if not sys.platform.startswith("linux"):
        pytest.skip("the display check applies to Linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="needs a display"):
        make_world("box-sorting", gui=True)
