"""SolutionPool after every tick: RUNNING through a switch to SUCCESS; FAILURE (an anomaly
with nothing to switch to, too many switches, a fault); INVALID (preemption, shutdown);
and each time a restart on the nominal solution at step 0. Every way a running pool stops
holds the robot once, and a pool releases the board of its own."""

from __future__ import annotations

import gc

import numpy as np
import py_trees
import pytest
from fake_world import FakeWorld
from py_trees.common import Status
from status_table import ANOMALY_AT, F, N, R, S, push_down, run, runs, tick

from cip_bt.behaviours import TaskBoard
from cip_bt.learning import ActionModel
from cip_bt.learning.synthetic import demonstration_and_repetition, grasp_and_lift
from cip_bt.teaching.execution import tick_in_world
from cip_bt.teaching.sbp import SolutionPool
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


def test_shutdown_of_a_solution_pool_holds_once_and_restarts(s1_model, s2_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    pool = SolutionPool("pool", solutions=[s1_model, s2_model], robot=robot)
    tree = py_trees.trees.BehaviourTree(pool)
    for _ in range(25):
        tree.tick()
        robot.step()
    assert pool.step == 25
    tree.shutdown()
    assert robot.holds == [25] and pool.status == Status.INVALID
    assert not pool.board.is_open
    tree.tick()
    assert pool.status == Status.RUNNING and pool.step == 1 and pool.board.is_open
    np.testing.assert_array_equal(robot.commands[-1], s1_model.mean[1])


@pytest.mark.parametrize("where", ["world.step", "until"])
def test_exception_in_tick_in_world_holds_a_solution_pool_once(s1_model, where):
    robot = FakeRobot(initial=s1_model.mean[0])
    root = py_trees.composites.Sequence(
        "sbp", memory=True, children=[SolutionPool("pool", solutions=[s1_model], robot=robot)]
    )

    def until() -> bool:
        if where == "until" and robot.t == 7:
            raise KeyboardInterrupt
        return False

    blow_up_at = 7 if where == "world.step" else None
    with pytest.raises((RuntimeError, KeyboardInterrupt)):
        tick_in_world(root, FakeWorld(robot, blow_up_at=blow_up_at), until=until)
    assert robot.holds == [7]
    assert all(n.status == Status.INVALID for n in root.iterate())


def footprint() -> tuple[int, int, int]:
    """Keys stored, keys known (metadata) and clients on the process-wide blackboard."""
    Blackboard = py_trees.blackboard.Blackboard
    return len(Blackboard.storage), len(Blackboard.metadata), len(Blackboard.clients)


def test_a_dropped_solution_pool_releases_its_own_board(s1_model):
    gc.collect()
    before = footprint()
    pools = [
        SolutionPool("pool", solutions=[s1_model], robot=FakeRobot(initial=s1_model.mean[0]))
        for _ in range(5)
    ]
    assert footprint()[0] == before[0] + len(TaskBoard.KEYS) * 5
    del pools
    gc.collect()
    assert footprint() == before
