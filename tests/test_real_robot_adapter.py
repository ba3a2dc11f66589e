"""The real-robot adapter example: the Robot protocol over driver-level calls."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

from cip_bt.data import shipped_tree
from cip_bt.graph import TaskGraph

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "real_robot_adapter.py"


@pytest.fixture(scope="module")
def example():
    return runpy.run_path(str(EXAMPLE), run_name="example")


@pytest.mark.slow
@pytest.mark.parametrize(("condition", "branch"), [("small-heavy", "s2"), ("wide-light", "s1B")])
def test_the_adapter_runs_the_shipped_task_like_the_simulation_itself(example, condition, branch):
    graph = TaskGraph.load(shipped_tree("box-sorting"))
    outcome = example["run"](graph, "box-sorting", condition)
    assert outcome.success and outcome.path == [branch]
    # the adapter forms the sample from driver-level readings; the simulation's own
    # sample is the reference: same pose and finger distance, the same wrench after
    # the adapter's gravity compensation, and h but for a tick at a gripper transition
    assert outcome.pose_error < 1e-12 and outcome.width_error < 1e-12
    assert outcome.wrench_error < 1e-9
    assert outcome.grasp_agreement > 0.99


@pytest.mark.slow
def test_the_example_runs_as_a_script(example, capsys):
    assert example["main"](["--condition", "small-heavy"]) == 0
    out = capsys.readouterr().out
    assert "small-heavy: task success via s2" in out and "goal reached" in out
    assert "adapter vs simulation: pose" in out


class _Driver:
    """A driver at rest pointing down with a 1 kg tool; its centre of mass is off the axis."""

    def __init__(self, example):
        self.example = example
        self.targets = []
        self.gripper = []
        self.t = 0.0
        self.load = np.zeros(6)

    def time(self):
        return self.t

    def joint_states(self):
        return np.zeros(7), np.zeros(7)

    def tcp_pose(self):
        return np.array([0.5, 0.0, 0.3]), np.array([1.0, 0.0, 0.0, 0.0])  # x, y, z, w: down

    def raw_wrench(self):
        return self.load + np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])  # a sensor offset

    def tool_load(self):
        return self.example["ToolLoad"](mass=1.0, com=np.array([0.01, 0.0, 0.05]))

    def gripper_state(self):
        return self.example["GripperState"](width=0.08, is_grasped=False)

    def set_cartesian_target(self, position, quaternion):
        self.targets.append((np.asarray(position), np.asarray(quaternion)))

    def gripper_move(self, width):
        self.gripper.append(("move", width))

    def gripper_grasp(self):
        self.gripper.append(("grasp",))


def test_gravity_compensation_and_the_sample(example):
    driver = _Driver(example)
    # pointing down (180 degrees about x): the tool's 9.81 N pull is +z in the sensor
    # frame, and its centre of mass 1 cm off the axis adds com x weight = -0.0981 Nm about y
    driver.load = np.array([0.0, 0.0, 9.81, 0.0, -0.0981, 0.0])
    robot = example["ArmAdapter"](driver)
    robot.tare()
    assert np.allclose(robot.offset, [0.1, 0, 0, 0, 0, 0])
    driver.t = 0.02
    driver.load = np.array([0.0, 0.0, 3 * 9.81, 0.0, -0.0981, 0.0])  # a 2 kg box held on axis
    x = robot.measure()
    assert np.allclose(x[:3], [0.5, 0.0, 0.3])
    assert np.allclose(x[3:7], [0.0, 1.0, 0.0, 0.0])  # scalar first
    assert np.allclose(x[7:13], [0.0, 0.0, -2 * 9.81, 0.0, 0.0, 0.0], atol=1e-12)
    assert x[13] == 0.08 and x[14] == -1.0
    robot.command(x)
    robot.hold()
    assert len(driver.targets) == 2
    assert np.allclose(driver.targets[1][1], [1.0, 0.0, 0.0, 0.0])  # back to x, y, z, w
    assert driver.gripper == [("move", 0.08)]
