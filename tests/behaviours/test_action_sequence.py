"""ActionSequence, as compiled for an action (its guard, its tracker, the end): the status
of every node after every tick through SUCCESS, FAILURE (an anomaly, a fault) and INVALID
(preemption, its own shutdown), and a restart at its first child's step 0 after each."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from status_table import ANOMALY_AT, F, N, R, S, nodes, push_down, row, run, runs, tick

from cip_bt.behaviours import ActionSequence, TaskBoard, unique_namespace
from cip_bt.compiler import compile_action, compile_tree
from cip_bt.graph import TaskGraph
from cip_bt.testing import FakeRobot

NAMES = ["s1", "guard s1", "track s1", "end after s1"]
TRACKING = (R, R, R, N)


@pytest.fixture()
def sequence(s1_model, robot):
    root = compile_tree(TaskGraph.from_action(s1_model), robot, namespace="/test/sequence")
    assert isinstance(root, ActionSequence) and root.memory
    yield root
    root.children[0].board.close()


def assert_restarts(sequence, robot: FakeRobot) -> None:
    watched = nodes(sequence, NAMES)
    assert tick(sequence, robot, watched, 1) == [TRACKING]
    assert watched[2].last_step == 0
    np.testing.assert_array_equal(robot.commands[-1], watched[2].model.mean[1])


def test_the_guard_then_the_end_then_success(sequence, robot, s1_model):
    table = run(sequence, robot, nodes(sequence, NAMES))
    assert runs(table) == [(TRACKING, s1_model.n_steps - 1), ((S,) * 4, 1)]
    assert_restarts(sequence, robot)


def test_a_failing_guard_fails_it_and_the_end_never_runs(sequence, robot):
    push_down(robot)
    table = run(sequence, robot, nodes(sequence, NAMES))
    assert runs(table) == [(TRACKING, ANOMALY_AT), ((F, F, N, N), 1)]
    robot.clear()
    assert_restarts(sequence, robot)


def test_a_fault_fails_it(sequence, robot):
    robot.fail(at=40)  # a NaN sample
    table = run(sequence, robot, nodes(sequence, NAMES))
    assert runs(table) == [(TRACKING, 40), ((F, F, F, N), 1)]
    assert robot.holds == [40]
    robot.clear()
    assert_restarts(sequence, robot)


def test_preemption_stops_it_and_its_children_holding_once(sequence, robot):
    tick(sequence, robot, nodes(sequence, NAMES), 30)
    sequence.stop(py_trees.common.Status.INVALID)
    assert row(nodes(sequence, NAMES)) == (N,) * 4 and robot.holds == [30]
    assert_restarts(sequence, robot)


def test_its_own_shutdown_stops_it_and_its_children_holding_once(sequence, robot):
    tick(sequence, robot, nodes(sequence, NAMES), 30)
    sequence.shutdown()  # not through a BehaviourTree: the sequence alone
    assert row(nodes(sequence, NAMES)) == (N,) * 4 and robot.holds == [30]
    sequence.shutdown()
    assert robot.holds == [30]
    assert_restarts(sequence, robot)


def test_a_plain_sequence_would_not_stop_on_shutdown(s1_model, robot):
    """Why ActionSequence exists: py_trees' Sequence leaves a running task RUNNING."""
    graph = TaskGraph.from_action(s1_model)
    board = TaskBoard(unique_namespace("test/plain"))
    guard = compile_action(
        graph.action("s1"), robot, board=board, alpha=graph.alpha, consecutive=graph.consecutive
    )
    plain = py_trees.composites.Sequence("plain", memory=True, children=[guard])
    tick(plain, robot, [plain], 5)
    plain.shutdown()
    assert (plain.status, guard.status) == (R, R) and robot.holds == []
    plain.stop(py_trees.common.Status.INVALID)  # a preemption does stop it
    assert robot.holds == [5]
    board.close()
