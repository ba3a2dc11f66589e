"""Tests of the helpers users build their own tick-driven tests with."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from cip_bt.state import STATE_DIM
from cip_bt.testing import FakeRobot, tick_until_done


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
