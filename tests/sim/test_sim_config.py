"""Reading and validating robot descriptions: every kind of error names file and field."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
import yaml

from cip_bt.sim.config import (
    DEFAULT_ROBOT,
    GripperParams,
    ImpedanceParams,
    RobotConfigError,
    SetpointParams,
    load_robot_config,
    urdf_file,
)

PANDA = DEFAULT_ROBOT.read_text(encoding="utf-8")


def test_bundled_panda_loads_to_its_values():
    config = load_robot_config()
    assert config.urdf == "franka_panda/panda.urdf"
    assert config.arm_joints == (0, 1, 2, 3, 4, 5, 6)
    assert config.finger_joints == (9, 10)
    assert config.sensor_joint == 8
    assert config.tcp_frame == "panda_grasptarget"
    assert config.impedance == ImpedanceParams(
        translational_stiffness=1200.0,
        rotational_stiffness=100.0,
        damping_ratio=1.0,
        nullspace_stiffness=10.0,
        nullspace_damping=2.0,
        joint_damping=1.0,
        max_position_error=0.08,
        max_rotation_error=0.5,
    )
    np.testing.assert_array_equal(config.torque_limits, [87.0] * 4 + [12.0] * 3)
    assert config.runaway_joint_speed == 8.0
    assert config.setpoint == SetpointParams(
        max_linear_speed=0.6,
        max_angular_speed=2.0,
        max_linear_acceleration=4.0,
        max_angular_acceleration=12.0,
    )
    assert config.gripper == GripperParams(
        max_width=0.08,
        finger_speed=0.05,
        grasp_force=30.0,
        empty_width=0.004,
        moving_speed=0.004,
        width_deadband=0.002,
        slip_width=0.004,
    )
    assert config.sensor_cutoff_frequency == 15.0
    assert (config.time_step, config.steps_per_tick, config.solver_iterations) == (0.001, 20, 10)


def test_pybullet_numbers_the_joints_in_the_urdf_order():
    # the joint check reads the URDF's XML; this is the order PyBullet's indices follow
    import pybullet as pb

    path = urdf_file(load_robot_config().urdf)
    in_file = [j.get("name") for j in ElementTree.parse(path).getroot().findall("joint")]
    client = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
        count = pb.getNumJoints(body, physicsClientId=client)
        loaded = [
            pb.getJointInfo(body, i, physicsClientId=client)[1].decode() for i in range(count)
        ]
    finally:
        pb.disconnect(client)
    assert loaded == in_file


def _edited(tmp_path, old: str, new: str):
    assert old in PANDA, old
    path = tmp_path / "robot.yaml"
    path.write_text(PANDA.replace(old, new, 1), encoding="utf-8")
    return path


def _fails(path, message: str) -> str:
    with pytest.raises(RobotConfigError) as caught:
        load_robot_config(path)
    text = str(caught.value)
    assert text.startswith(f"{path}: "), text
    assert message in text, text
    assert "\n" not in text
    return text


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        # a number that is not finite
        (
            "translational_stiffness: 1200.0",
            "translational_stiffness: .inf",
            "impedance.translational_stiffness: expected a finite number > 0, got inf",
        ),
        (
            "nullspace_damping: 2.0",
            "nullspace_damping: .nan",
            "impedance.nullspace_damping: expected a finite number > 0, got nan",
        ),
        # text, a list, a boolean, nothing where a number belongs
        (
            "translational_stiffness: 1200.0",
            "translational_stiffness: abc",
            "impedance.translational_stiffness: expected a finite number > 0, got 'abc' (text)",
        ),
        (
            "rotational_stiffness: 100.0",
            "rotational_stiffness: [100.0, 100.0]",
            "impedance.rotational_stiffness: expected a finite number > 0, got a list",
        ),
        (
            "grasp_force: 30.0",
            "grasp_force: true",
            "gripper.grasp_force: expected a finite number > 0, got true (a boolean)",
        ),
        (
            "runaway_joint_speed: 8.0",
            "runaway_joint_speed:",
            "runaway_joint_speed: expected a finite number > 0, got nothing",
        ),
        # YAML 1.1 reads an exponent without a point as text: say so
        ("time_step: 0.001", "time_step: 1e-3", "YAML reads 1e-3 as text"),
        # out of range
        (
            "translational_stiffness: 1200.0",
            "translational_stiffness: -5",
            "impedance.translational_stiffness: expected a finite number > 0, got -5",
        ),
        (
            "damping_ratio: 1.0",
            "damping_ratio: 0",
            "impedance.damping_ratio: expected a finite number > 0, got 0",
        ),
        (
            "time_step: 0.001",
            "time_step: 10.0",
            "physics.time_step: expected a finite number in [0.0001, 0.01], got 10.0",
        ),
        (
            "time_step: 0.001",
            "time_step: 0.00001",
            "physics.time_step: expected a finite number in [0.0001, 0.01], got 1e-05",
        ),
        (
            "torque_limits: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]",
            "torque_limits: [87.0, 87.0, 87.0, 87.0, 12.0, -12.0, 12.0]",
            "torque_limits[5]: expected a finite number > 0, got -12.0",
        ),
    ],
)
def test_a_bad_number_is_named(tmp_path, old, new, message):
    _fails(_edited(tmp_path, old, new), message)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "steps_per_tick: 20",
            "steps_per_tick: 2.5",
            "physics.steps_per_tick: expected an integer >= 1, got 2.5",
        ),
        (
            "solver_iterations: 10",
            "solver_iterations: 0",
            "physics.solver_iterations: expected an integer >= 1, got 0",
        ),
        (
            "sensor_joint: 8",
            "sensor_joint: yes",
            "sensor_joint: expected an integer >= 0, got true (a boolean)",
        ),
    ],
)
def test_a_bad_count_is_named(tmp_path, old, new, message):
    _fails(_edited(tmp_path, old, new), message)


def test_steps_must_make_the_control_period(tmp_path):
    path = _edited(tmp_path, "steps_per_tick: 20", "steps_per_tick: 10")
    _fails(
        path,
        "physics.steps_per_tick: 10 steps of 0.001 s make 10 ms, not the control "
        "period of 20 ms (50 Hz)",
    )


def test_a_consistent_other_time_step_loads(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text(
        PANDA.replace("time_step: 0.001", "time_step: 0.0005").replace(
            "steps_per_tick: 20", "steps_per_tick: 40"
        ),
        encoding="utf-8",
    )
    config = load_robot_config(path)
    assert (config.time_step, config.steps_per_tick) == (0.0005, 40)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "arm_joints: [0, 1, 2, 3, 4, 5, 6]",
            "arm_joints: [0, 1, 2, 3, 4, 5, 99]",
            "arm_joints[6]: joint 99 does not exist: ",
        ),
        (
            "arm_joints: [0, 1, 2, 3, 4, 5, 6]",
            "arm_joints: [0, 1, 2, 3, 4, 5, -1]",
            "arm_joints[6]: expected an integer >= 0, got -1",
        ),
        (
            "arm_joints: [0, 1, 2, 3, 4, 5, 6]",
            "arm_joints: [0, 1, 2, 3, 4, 5, 7]",
            "arm_joints[6]: joint 7 (panda_joint8) is fixed, expected revolute or continuous",
        ),
        (
            "finger_joints: [9, 10]",
            "finger_joints: [9, 9]",
            "finger_joints: lists a joint twice: [9, 9]",
        ),
        (
            "finger_joints: [9, 10]",
            "finger_joints: [9]",
            "finger_joints: expected a list of 2, got 1 items",
        ),
        (
            "finger_joints: [9, 10]",
            "finger_joints: 9",
            "finger_joints: expected a list of 2, got 9",
        ),
        (
            "sensor_joint: 8",
            "sensor_joint: 3",
            "sensor_joint: joint 3 (panda_joint4) is revolute, expected fixed",
        ),
    ],
)
def test_a_joint_the_urdf_lacks_is_named(tmp_path, old, new, message):
    text = _fails(_edited(tmp_path, old, new), message)
    if "does not exist" in text:
        assert "panda.urdf has 12 joints (0-11)" in text


def test_a_frame_the_urdf_lacks_is_named(tmp_path):
    path = _edited(tmp_path, "tcp_frame: panda_grasptarget", "tcp_frame: panda_thumb")
    _fails(path, "tcp_frame: ")
    _fails(path, "has no link 'panda_thumb'")


@pytest.mark.parametrize(
    ("urdf", "message"),
    [("franka_panda/no_such.urdf", "urdf: no URDF file at "), ("[]", "urdf: expected a name")],
)
def test_a_missing_urdf_is_named(tmp_path, urdf, message):
    _fails(_edited(tmp_path, "urdf: franka_panda/panda.urdf", f"urdf: {urdf}"), message)


def test_a_urdf_that_is_not_xml_is_named(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot><joint name='a'></robot>", encoding="utf-8")
    path = _edited(tmp_path, "urdf: franka_panda/panda.urdf", f"urdf: {broken}")
    _fails(path, f"urdf: {broken} is not valid XML")


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "grasp_force: 30.0",
            "grasp_force: 30.0\n  grip_strength: 3",
            "gripper.grip_strength: unknown field",
        ),
        (
            "runaway_joint_speed: 8.0",
            "runaway_joint_speed: 8.0\nspeed_limit: 3",
            "speed_limit: unknown field",
        ),
    ],
)
def test_an_unknown_field_is_refused(tmp_path, old, new, message):
    _fails(_edited(tmp_path, old, new), message)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("grasp_force: 30.0", "", "gripper.grasp_force: missing"),
        ("sensor_joint: 8", "", "sensor_joint: missing"),
    ],
)
def test_a_missing_field_is_named(tmp_path, old, new, message):
    _fails(_edited(tmp_path, old, new), message)


def test_a_section_that_is_not_a_mapping_is_named(tmp_path):
    document = yaml.safe_load(PANDA)
    document["sensor"] = 15.0
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(document), encoding="utf-8")
    _fails(path, "sensor: expected a mapping, got 15.0")


def test_a_file_that_is_not_a_description_is_named(tmp_path):
    missing = tmp_path / "none.yaml"
    _fails(missing, "no such robot description")
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"urdf: \xff\xfe\n")
    _fails(binary, "not UTF-8 text")
    broken = tmp_path / "broken.yaml"
    broken.write_text("impedance: [1200.0\n", encoding="utf-8")
    _fails(broken, "not valid YAML")
    listing = tmp_path / "list.yaml"
    listing.write_text("- 1\n- 2\n", encoding="utf-8")
    _fails(listing, "expected a mapping at the top level")


def test_errors_are_value_errors():
    assert issubclass(RobotConfigError, ValueError)
