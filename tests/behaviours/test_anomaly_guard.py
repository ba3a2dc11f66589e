"""AnomalyGuard over its TrackAction, as compiled: the statuses of both after every tick,
through SUCCESS, FAILURE (an anomaly; a fault of the tracker or of the monitor) and
INVALID (preemption, shutdown), and a restart at step 0 after each."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from status_table import ANOMALY_AT, F, N, R, S, push_down, run, runs, tick

from cip_bt.behaviours import TaskBoard, unique_namespace
from cip_bt.compiler import compile_action
from cip_bt.graph import TaskGraph
from cip_bt.testing import FakeRobot


@pytest.fixture()
def board():
    board = TaskBoard(unique_namespace("test/guard"))
    yield board
    board.close()


def guard(s1_model, robot, board, *, monitoring=True):
    graph = TaskGraph.from_action(s1_model)
    return compile_action(
        graph.action("s1"),
        robot,
        board=board,
        alpha=graph.alpha,
        consecutive=graph.consecutive,
        monitoring=monitoring,
    )


def assert_restarts(node, robot: FakeRobot) -> None:
    """Both RUNNING again, the tracker at step 0, the previous anomaly forgotten."""
    assert tick(node, robot, [node, node.tracker], 1) == [(R, R)]
    assert node.tracker.last_step == 0 and node.anomaly is None
    np.testing.assert_array_equal(robot.commands[-1], node.tracker.model.mean[1])


def test_running_until_the_tracker_succeeds(s1_model, robot, board):
    node = guard(s1_model, robot, board)
    watched = [node, node.tracker]
    assert runs(run(node, robot, watched)) == [((R, R), s1_model.n_steps - 1), ((S, S), 1)]
    assert node.anomaly is None and board.anomaly is None and robot.holds == []
    assert_restarts(node, robot)


def test_an_anomaly_fails_it_and_stops_the_tracker(s1_model, robot, board):
    node = guard(s1_model, robot, board)
    watched = [node, node.tracker]
    push_down(robot)
    assert runs(run(node, robot, watched)) == [((R, R), ANOMALY_AT), ((F, N), 1)]
    anomaly = board.anomaly
    assert anomaly is node.anomaly
    assert (anomaly.modality, anomaly.t_thresh, anomaly.t_anomaly) == ("wrench", 50, ANOMALY_AT)
    assert robot.holds == [ANOMALY_AT] and board.fault is None
    robot.clear()
    assert_restarts(node, robot)
    # the monitor was reset too: the undisturbed rest of the run goes through
    rest = run(node, robot, watched)
    assert runs(rest) == [((R, R), s1_model.n_steps - 2), ((S, S), 1)]
    assert robot.holds == [ANOMALY_AT]


def test_a_fault_of_the_tracker_fails_both(s1_model, robot, board):
    node = guard(s1_model, robot, board)
    robot.fail(at=40, error=OSError("bus"))
    assert runs(run(node, robot, [node, node.tracker])) == [((R, R), 40), ((F, F), 1)]
    assert (board.fault.node, board.fault.call, board.fault.step) == ("track s1", "measure", 40)
    assert robot.holds == [40] and node.anomaly is None
    robot.clear()
    assert_restarts(node, robot)


def test_a_fault_of_the_monitor_fails_it_and_stops_the_tracker(s1_model, robot, board):
    node = guard(s1_model, robot, board)
    update = node.monitor.update_measured  # what the guard calls with a robot's sample

    def breaks_at_step_12(t, x):
        if t == 12:
            raise ArithmeticError("monitor broke")
        return update(t, x)

    node.monitor.update_measured = breaks_at_step_12
    assert runs(run(node, robot, [node, node.tracker])) == [((R, R), 12), ((F, N), 1)]
    assert (board.fault.node, board.fault.call, board.fault.step) == ("guard s1", "monitor", 12)
    assert "ArithmeticError: monitor broke" in board.fault.reason and robot.holds == [12]
    node.monitor.update_measured = update
    assert_restarts(node, robot)


def test_preemption_stops_both_holding_once(s1_model, robot, board):
    node = guard(s1_model, robot, board)
    tick(node, robot, [node], 30)
    node.stop(py_trees.common.Status.INVALID)
    assert (node.status, node.tracker.status) == (N, N) and robot.holds == [30]
    assert_restarts(node, robot)
    assert robot.holds == [30]


def test_shutdown_stops_both_holding_once(s1_model, robot, board):
    node = guard(s1_model, robot, board)
    tick(node, robot, [node], 30)
    py_trees.trees.BehaviourTree(node).shutdown()
    assert (node.status, node.tracker.status) == (N, N) and robot.holds == [30]
    assert_restarts(node, robot)


def test_without_monitoring_a_disturbance_runs_through(s1_model, robot, board):
    node = guard(s1_model, robot, board, monitoring=False)
    push_down(robot)
    watched = [node, node.tracker]
    assert runs(run(node, robot, watched)) == [((R, R), s1_model.n_steps - 1), ((S, S), 1)]
    assert node.anomaly is None and robot.holds == []
