"""Compiled loops and merges, ticked on a FakeRobot: RetryLoop and LoopBack, a shared
rest of the task; the status of every node, INVALID included, at the moments that
matter."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status
from shapes import SmallObjectRobot

from cip_bt.behaviours import LoopBack, RetryLoop, TaskBoard, TrackAction, unique_namespace
from cip_bt.compiler import compile_tree
from cip_bt.task_tree import TaskTree
from cip_bt.testing import tick_until_done

R, S, F, N = Status.RUNNING, Status.SUCCESS, Status.FAILURE, Status.INVALID

LOOP_NODES = [
    "loop", "s1AA", "guard s1AA", "track s1AA", "m1", "s1AB", "guard s1AB", "track s1AB",
    "ds1", "s1B", "guard s1B", "track s1B", "end after s1B", "s3", "guard s3", "track s3",
    "back to m1",
]  # fmt: skip


def statuses(task: py_trees.behaviour.Behaviour) -> dict[str, Status]:
    nodes = list(task.iterate())
    names = [n.name for n in nodes]
    assert len(names) == len(set(names))  # the loop graph has no shared rest
    return {n.name: n.status for n in nodes}


def expect(**groups: list[str]) -> dict[str, Status]:
    """Statuses by group: keys R, S, F name nodes with that status; all others INVALID."""
    out = dict.fromkeys(LOOP_NODES, N)
    for status, names in groups.items():
        out.update(
            dict.fromkeys(
                names, getattr(Status, {"R": "RUNNING", "S": "SUCCESS", "F": "FAILURE"}[status])
            )
        )
    return out


def tracker(task, action: str) -> TrackAction:
    return next(n for n in task.iterate() if isinstance(n, TrackAction) and n.action == action)


def pass_ticks(graph) -> tuple[int, int]:
    """Ticks up to the first retry, and of every further pass through s3."""
    n = {name: a.n_steps for name, a in graph.actions.items()}
    # consecutive actions share a tick: one ends and the next measures its step 0
    first = n["s1AA"] + n["s1AB"] + n["s3"] - 2
    return first, n["s1AB"] + n["s3"] - 1


def test_the_compiler_never_follows_a_back_edge(loop_graph):
    root = compile_tree(loop_graph, SmallObjectRobot(loop_graph.action("s1AA").model.mean[0]))
    names = [n.name for n in root.iterate()]
    assert sorted(names) == sorted(LOOP_NODES[1:])  # each once: finite, no recursion
    loop = next(n for n in root.iterate() if isinstance(n, RetryLoop))
    back = next(n for n in root.iterate() if isinstance(n, LoopBack))
    assert loop.name == "m1" and loop.limits == {"s3": 3} and loop.backs == [back]
    assert back.children == [] and back.loop == "m1" and back.action == "s3"


def test_a_loop_retries_from_step_0_and_finds_the_object_the_next_time(loop_graph):
    robot = SmallObjectRobot(loop_graph.action("s1AA").model.mean[0], until=260)
    task = TaskTree(loop_graph, robot)
    first, _ = pass_ticks(loop_graph)
    for _ in range(first):
        task.tick_once()
        robot.step()
    # the tick in which s3 came round: the loop stopped its subtree for a fresh start
    assert statuses(task) == expect(R=["loop", "s1AA", "m1"], S=["guard s1AA", "track s1AA"])
    assert [r.to_dict() for r in task.retries] == [
        {"loop": "m1", "action": "s3", "retry": 1, "retries": 3}
    ]
    assert tracker(task, "s1AB").starts == 1 and tracker(task, "s3").starts == 1
    task.tick_once()
    robot.step()
    again = tracker(task, "s1AB")
    assert again.starts == 2 and again.last_step == 0 and again.step == 1
    assert statuses(task) == expect(
        R=["loop", "s1AA", "m1", "s1AB", "guard s1AB", "track s1AB"],
        S=["guard s1AA", "track s1AA"],
    )
    result = tick_until_done(task, step=robot.step)
    assert result.status == S
    assert [f"{d.decision}->{d.chosen}" for d in task.trace] == ["ds1->s3", "ds1->s1B"]
    assert statuses(task) == expect(
        S=["loop", "s1AA", "guard s1AA", "track s1AA", "m1", "s1AB", "guard s1AB",
           "track s1AB", "ds1", "s1B", "guard s1B", "track s1B", "end after s1B"],
    )  # fmt: skip
    assert task.retry_limit is None and task.anomaly is None and task.fault is None
    assert robot.holds == []  # a retry is no stop: the robot goes on from where s3 ended
    n = {name: a.n_steps for name, a in loop_graph.actions.items()}
    assert first + 1 + result.ticks == first + n["s1AB"] + n["s1B"] - 1


def test_at_the_retry_limit_the_task_fails_with_the_robot_held(loop_graph):
    robot = SmallObjectRobot(loop_graph.action("s1AA").model.mean[0], until=None)
    task = TaskTree(loop_graph, robot)
    result = tick_until_done(task, step=robot.step)
    first, each = pass_ticks(loop_graph)
    assert result.status == F and result.ticks == first + 3 * each
    assert [r.retry for r in task.retries] == [1, 2, 3]
    assert task.retry_limit.to_dict() == {"loop": "m1", "action": "s3", "retries": 3}
    assert robot.holds == [result.ticks - 1]  # once, where s3 ended, at the limit
    assert task.anomaly is None and task.fault is None
    assert "retry limit reached: s3 led back to m1 once more after 3 retries" in (
        task.feedback_message
    )
    assert statuses(task) == expect(
        F=["loop", "s1AA", "m1", "s1AB", "ds1", "s3", "back to m1"],
        S=["guard s1AA", "track s1AA", "guard s1AB", "track s1AB", "guard s3", "track s3"],
    )
    assert [d.chosen for d in task.trace] == ["s3"] * 4
    assert tracker(task, "s3").starts == 4


def test_an_anomaly_in_the_loop_is_no_retry(loop_graph):
    robot = SmallObjectRobot(loop_graph.action("s1AA").model.mean[0], until=None)
    first, _ = pass_ticks(loop_graph)
    robot.deviate("fz", -20.0, start=first + 20)  # pulled down in the second pass
    task = TaskTree(loop_graph, robot)
    result = tick_until_done(task, step=robot.step)
    assert result.status == F and task.anomaly.action == "s1AB"
    assert len(task.retries) == 1 and task.retry_limit is None
    assert robot.holds == [first + task.anomaly.t_anomaly]  # the pass began at tick `first`
    assert statuses(task) == expect(
        F=["loop", "s1AA", "m1", "s1AB", "guard s1AB"],
        S=["guard s1AA", "track s1AA"],
    )  # the tracker was halted (INVALID) at the anomaly


def test_stopping_a_running_loop_holds_once_and_the_next_run_starts_afresh(loop_graph):
    robot = SmallObjectRobot(loop_graph.action("s1AA").model.mean[0], until=None)
    task = TaskTree(loop_graph, robot)
    tree = py_trees.trees.BehaviourTree(task)
    first, _ = pass_ticks(loop_graph)
    for _ in range(first + 10):
        tree.tick()
        robot.step()
    tree.shutdown()
    assert robot.holds == [first + 10]
    assert all(status == N for status in statuses(task).values())
    tree.setup()
    tree.tick()
    assert tracker(task, "s1AA").last_step == 0 and task.retries == []


def test_a_retry_loop_needs_its_back_edges_in_its_subtree():
    board = TaskBoard(unique_namespace("test/loop"))
    try:
        with pytest.raises(ValueError, match=r"no LoopBack in the subtree for back edges \['s3'\]"):
            RetryLoop(
                "m1",
                child=py_trees.behaviours.Success("body"),
                limits={"s3": 2},
                robot=None,
                board=board,
            )
    finally:
        board.close()


# -- a shared rest of the task -----------------------------------------------------------


def test_a_shared_rest_is_two_subtrees_over_one_model(merge_graph):
    root = compile_tree(merge_graph, SmallObjectRobot(merge_graph.action("s1A").model.mean[0]))
    copies = [n for n in root.iterate() if isinstance(n, TrackAction) and n.action == "s1BB"]
    assert len(copies) == 2 and copies[0] is not copies[1]
    model = merge_graph.action("s1BB").model
    assert all(copy.model is model for copy in copies)
    guards = [copy.parent for copy in copies]
    assert all(guard.monitor.model is model for guard in guards)
    assert [copy.parent.parent.parent.name for copy in copies] == ["s1BA", "s4"]


@pytest.mark.parametrize(("until", "branch"), [(240, "s4"), (0, "s1BA")])
def test_both_ways_into_the_shared_rest_reach_the_end(merge_graph, until, branch):
    robot = SmallObjectRobot(merge_graph.action("s1A").model.mean[0], until=until)
    task = TaskTree(merge_graph, robot)
    result = tick_until_done(task, step=robot.step)
    assert result.status == S and [d.chosen for d in task.trace] == [branch]
    ran = {(n.parent.parent.parent.name, n.status) for n in task.iterate()
           if isinstance(n, TrackAction) and n.action == "s1BB"}  # fmt: skip
    other = "s1BA" if branch == "s4" else "s4"
    assert ran == {(branch, S), (other, N)}
    n = {name: a.n_steps for name, a in merge_graph.actions.items()}
    assert result.ticks == n["s1A"] + n[branch] + n["s1BB"] - 2
