"""Tests of reading the robot description."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.sim.config import DEFAULT_ROBOT, load_robot_config


def test_bundled_panda_has_the_papers_gains():
    config = load_robot_config()
    assert config.impedance.translational_stiffness == 1200.0
    assert config.impedance.rotational_stiffness == 100.0
    assert config.time_step == pytest.approx(0.001)
    assert config.steps_per_tick == 20
    assert config.gripper.max_width == pytest.approx(0.08)
    np.testing.assert_allclose(config.torque_limits, [87] * 4 + [12] * 3)


def _write(tmp_path, text):
    path = tmp_path / "robot.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_missing_field_is_named(tmp_path):
    text = DEFAULT_ROBOT.read_text(encoding="utf-8").replace("grasp_force: 30.0", "")
    with pytest.raises(ValueError, match=r"gripper\.grasp_force is missing"):
        load_robot_config(_write(tmp_path, text))


def test_a_bad_value_is_named(tmp_path):
    text = DEFAULT_ROBOT.read_text(encoding="utf-8").replace(
        "translational_stiffness: 1200.0", "translational_stiffness: -5"
    )
    with pytest.raises(ValueError, match=r"impedance\.translational_stiffness must be positive"):
        load_robot_config(_write(tmp_path, text))


def test_an_unknown_field_is_named(tmp_path):
    text = DEFAULT_ROBOT.read_text(encoding="utf-8").replace(
        "grasp_force: 30.0", "grasp_force: 30.0\n  grip_strength: 3"
    )
    with pytest.raises(ValueError, match="unknown fields in gripper"):
        load_robot_config(_write(tmp_path, text))
