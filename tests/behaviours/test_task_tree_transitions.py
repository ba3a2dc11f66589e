"""TaskTree and the compiled tree it owns: the status of every node after every tick,
through SUCCESS (each branch of a decision), FAILURE (an anomaly, a fault), INVALID
(preemption, shutdown), and a restart at step 0 with the records cleared after each."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from status_table import ANOMALY_AT, F, N, R, S, nodes, push_down, row, run, runs, tick

from cip_bt.graph import TaskGraph
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot, grasp_robot

ONE_ACTION = ["grasp", "s1", "guard s1", "track s1", "end after s1"]
"""The task, the action's sequence, its guard and tracker, the end leaf."""
RUNNING_S1 = (R, R, R, R, N)


@pytest.fixture()
def task(s1_model, robot):
    with TaskTree(TaskGraph.from_action(s1_model, task_name="grasp"), robot) as task:
        yield task


def assert_restarts(task: TaskTree, robot: FakeRobot, names=ONE_ACTION) -> None:
    """One tick: the first action RUNNING at step 0, nothing else started, records clear."""
    watched = nodes(task, names)
    assert tick(task, robot, watched, 1) == [(R, R, R, R) + (N,) * (len(names) - 4)]
    assert watched[3].last_step == 0
    assert (task.anomaly, task.fault, task.trace) == (None, None, [])
    np.testing.assert_array_equal(robot.commands[-1], watched[3].model.mean[1])


def test_running_until_the_end_then_success(task, robot, s1_model):
    table = run(task, robot, nodes(task, ONE_ACTION))
    assert runs(table) == [(RUNNING_S1, s1_model.n_steps - 1), ((S,) * 5, 1)]
    assert robot.holds == []
    assert_restarts(task, robot)


def test_an_anomaly_fails_every_node_up_to_the_task(task, robot):
    push_down(robot)
    table = run(task, robot, nodes(task, ONE_ACTION))
    assert runs(table) == [(RUNNING_S1, ANOMALY_AT), ((F, F, F, N, N), 1)]
    assert task.anomaly.t_anomaly == ANOMALY_AT and robot.holds == [ANOMALY_AT]
    robot.clear()
    assert_restarts(task, robot)


def test_a_fault_fails_every_node_up_to_the_task(task, robot):
    robot.fail(at=40, error=OSError("bus"))
    table = run(task, robot, nodes(task, ONE_ACTION))
    assert runs(table) == [(RUNNING_S1, 40), ((F, F, F, F, N), 1)]
    assert (task.fault.node, task.fault.step) == ("track s1", 40) and robot.holds == [40]
    robot.clear()
    assert_restarts(task, robot)


def test_preemption_stops_every_node_holding_once(task, robot):
    tick(task, robot, nodes(task, ONE_ACTION), 30)
    task.stop(py_trees.common.Status.INVALID)
    assert row(nodes(task, ONE_ACTION)) == (N,) * 5 and robot.holds == [30]
    assert_restarts(task, robot)
    assert robot.holds == [30]


def test_shutdown_stops_every_node_holding_once(task, robot):
    tick(task, robot, nodes(task, ONE_ACTION), 30)
    py_trees.trees.BehaviourTree(task).shutdown()
    assert row(nodes(task, ONE_ACTION)) == (N,) * 5 and robot.holds == [30]
    assert not task.board.is_open
    assert_restarts(task, robot)


BRANCHES = [
    "grasp", "s1A", "guard s1A", "track s1A", "ds1",
    "s1B", "guard s1B", "track s1B", "end after s1B",
    "s2", "guard s2", "track s2", "end after s2",
]  # fmt: skip
"""The task, its head s1A, the decision state and both branches of the extended graph."""


@pytest.mark.parametrize(("condition", "branch"), [("wide", "s1B"), ("small", "s2")])
def test_a_decision_runs_one_branch_and_the_other_stays_invalid(extended_graph, condition, branch):
    head = extended_graph.action("s1A").n_steps
    robot = grasp_robot(extended_graph.action("s1A").model, condition)
    with TaskTree(extended_graph, robot, name="grasp") as task:
        table = run(task, robot, nodes(task, BRANCHES))

        def branches(chosen: tuple, other: tuple = (N,) * 4) -> tuple:
            return chosen + other if branch == "s1B" else other + chosen

        # the head's last step, the choice and the branch's first step share a tick
        assert runs(table) == [
            ((R, R, R, R, N) + (N,) * 8, head - 1),
            ((R, R, S, S, R) + branches((R, R, R, N)), extended_graph.action(branch).n_steps - 1),
            ((S,) * 5 + branches((S,) * 4), 1),
        ]
        assert [d.chosen for d in task.trace] == [branch]
        assert robot.holds == []
        assert_restarts(task, robot, BRANCHES)
