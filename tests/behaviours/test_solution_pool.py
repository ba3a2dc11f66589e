"""SolutionPool after every tick: RUNNING through a switch to SUCCESS; FAILURE (an anomaly
with nothing to switch to, too many switches, a fault); INVALID (preemption, shutdown);
and each time a restart on the nominal solution at step 0."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from status_table import ANOMALY_AT, F, N, R, S, push_down, run, runs, tick

from cip_bt.behaviours import SolutionPool
from cip_bt.learning import ActionModel
from cip_bt.learning.synthetic import demonstration_and_repetition, grasp_and_lift
from cip_bt.testing import SMALL_FROM, SMALL_OBJECT, FakeRobot


@pytest.fixture(scope="module")
def small():
    """A second solution: lifting a small object, 4 cm higher."""
    trials = [
        t.copy() for t in demonstration_and_repetition(grasp_and_lift, seed=5, width=SMALL_OBJECT)
    ]
    for trial in trials:
        trial[:, 2] += np.linspace(0.0, 0.04, len(trial))
    return ActionModel.fit(trials)


def pool(solutions, robot, **kwargs) -> SolutionPool:
    return SolutionPool("pool", solutions=solutions, robot=robot, **kwargs)


def assert_restarts(node: SolutionPool, robot: FakeRobot) -> None:
    """RUNNING on the nominal solution from step 0, nothing left of the last run."""
    assert tick(node, robot, [node], 1) == [(R,)]
    assert (node.current, node.step, node.transitions, node.fault) == (0, 1, [], None)
    np.testing.assert_array_equal(robot.commands[-1], node.solutions[0].mean[1])


def test_the_nominal_solution_runs_to_success(s1_model, small, robot):
    node = pool([s1_model, small], robot)
    assert runs(run(node, robot, [node])) == [((R,), s1_model.n_steps - 1), ((S,), 1)]
    assert node.transitions == [] and robot.holds == []
    assert_restarts(node, robot)


def test_a_switch_keeps_it_running_to_the_end_of_the_other_solution(s1_model, small, robot):
    node = pool([s1_model, small], robot)
    robot.override("g", SMALL_OBJECT, start=SMALL_FROM)
    table = run(node, robot, [node])
    (switch,) = node.transitions
    assert switch.to_solution == 1 and node.current == 1
    assert runs(table) == [((R,), len(table) - 1), ((S,), 1)]
    assert node.step == small.n_steps - 1 and robot.holds == []
    robot.clear()
    assert_restarts(node, robot)


def test_an_anomaly_with_nothing_to_switch_to_fails_it(s1_model, robot):
    node = pool([s1_model], robot)
    push_down(robot)
    assert runs(run(node, robot, [node])) == [((R,), ANOMALY_AT), ((F,), 1)]
    assert "no other solution" in node.reason and robot.holds == [ANOMALY_AT]
    robot.clear()
    assert_restarts(node, robot)


def test_an_anomaly_after_the_last_allowed_switch_fails_it(s1_model, small, robot):
    node = pool([s1_model, small], robot, max_switches=0)
    push_down(robot)
    assert runs(run(node, robot, [node])) == [((R,), ANOMALY_AT), ((F,), 1)]
    assert node.reason == "anomaly (wrench) after 0 switches" and robot.holds == [ANOMALY_AT]


def test_a_fault_fails_it_holding_the_robot(s1_model, small, robot):
    node = pool([s1_model, small], robot)
    robot.fail(at=5, error=OSError("bus"))
    assert runs(run(node, robot, [node])) == [((R,), 5), ((F,), 1)]
    assert node.fault.call == "measure" and node.board.fault is node.fault
    assert robot.holds == [5]
    robot.clear()
    assert_restarts(node, robot)


def test_preemption_stops_it_holding_once(s1_model, small, robot):
    node = pool([s1_model, small], robot)
    tick(node, robot, [node], 30)
    node.stop(py_trees.common.Status.INVALID)
    assert node.status == N and robot.holds == [30]
    assert_restarts(node, robot)
    assert robot.holds == [30]


def test_shutdown_stops_it_holding_once_and_releases_its_board(s1_model, small, robot):
    node = pool([s1_model, small], robot)
    tick(node, robot, [node], 30)
    py_trees.trees.BehaviourTree(node).shutdown()
    assert node.status == N and robot.holds == [30] and not node.board.is_open
    assert_restarts(node, robot)
    assert node.board.is_open  # the new run registered its keys again
