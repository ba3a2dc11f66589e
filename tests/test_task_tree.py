"""Tick-driven tests of compiled task trees inside host trees (no simulation)."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from cip_bt.compiler import compile_tree
from cip_bt.graph import TaskGraph
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot, grasp_robot, tick_until_done


def run(graph: TaskGraph, condition: str):
    robot = grasp_robot(graph.action(graph.outgoing("start")[0].name).model, condition)
    task = TaskTree(graph, robot)
    return task, robot, tick_until_done(task, step=robot.step)


def test_single_action_succeeds_in_n_ticks(s1_model):
    task, robot, result = run(TaskGraph.from_action(s1_model), "wide")
    assert result.status == Status.SUCCESS
    assert result.ticks == s1_model.n_steps
    assert task.anomaly is None and task.fault is None and robot.holds == []
    # every tick visits the action's guard and tracker; the last one reaches "end"
    assert result.ticks_of("end after s1") == [s1_model.n_steps - 1]


@pytest.mark.parametrize(("condition", "branch"), [("wide", "s1B"), ("small", "s2")])
def test_two_branch_graph_picks_branch_by_condition(extended_graph, condition, branch):
    task, robot, result = run(extended_graph, condition)
    head = extended_graph.action("s1A").n_steps
    tail = extended_graph.action(branch).n_steps
    assert result.status == Status.SUCCESS, task.feedback_message
    # the decision is taken in the tick of the head's last step
    assert result.ticks == head + tail - 1
    assert [d.chosen for d in task.trace] == [branch]
    decision = task.trace[0]
    assert decision.distances[branch] == min(decision.distances.values())
    other = "s2" if branch == "s1B" else "s1B"
    assert result.ticks_of(other) == []
    assert result.ticks_of("ds1")[0] == head - 1
    selector = task.decorated.children[1]
    assert selector.name == "ds1" and f"chose {branch}" in selector.feedback_message
    assert selector.children[[c.name for c in selector.children].index(other)].status == (
        Status.INVALID
    )


def test_force_deviation_fails_with_anomaly_record(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    sigma = s1_model.std[200, 9]
    robot.deviate(
        "fz", offset=-8.0 * max(sigma, 0.3) * s1_model.thresholds["wrench"], start=200, stop=240
    )
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    result = tick_until_done(task, step=robot.step)
    assert result.status == Status.FAILURE
    record = task.anomaly
    assert record.action == "s1" and record.modality == "wrench"
    assert abs(record.t_thresh - 200) <= 3
    assert record.t_anomaly == record.t_thresh + 29
    assert record.t_alpha == record.t_thresh + 10
    assert record.measurements.shape == (record.t_anomaly + 1, 15)
    assert record.ratios["wrench"] > 1.0
    assert robot.holds and robot.holds[0] == record.t_anomaly
    assert result.ticks == record.t_anomaly + 1
    assert "modality wrench" in task.feedback_message


def test_short_deviation_does_not_fire(s1_model):
    robot = FakeRobot(initial=s1_model.mean[0])
    robot.deviate("fz", offset=-20.0, start=200, stop=220)
    task, _, result = None, None, None
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    result = tick_until_done(task, step=robot.step)
    assert result.status == Status.SUCCESS and task.anomaly is None


def test_extend_regenerates_tree_inside_unchanged_host(s1_model, s2_model):
    graph = TaskGraph.from_action(s1_model)
    robot = grasp_robot(s1_model, "small")
    task = TaskTree(graph, robot)
    host = py_trees.composites.Sequence("host", memory=True, children=[task])
    first = tick_until_done(host, step=robot.step)
    assert first.status == Status.FAILURE and task.anomaly.modality == "gripper"
    graph.extend("s1", task.anomaly, s2_model)
    for condition, branch in (("small", "s2"), ("wide", "s1B")):
        robot = grasp_robot(s1_model, condition)
        task.robot = robot  # the same host and TaskTree, a fresh robot per run
        task.recompile()
        result = tick_until_done(host, step=robot.step)
        assert result.status == Status.SUCCESS, task.feedback_message
        assert [d.chosen for d in task.trace] == [branch]
        assert host.children == [task]


def test_recompiles_on_revision_change_between_runs_only(s1_model, small_anomaly, s2_model):
    graph = TaskGraph.from_action(s1_model)
    robot = grasp_robot(s1_model, "wide")
    task = TaskTree(graph, robot)
    old_root = task.decorated
    for _ in range(5):
        task.tick_once()
        robot.step()
    assert task.status == Status.RUNNING
    graph.extend("s1", small_anomaly, s2_model)
    task.tick_once()
    assert task.decorated is old_root, "no swap in the middle of a run"
    with pytest.raises(RuntimeError, match="while the task is running"):
        task.recompile()
    result = tick_until_done(task, step=robot.step)
    assert result.status == Status.SUCCESS
    assert task.compiled_revision == 1
    robot = grasp_robot(s1_model, "small")
    task.robot = robot
    # the next run starts with the graph's new revision
    task.tick_once()
    assert task.decorated is not old_root and task.compiled_revision == graph.revision
    assert [c.name for c in task.decorated.children] == ["guard s1A", "ds1"]


def test_the_new_tree_is_swapped_in_by_initialise_and_ticked_in_that_tick(
    s1_model, small_anomaly, s2_model
):
    graph = TaskGraph.from_action(s1_model)
    robot = grasp_robot(s1_model, "small")
    task = TaskTree(graph, robot)
    old = task.decorated
    graph.extend("s1", small_anomaly, s2_model)
    # TaskTree.tick only holds the task's line around py_trees' own tick, whose
    # initialise() does the swap: the life cycle, nothing of it re-implemented
    ticks = []
    own = py_trees.decorators.Decorator.tick

    def spy(self):
        ticks.append(self)
        yield from own(self)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(py_trees.decorators.Decorator, "tick", spy)
        visited = [node.name for node in task.tick()]
    assert ticks[0] is task and ticks.count(task) == 1  # (the guard is a decorator too)
    new = task.decorated
    assert new is not old and old.parent is None and new.parent is task
    assert old.status == Status.INVALID and old.children[0].status == Status.INVALID
    assert visited == ["track s1A", "guard s1A", "s1A", task.name]
    assert [new.status, new.children[0].status, new.children[1].status] == [
        Status.RUNNING,
        Status.RUNNING,
        Status.INVALID,
    ]
    assert task.status == Status.RUNNING and task.compiled_revision == graph.revision
    assert task.feedback_message.startswith("track s1A")
    assert len(robot.commands) == 1 and robot.holds == []


def test_two_task_trees_keep_separate_blackboard_keys(s1_model):
    graph = TaskGraph.from_action(s1_model)
    disturbed = FakeRobot(initial=s1_model.mean[0]).deviate("fz", -30.0, start=50)
    calm = FakeRobot(initial=s1_model.mean[0])
    first = TaskTree(graph, disturbed, namespace="/left")
    second = TaskTree(graph, calm, namespace="/right")
    host = py_trees.composites.Parallel(
        "host", policy=py_trees.common.ParallelPolicy.SuccessOnAll(), children=[first, second]
    )

    def step():
        disturbed.step()
        calm.step()

    tick_until_done(host, step=step)
    assert first.status == Status.FAILURE and first.anomaly.modality == "wrench"
    assert second.status == Status.RUNNING or second.anomaly is None
    storage = py_trees.blackboard.Blackboard.storage
    assert storage["/left/anomaly"] is first.anomaly
    assert storage["/right/anomaly"] is None
    assert TaskTree(graph, calm).namespace != TaskTree(graph, calm).namespace


@pytest.mark.parametrize(
    ("script", "reason"),
    [
        (lambda r: r.fail(at=30, error=ConnectionError("link lost")), "ConnectionError: link lost"),
        (lambda r: r.fail(at=30), "NaN or inf"),
    ],
)
def test_robot_faults_fail_branch_and_hold(s1_model, script, reason):
    robot = FakeRobot(initial=s1_model.mean[0])
    script(robot)
    task = TaskTree(TaskGraph.from_action(s1_model), robot)
    host = py_trees.composites.Sequence("host", memory=True, children=[task])
    result = tick_until_done(host, step=robot.step)
    assert result.status == Status.FAILURE and result.ticks == 31
    assert robot.holds == [30]
    assert task.fault.step == 30 and reason in task.fault.reason
    assert reason in task.feedback_message
    assert task.anomaly is None


class SecondMeasureFails(FakeRobot):
    """Raises on the second ``measure()`` at step ``at``: within one tick, the head's
    tracker measures its last step first, then the decision state measures on entry."""

    def __init__(self, initial, *, at: int) -> None:
        super().__init__(initial)
        self.at = at
        self.measures_at = 0

    def measure(self):
        if self.t == self.at:
            self.measures_at += 1
            if self.measures_at == 2:
                raise RuntimeError("sensor")
        return super().measure()


def test_decision_fault_is_reported(extended_graph):
    head = extended_graph.action("s1A")
    robot = SecondMeasureFails(head.model.mean[0], at=head.n_steps - 1)
    task = TaskTree(extended_graph, robot)
    result = tick_until_done(task, step=robot.step)
    assert result.status == Status.FAILURE and result.ticks == head.n_steps
    by_name = {node.name: node for node in task.iterate()}
    assert by_name["track s1A"].status == Status.SUCCESS  # the head went through
    assert by_name["ds1"].status == Status.FAILURE
    assert all(by_name[n].status == Status.INVALID for n in ("s1B", "s2"))  # no branch ran
    fault = task.fault
    assert (fault.node, fault.call, fault.step) == ("ds1", "measure", -1)
    assert "RuntimeError: sensor" in fault.reason
    assert task.trace == [] and robot.holds == [head.n_steps - 1]


def test_monitoring_switch(s1_model):
    graph = TaskGraph.from_action(s1_model)
    robot = FakeRobot(initial=s1_model.mean[0]).deviate("fz", -30.0, start=50)
    root = compile_tree(graph, robot, namespace="/unwatched", monitoring={"s1": False})
    result = tick_until_done(root, step=robot.step)
    assert result.status == Status.SUCCESS
    with pytest.raises(ValueError, match="unknown actions"):
        compile_tree(graph, robot, monitoring={"s7": False})


def test_the_walk_of_a_task_is_py_trees_own_and_follows_a_recompile(
    s1_model, small_anomaly, s2_model
):
    graph = TaskGraph.from_action(s1_model)
    robot = grasp_robot(s1_model, "small")
    with TaskTree(graph, robot) as task:

        def default_walk():
            return list(py_trees.behaviour.Behaviour.iterate(task))

        assert list(task.iterate()) == default_walk()
        assert list(task.iterate()) == default_walk()  # kept, and still the same
        graph.extend("s1", small_anomaly, s2_model)
        task.tick_once()  # the run starts with the recompiled tree
        walk = list(task.iterate())
        assert walk == default_walk() and "guard s2" in [n.name for n in walk]
        assert list(task.iterate(direct_descendants=True)) == [task.decorated, task]
