"""Tests of the helpers users build their own tick-driven tests with."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from cip_bt.state import STATE_DIM
from cip_bt.testing import FakeRobot, RobotCheckError, check_robot, tick_until_done


def start() -> np.ndarray:
    x = np.zeros(STATE_DIM)
    x[3] = 1.0
    return x


def test_fake_robot_follows_commands_with_scripts():
    robot = FakeRobot(initial=start())
    robot.deviate("fz", 2.0, start=1, stop=3).override(13, 0.02, start=2)
    target = start()
    target[0] = 0.5
    assert robot.measure()[9] == 0.0
    robot.command(target)
    robot.step()
    x = robot.measure()
    assert x[0] == 0.5 and x[9] == 2.0 and x[13] == 0.0
    robot.step()
    assert robot.measure()[13] == 0.02
    robot.step()
    assert robot.measure()[9] == 0.0 and robot.measure()[13] == 0.02


def test_fake_robot_faults_and_bad_arguments():
    robot = FakeRobot(initial=start()).fail(at=1).fail(at=2, error=TimeoutError("late"))
    robot.step()
    assert np.isnan(robot.measure()).all()
    robot.step()
    with pytest.raises(TimeoutError, match="late"):
        robot.measure()
    with pytest.raises(ValueError, match="dimension must be one of"):
        robot.deviate("force", 1.0)
    with pytest.raises(ValueError, match=r"target must have shape \(15,\)"):
        robot.command(np.zeros(3))


def test_tick_until_done_reports_visits_and_ticks():
    a = py_trees.behaviours.StatusQueue(name="a", queue=[Status.RUNNING], eventually=Status.SUCCESS)
    b = py_trees.behaviours.Success(name="b")
    root = py_trees.composites.Sequence("root", memory=True, children=[a, b])
    steps = []
    result = tick_until_done(root, step=lambda: steps.append(1))
    assert result.status == Status.SUCCESS and result.ticks == 2 and len(steps) == 2
    assert result.visited == [["a", "root"], ["a", "b", "root"]]  # children first
    assert result.ticks_of("b") == [1]
    never = py_trees.behaviours.Running(name="never")
    assert tick_until_done(never, max_ticks=5).status == Status.RUNNING


class Broken(FakeRobot):
    """A fake robot with one mistake, as users' own robots have them."""

    def __init__(self, mistake: str) -> None:
        super().__init__(initial=start())
        self.mistake = mistake
        self.hold_calls = 0

    def measure(self):
        x = super().measure()
        if self.mistake == "raises":
            raise TimeoutError("no sample")
        if self.mistake == "not numbers":
            return "ready"
        if self.mistake == "shape" or (self.mistake == "after hold" and self.hold_calls):
            return x[:14] if self.mistake == "shape" else x[:7]
        if self.mistake == "after command" and self.commands:
            return np.full(STATE_DIM, np.nan)
        index = {"nan": 9, "quaternion": 3, "h": 14}.get(self.mistake)
        if index is not None:
            x[index] = np.nan if self.mistake == "nan" else 0.5
        return x

    def command(self, target):
        if self.mistake == "command":
            raise TypeError("expected a list")
        super().command(target)

    def hold(self):
        self.hold_calls += 1
        if self.mistake == "hold twice" and self.hold_calls == 2:
            raise RuntimeError("already holding")
        super().hold()


def test_check_robot_passes_the_fake_robot():
    robot = FakeRobot(initial=start())
    assert check_robot(robot) is None
    assert len(robot.holds) == 2 and len(robot.commands) == 1


@pytest.mark.parametrize(
    ("mistake", "message"),
    [
        ("raises", r"robot\.measure\(\) raised TimeoutError: no sample; measure\(\) must"),
        ("not numbers", r"robot\.measure\(\) returned str, not numbers; return a numpy array"),
        ("shape", r"returned shape \(14,\), expected \(15,\): position x, y, z; orientation"),
        ("nan", r"returned NaN or inf in fz; every value must be finite"),
        ("quaternion", r"quaternion \(qw, qx, qy, qz\) of norm 0\.5.*must be a unit quaternion"),
        ("h", r"grasp status h = 0\.5, 0\.5 from 0; h must be -1 \(no object\), 0 .* or 1 "),
        ("command", r"robot\.command\(robot\.measure\(\)\) raised TypeError: expected a list"),
        ("after command", r"robot\.measure\(\) after command\(\) returned NaN or inf in x, "),
        ("hold twice", r"robot\.hold\(\) raised RuntimeError: already holding on the second"),
        ("after hold", r"robot\.measure\(\) after hold\(\) returned shape \(7,\)"),
    ],
)
def test_check_robot_says_what_to_fix(mistake, message):
    with pytest.raises(RobotCheckError, match=message) as caught:
        check_robot(Broken(mistake))
    assert isinstance(caught.value, ValueError)


def test_check_robot_passes_a_robot_started_at_a_learned_mean(s1_model):
    from cip_bt.data import shipped_tree
    from cip_bt.graph import TaskGraph

    shipped = TaskGraph.load(shipped_tree("box-sorting"))
    starts = [s1_model.mean[0], *(a.model.mean[0] for a in shipped.actions.values())]
    starts = [x for x in starts if abs(x[14]) > 0.99]  # at rest: no object, or holding
    assert len(starts) >= 2 and any(x[14] != -1.0 for x in starts)
    for x in starts:
        check_robot(FakeRobot(initial=x))


def test_check_robot_shows_h_with_every_digit_that_differs():
    x = start()
    x[14] = -1.0 + 2e-3
    with pytest.raises(RobotCheckError, match=r"h = -0\.998, 0\.002 from -1; .*within 0\.001"):
        check_robot(FakeRobot(initial=x))
    x[14] = -1.0 + 1e-9  # what GMR's smoothing leaves of a resting h: passes
    check_robot(FakeRobot(initial=x))


def test_check_robot_names_a_missing_method():
    class NoHold:
        def measure(self):
            return start()

        def command(self, target):
            pass

    with pytest.raises(RobotCheckError, match=r"the robot has no method hold\(\); cip_bt"):
        check_robot(NoHold())


@pytest.mark.slow
def test_check_robot_passes_the_simulated_panda():
    from cip_bt.sim import make_world

    with make_world("box-sorting") as world:
        check_robot(world.robot)
