"""Blackboard hygiene: a task releases what it registered; every record write is seen."""

from __future__ import annotations

import gc

import py_trees
import pytest
from py_trees.common import Status

from cip_bt.behaviours import TaskBoard
from cip_bt.graph import TaskGraph
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot, grasp_robot, tick_until_done

Blackboard = py_trees.blackboard.Blackboard


def footprint() -> tuple[int, int, int]:
    """Keys stored, keys known (metadata) and clients on the process-wide blackboard."""
    return len(Blackboard.storage), len(Blackboard.metadata), len(Blackboard.clients)


@pytest.fixture()
def activity():
    Blackboard.enable_activity_stream()
    yield Blackboard.activity_stream
    Blackboard.disable_activity_stream()


def test_closing_200_tasks_leaves_the_blackboard_as_it_was(s1_model):
    graph = TaskGraph.from_action(s1_model)
    robot = FakeRobot(initial=s1_model.mean[0])
    gc.collect()  # tasks other tests dropped release their keys now, not in the loop
    before = footprint()
    gc.disable()  # only close() may release them here
    try:
        for k in range(200):
            task = TaskTree(graph, robot)
            if k % 2:
                task.close()
            else:
                with task:
                    task.tick_once()  # a run in progress is stopped and the robot held
        assert footprint() == before
    finally:
        gc.enable()
    assert len(robot.holds) == 100


def test_an_unclosed_task_releases_its_keys_when_collected(s1_model):
    graph = TaskGraph.from_action(s1_model)
    robot = FakeRobot(initial=s1_model.mean[0])
    gc.collect()
    before = footprint()
    tasks = [TaskTree(graph, robot) for _ in range(20)]
    assert footprint()[0] == before[0] + len(TaskBoard.KEYS) * 20
    del tasks
    gc.collect()
    assert footprint() == before


def test_shutdown_releases_keys_and_the_next_run_registers_them(extended_graph):
    robot = grasp_robot(extended_graph.action("s1A").model, "small")
    task = TaskTree(extended_graph, robot, namespace="/hygiene/sorting")
    tree = py_trees.trees.BehaviourTree(task)
    assert tick_until_done(tree, step=robot.step).status == Status.SUCCESS
    tree.shutdown()
    assert not any(key.startswith("/hygiene/sorting/") for key in Blackboard.storage)
    assert [d.chosen for d in task.trace] == ["s2"]  # still readable on the task
    robot.t = 0
    robot.clear()
    tree.setup()
    assert Blackboard.storage["/hygiene/sorting/trace"] == task.trace
    tree.tick()
    assert Blackboard.storage["/hygiene/sorting/trace"] == [] and task.trace == []
    tree.shutdown()


def test_every_decision_and_record_is_a_write_in_the_activity_stream(extended_graph, activity):
    robot = grasp_robot(extended_graph.action("s1A").model, "wide")
    task = TaskTree(extended_graph, robot, name="sorting", namespace="/activity/sorting")
    assert tick_until_done(task, step=robot.step).status == Status.SUCCESS
    writes = [
        (a.key, a.client_name, a.current_value) for a in activity.data if a.activity_type == "WRITE"
    ]
    trace_writes = [w for w in writes if w[0] == "/activity/sorting/trace"]
    # the reset at the start of the run, then the decision
    assert [len(w[2]) for w in trace_writes] == [0, 1]
    assert trace_writes[1][2][0].chosen == "s1B"
    assert {w[1] for w in trace_writes} == {"cip_bt/sorting"}

    robot = FakeRobot(initial=extended_graph.action("s1A").model.mean[0]).deviate(
        "fz", -30.0, start=50
    )
    with TaskTree(extended_graph, robot, namespace="/activity/fails") as failing:
        tick_until_done(failing, step=robot.step)
    anomaly_writes = [
        a
        for a in activity.data
        if a.key == "/activity/fails/anomaly" and a.activity_type == "WRITE"
    ]
    assert anomaly_writes[-1].current_value is failing.anomaly is not None


def test_a_fault_is_a_write_in_the_activity_stream(s1_model, activity):
    robot = FakeRobot(initial=s1_model.mean[0]).fail(at=30, error=OSError("bus"))
    with TaskTree(TaskGraph.from_action(s1_model), robot, namespace="/activity/fault") as task:
        tick_until_done(task, step=robot.step)
        writes = [
            a
            for a in activity.data
            if a.key == "/activity/fault/fault" and a.activity_type == "WRITE"
        ]
        assert writes[-1].current_value is task.fault
        assert task.fault.call == "measure" and task.fault.step == 30


def test_closing_one_task_leaves_another_of_its_kind_alone(s1_model):
    graph = TaskGraph.from_action(s1_model)
    robot = FakeRobot(initial=s1_model.mean[0]).deviate("fz", -30.0, start=50)
    left = TaskTree(graph, robot, namespace="/left2")
    right = TaskTree(graph, FakeRobot(initial=s1_model.mean[0]), namespace="/right2")
    tick_until_done(left, step=robot.step)
    left.close()
    assert "/left2/anomaly" not in Blackboard.storage
    assert left.anomaly is not None  # kept on the task
    assert Blackboard.storage["/right2/anomaly"] is None and right.anomaly is None
    right.close()


def test_a_board_rejects_an_empty_namespace():
    with pytest.raises(ValueError, match="namespace must be a non-empty string"):
        TaskBoard("/")
