"""Every way a running task stops holds the robot exactly once; the next run starts at 0.

The host stops a task by preemption (``stop(INVALID)``), by py_trees'
``BehaviourTree.shutdown()``, or by an exception out of its loop. ``interrupt()`` does
not stop the task at all; the tests pin down what it does so the README can say it.
"""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from fake_world import FakeWorld
from py_trees.common import Status

from cip_bt.behaviours import TrackAction
from cip_bt.compiler import compile_tree
from cip_bt.graph import TaskGraph
from cip_bt.task_tree import TaskTree
from cip_bt.teaching.execution import execute
from cip_bt.testing import FakeRobot, grasp_robot, tick_until_done


def tick(tree: py_trees.trees.BehaviourTree, robot: FakeRobot, n: int) -> None:
    for _ in range(n):
        tree.tick()
        robot.step()


def trackers(root: py_trees.behaviour.Behaviour) -> list[TrackAction]:
    return [n for n in root.iterate() if isinstance(n, TrackAction)]


def assert_restarts_at_step_0(root, robot: FakeRobot, model) -> None:
    """The next tick measures step 0 of the first action and commands its mean[1]."""
    root.tick_once()
    first = trackers(root)[0]
    assert first.status == Status.RUNNING and first.last_step == 0
    np.testing.assert_array_equal(robot.commands[-1], model.mean[1])


