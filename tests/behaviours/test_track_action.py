"""TrackAction, every status transition: RUNNING to SUCCESS, FAILURE (a fault) and
INVALID (preemption, halt, shutdown), and each time a restart at its first step."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from status_table import F, N, R, S, run, runs, tick

from cip_bt.behaviours import TrackAction
from cip_bt.testing import FakeRobot


@pytest.fixture()
def node(s1_model, robot):
    return TrackAction("track s1", model=s1_model, robot=robot)


def assert_restarts(node: TrackAction, robot: FakeRobot, *, at: int = 0) -> None:
    """The next tick is RUNNING at step ``at`` with a fresh record, commanding mean[at + 1]."""
    assert tick(node, robot, [node], 1) == [(R,)]
    assert node.last_step == at and node.fault is None
    assert len(node.measurements()) == 1
    np.testing.assert_array_equal(robot.commands[-1], node.model.mean[at + 1])


def test_running_until_the_last_step_then_success(node, robot, s1_model):
    n = s1_model.n_steps
    assert node.status == N
    assert runs(run(node, robot, [node])) == [((R,), n - 1), ((S,), 1)]
    assert node.last_step == n - 1 and len(robot.commands) == n
    np.testing.assert_array_equal(robot.commands[-1], s1_model.mean[-1])  # stays at the end
    assert robot.holds == []  # finishing is no stop
    assert_restarts(node, robot)


def test_a_fault_fails_it_holding_the_robot(node, robot):
    robot.fail(at=20, error=OSError("bus"))
    assert runs(run(node, robot, [node])) == [((R,), 20), ((F,), 1)]
    assert (node.fault.step, node.fault.call) == (20, "measure")
    assert "OSError: bus" in node.fault.reason and robot.holds == [20]
    robot.clear()
    assert_restarts(node, robot)
    assert robot.holds == [20]


def test_preemption_stops_it_holding_once(node, robot):
    assert runs(tick(node, robot, [node], 30)) == [((R,), 30)]
    node.stop(py_trees.common.Status.INVALID)
    assert node.status == N and robot.holds == [30]
    assert_restarts(node, robot)
    assert robot.holds == [30]


def test_halt_stops_it_holding_once(node, robot):
    tick(node, robot, [node], 10)
    assert node.halt("at a test anomaly") is None
    assert node.status == N and robot.holds == [10]  # terminate() did not hold again
    assert_restarts(node, robot)


def test_shutdown_stops_it_holding_once(node, robot):
    tick(node, robot, [node], 30)
    tree = py_trees.trees.BehaviourTree(node)
    tree.shutdown()
    assert node.status == N and robot.holds == [30]
    tree.shutdown()  # not running: nothing to stop
    assert robot.holds == [30]
    assert_restarts(node, robot)


def test_stopping_a_finished_tracker_holds_nothing(node, robot):
    run(node, robot, [node])
    assert node.status == S
    node.stop(py_trees.common.Status.INVALID)  # as a parent resets its children
    node.shutdown()
    assert node.status == N and robot.holds == []


def test_a_resumed_action_restarts_at_its_start_step(s1_model, robot):
    node = TrackAction("track s1", model=s1_model, robot=robot, start_step=100)
    n = s1_model.n_steps
    assert runs(run(node, robot, [node])) == [((R,), n - 101), ((S,), 1)]
    assert_restarts(node, robot, at=100)