def test_preemption_holds_once_and_restarts(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    emergency = py_trees.behaviours.StatusQueue(
        name="emergency", queue=[Status.FAILURE] * 10, eventually=Status.SUCCESS
    )
    host = py_trees.composites.Selector("host", memory=False, children=[emergency, task])
    for _ in range(11):
        host.tick_once()
        robot.step()
    assert task.status == Status.INVALID and robot.holds == [10]
    assert all(n.status == Status.INVALID for n in task.iterate())
    assert_restarts_at_step_0(task, robot, s1_model)
    assert robot.holds == [10]


def test_shutdown_holds_once_and_restarts(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    tree = py_trees.trees.BehaviourTree(
        py_trees.composites.Sequence("host", memory=True, children=[task])
    )
    tree.setup()
    tick(tree, robot, 40)
    assert task.status == Status.RUNNING
    tree.shutdown()
    assert robot.holds == [40]
    assert all(n.status == Status.INVALID for n in task.iterate())
    tree.shutdown()  # a second shutdown of a stopped task does nothing
    assert robot.holds == [40]
    tree.setup()
    assert_restarts_at_step_0(task, robot, s1_model)


def test_shutdown_in_a_branch_after_a_decision_holds_once(extended_graph):
    robot = grasp_robot(extended_graph.action("s1A").model, "small")
    task = TaskTree(extended_graph, robot)
    tree = py_trees.trees.BehaviourTree(task)
    head = extended_graph.action("s1A").n_steps
    tick(tree, robot, head + 20)
    (running,) = [t for t in trackers(task) if t.status == Status.RUNNING]
    assert running.action == "s2" and running.last_step == 20
    tree.shutdown()
    assert robot.holds == [head + 20]
    assert all(n.status == Status.INVALID for n in task.iterate())
    assert [d.chosen for d in task.trace] == ["s2"]  # the records outlive the shutdown
    assert not task.board.is_open
    assert_restarts_at_step_0(task, robot, extended_graph.action("s1A").model)
    assert task.board.is_open and task.trace == []  # the new run registered them again


def test_shutdown_of_a_bare_compiled_tree_restarts_it(extended_graph):
    robot = grasp_robot(extended_graph.action("s1A").model, "wide")
    root = compile_tree(extended_graph, robot, namespace="/bare")
    tree = py_trees.trees.BehaviourTree(root)
    tick(tree, robot, 30)
    tree.shutdown()
    assert robot.holds == [30]
    assert all(n.status == Status.INVALID for n in root.iterate())
    assert_restarts_at_step_0(root, robot, extended_graph.action("s1A").model)


def test_interrupt_only_ends_tick_tock_the_task_keeps_running(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    tree = py_trees.trees.BehaviourTree(task)

    def after_tick(tree: py_trees.trees.BehaviourTree) -> None:
        robot.step()
        if robot.t == 15:
            tree.interrupt()

    tree.tick_tock(period_ms=0, post_tick_handler=after_tick)
    # tick_tock returned after the 15th tick; nothing was stopped or held
    assert tree.count == 15 and task.status == Status.RUNNING and robot.holds == []
    tree.tick()
    assert trackers(task)[0].last_step == 15  # ticking again resumes, it does not restart
    # what the README tells the user to do after interrupt(): shut the tree down
    tree.shutdown()
    assert robot.holds == [15] and task.status == Status.INVALID


def test_interrupt_before_tick_tock_makes_it_return_without_a_tick(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    tree = py_trees.trees.BehaviourTree(TaskTree(TaskGraph.from_action(s1_model), robot))
    tree.interrupt()
    tree.tick_tock(period_ms=0, number_of_iterations=5)
    assert tree.count == 0 and tree.root.status == Status.INVALID
    tree.tick_tock(period_ms=0, number_of_iterations=5)  # the flag is reset by then
    assert tree.count == 5


def test_exception_in_execute_holds_once_and_the_next_run_is_clean(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    with pytest.raises(RuntimeError, match="blew up"):
        execute(task, FakeWorld(robot, blow_up_at=20))
    assert task.status == Status.INVALID and robot.holds == [20]
    # the next run starts at step 0: no false pose anomaly from resuming mid-action
    robot.t = 0
    run = execute(task, FakeWorld(robot))
    assert run.status == Status.SUCCESS and run.ticks == s1_model.n_steps
    assert run.anomaly is None and run.fault is None
    assert robot.holds == [20, s1_model.n_steps - 1]  # the second: settle() after the run


def test_execute_stops_a_tree_left_running(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    for _ in range(12):
        task.tick_once()
        robot.step()
    robot.t = 0
    run = execute(task, FakeWorld(robot))
    assert robot.holds[0] == 0  # held once before the run starts
    assert run.status == Status.SUCCESS and run.ticks == s1_model.n_steps


def test_exception_in_tick_until_done_holds_once(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    task = TaskTree(TaskGraph.from_action(s1_model), robot)

    def step() -> None:
        robot.step()
        if robot.t == 9:
            raise ConnectionError("host lost")

    with pytest.raises(ConnectionError):
        tick_until_done(task, step=step)
    assert task.status == Status.INVALID and robot.holds == [9]


def test_anomaly_then_shutdown_holds_once(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0]).deviate("fz", -30.0, start=50)
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    tree = py_trees.trees.BehaviourTree(task)
    result = tick_until_done(tree, step=robot.step)
    assert result.status == Status.FAILURE and task.anomaly is not None
    assert robot.holds == [task.anomaly.t_anomaly]
    tree.shutdown()  # nothing runs any more: no second hold
    assert robot.holds == [task.anomaly.t_anomaly]


class BrakeFails(FakeRobot):
    """A fake robot whose ``hold()`` raises; every attempt is counted."""

    def __init__(self, initial: np.ndarray) -> None:
        super().__init__(initial)
        self.hold_attempts: list[int] = []

    def hold(self) -> None:
        self.hold_attempts.append(self.t)
        raise RuntimeError("brake not engaged")


@pytest.mark.parametrize("how", ["preemption", "shutdown"])
def test_a_failing_hold_when_stopping_is_a_fault(s1_model, how):
    robot = BrakeFails(initial=s1_model.mean[0])
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    tree = py_trees.trees.BehaviourTree(task)
    tick(tree, robot, 12)
    if how == "preemption":
        task.stop(Status.INVALID)
    else:
        tree.shutdown()
    assert robot.hold_attempts == [12] and task.status == Status.INVALID
    fault = task.fault
    assert (fault.node, fault.call, fault.step) == ("track s1", "hold", 11)
    assert "RuntimeError: brake not engaged" in fault.reason and "stopping s1" in fault.reason


def test_a_failing_hold_at_an_anomaly_is_published_with_it(s1_model):
    robot = BrakeFails(initial=s1_model.mean[0]).deviate("fz", -30.0, start=50)
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    result = tick_until_done(py_trees.trees.BehaviourTree(task), step=robot.step)
    anomaly, fault = task.anomaly, task.fault
    assert result.status == Status.FAILURE and anomaly.modality == "wrench"
    assert robot.hold_attempts == [anomaly.t_anomaly]
    assert (fault.call, fault.step) == ("hold", anomaly.t_anomaly)
    assert "brake not engaged" in fault.reason and "wrench anomaly" in fault.reason
    assert "brake not engaged" in task.feedback_message
    assert anomaly.describe() in task.feedback_message
