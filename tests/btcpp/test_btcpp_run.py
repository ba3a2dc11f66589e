"""The task run inside BehaviorTree.CPP, compared with the same task in py_trees."""

from __future__ import annotations

import gc
import socket

import numpy as np
import pytest
from py_trees.common import Status

bt = pytest.importorskip("behaviortreepy")

from cip_bt.btcpp import register, to_xml  # noqa: E402
from cip_bt.btcpp.compare import (  # noqa: E402
    BOX_CONDITIONS,
    box_robot,
    compare,
    run_btcpp,
    run_py_trees,
)
from cip_bt.graph import TaskGraph  # noqa: E402
from cip_bt.task_tree import TaskTree  # noqa: E402
from cip_bt.testing import FakeRobot, grasp_robot, tick_until_done  # noqa: E402

RUNNING = bt.NodeStatus.RUNNING


def tick(tree, robot, *, limit: int = 5000) -> tuple[object, int]:
    """Tick until the tree ends; the robot advances between ticks."""
    status, ticks = RUNNING, 0
    while status == RUNNING and ticks < limit:
        status = tree.tick_once()
        ticks += 1
        robot.step()
    return status, ticks


def task_tree(graph, robot, text: str | None = None):
    factory = bt.BehaviorTreeFactory()
    nodes = register(factory, graph, robot)
    return factory.create_tree_from_text(text or to_xml(graph)), nodes


@pytest.mark.parametrize("condition", BOX_CONDITIONS)
def test_box_sorting_runs_as_in_py_trees(box_graph, condition):
    outcomes = compare(box_graph, condition)
    ours, theirs = outcomes["py_trees"], outcomes["BT.CPP"]
    assert theirs == ours == outcomes["from_xml"]
    if condition.endswith("collision"):
        assert theirs.status == "FAILURE" and theirs.anomaly[0] == "s1B"
        assert theirs.anomaly[3] == "wrench" and theirs.holds == (theirs.anomaly[2] + 163,)
        assert theirs.ticks == theirs.holds[0] + 1
    else:
        branch = "s2" if condition.startswith("small") else "s1B"
        assert theirs.status == "SUCCESS" and theirs.path == (branch,) and theirs.holds == ()
        assert theirs.ticks == 164 + box_graph.action(branch).n_steps - 1


def test_records_are_the_py_trees_records(box_graph):
    robot = box_robot(box_graph, "wide-collision")
    reference = TaskTree(box_graph, robot)
    tick_until_done(reference, step=robot.step)
    robot = box_robot(box_graph, "wide-collision")
    tree, nodes = task_tree(box_graph, robot)
    assert tick(tree, robot)[0] == bt.NodeStatus.FAILURE
    ours, theirs = reference.anomaly, nodes.anomaly
    assert (theirs.t_thresh, theirs.t_anomaly, theirs.t_alpha) == (
        ours.t_thresh,
        ours.t_anomaly,
        ours.t_alpha,
    )
    assert theirs.ratios == pytest.approx(ours.ratios)
    np.testing.assert_array_equal(theirs.measurements, ours.measurements)
    assert [d.to_dict() for d in nodes.trace] == [d.to_dict() for d in reference.trace]
    assert nodes.fault is None


@pytest.mark.parametrize("graph_name", ["wide_graph", "single_graph"])
def test_nested_switch_and_single_branch_run_as_in_py_trees(request, graph_name):
    graph = request.getfixturevalue(graph_name)
    outcomes = []
    for run in (run_py_trees, run_btcpp):
        robot = FakeRobot(initial=graph.action("s1A").model.mean[0])
        outcomes.append(run(graph, robot, step=robot.step))
    assert outcomes[0] == outcomes[1]
    assert outcomes[1].status == "SUCCESS" and outcomes[1].path == ("s1B",)


@pytest.mark.parametrize("condition", ["wide", "small"])
def test_grasp_task_before_and_after_its_extension(s1_model, extended_graph, condition):
    taught = TaskGraph.from_action(s1_model, task_name="grasp")
    seen = []
    for graph in (taught, extended_graph):
        outcomes = []
        for run in (run_py_trees, run_btcpp):
            robot = grasp_robot(s1_model, condition)
            outcomes.append(run(graph, robot, step=robot.step))
        assert outcomes[0] == outcomes[1]
        seen.append(outcomes[1])
    before, after = seen
    if condition == "small":
        # the gripper anomaly that made the user extend the graph; then the new branch
        assert before.status == "FAILURE" and before.anomaly[0] == "s1"
        assert before.anomaly[3] == "gripper" and before.holds == (before.anomaly[2],)
        assert after.status == "SUCCESS" and after.path == ("s2",)
    else:
        assert before.status == after.status == "SUCCESS" and after.path == ("s1B",)


def test_without_monitoring_a_collision_goes_unnoticed(box_graph):
    robot = box_robot(box_graph, "wide-collision")
    factory = bt.BehaviorTreeFactory()
    nodes = register(factory, box_graph, robot, monitoring=False)
    status, ticks = tick(factory.create_tree_from_text(to_xml(box_graph)), robot)
    assert status == bt.NodeStatus.SUCCESS and ticks == 567
    assert nodes.anomaly is None and robot.holds == []


HOST = """<root BTCPP_format="4" main_tree_to_execute="cell">
  <BehaviorTree ID="cell">
    <{control} name="cell">
      <{condition} name="guard"/>
      <SubTree ID="box-sorting"/>
    </{control}>
  </BehaviorTree>
</root>"""


@pytest.mark.parametrize(
    ("control", "turns", "final"),
    [("ReactiveFallback", "SUCCESS", "SUCCESS"), ("ReactiveSequence", "FAILURE", "FAILURE")],
)
def test_a_reactive_parent_preempting_the_task_holds_the_robot_once(
    box_graph, control, turns, final
):
    robot = box_robot(box_graph, "wide-light")
    factory = bt.BehaviorTreeFactory()
    nodes = register(factory, box_graph, robot)
    before = bt.NodeStatus.FAILURE if turns == "SUCCESS" else bt.NodeStatus.SUCCESS

    def guard(node):
        return getattr(bt.NodeStatus, turns) if robot.t >= 300 else before

    factory.register_simple_condition("Guard", guard)
    factory.register_behavior_tree_from_text(to_xml(box_graph))
    factory.register_behavior_tree_from_text(HOST.format(control=control, condition="Guard"))
    tree = factory.create_tree("cell")
    status, ticks = tick(tree, robot)
    assert status.name == final and ticks == 301
    assert robot.holds == [300]
    assert nodes.guards["s1B"].status == Status.INVALID
    assert nodes.anomaly is None and nodes.fault is None
    assert [d.chosen for d in nodes.trace] == ["s1B"]
    tree.halt_tree()
    del tree
    gc.collect()
    assert robot.holds == [300]


def test_halt_tree_holds_once_and_the_next_run_starts_afresh(box_graph):
    robot = box_robot(box_graph, "wide-light")
    tree, nodes = task_tree(box_graph, robot)
    for _ in range(200):
        assert tree.tick_once() == RUNNING
        robot.step()
    assert [d.chosen for d in nodes.trace] == ["s1B"]
    tree.halt_tree()
    tree.halt_tree()
    assert robot.holds == [200]
    # the robot's state is where it was held; the task starts again from s1A
    robot.state = box_graph.action("s1A").model.mean[0]
    robot.clear()
    status, _ = tick(tree, robot)
    assert status == bt.NodeStatus.SUCCESS
    assert [d.chosen for d in nodes.trace] == ["s1B"] and robot.holds == [200]


def test_destroying_a_running_tree_holds_the_robot(box_graph):
    robot = box_robot(box_graph, "wide-light")
    tree, _ = task_tree(box_graph, robot)
    for _ in range(50):
        tree.tick_once()
        robot.step()
    del tree
    gc.collect()
    assert robot.holds == [50]


@pytest.mark.parametrize(
    ("script", "reason"),
    [
        (lambda r: r.fail(at=30, error=ConnectionError("link lost")), "ConnectionError: link lost"),
        (lambda r: r.fail(at=200), "NaN or inf"),
    ],
)
def test_robot_faults_fail_the_task_held_as_in_py_trees(box_graph, script, reason):
    outcomes = []
    for run in (run_py_trees, run_btcpp):
        robot = box_robot(box_graph, "wide-light")
        script(robot)
        outcomes.append(run(box_graph, robot, step=robot.step))
    ours, theirs = outcomes
    assert theirs == ours
    assert theirs.status == "FAILURE" and reason in theirs.fault
    assert len(theirs.holds) == 1 and theirs.ticks == theirs.holds[0] + 1


@pytest.mark.parametrize(
    ("edit", "reason", "held_at"),
    [
        (('modality="gripper"', 'modality="pose"'), "decides on 'pose'", 163),
        (('case_2="s2"', 'case_2="s3"'), "matches no case", 163),
    ],
)
def test_an_xml_that_disagrees_with_the_graph_fails_held(box_graph, edit, reason, held_at):
    robot = box_robot(box_graph, "small-light")
    tree, nodes = task_tree(box_graph, robot, to_xml(box_graph).replace(*edit))
    status, ticks = tick(tree, robot)
    assert status == bt.NodeStatus.FAILURE and ticks == held_at + 1
    assert reason in nodes.fault.reason
    assert robot.holds == [held_at]


@pytest.mark.parametrize(
    ("error", "reason"),
    [(KeyError("lost"), "KeyError: 'lost'"), (KeyboardInterrupt(), "KeyboardInterrupt")],
)
def test_an_error_inside_a_behaviour_is_a_fault_with_one_hold(
    box_graph, monkeypatch, capfd, error, reason
):
    robot = box_robot(box_graph, "wide-light")
    tree, nodes = task_tree(box_graph, robot)
    tracker = nodes.guards["s1A"].tracker
    update = tracker.update

    def broken():
        if tracker.step == 40:
            raise error
        return update()

    monkeypatch.setattr(tracker, "update", broken)
    status, ticks = tick(tree, robot)
    assert status == bt.NodeStatus.FAILURE and ticks == 41
    assert robot.holds == [40]
    assert nodes.fault.reason == reason and nodes.fault.step == 40
    assert "track s1A" in nodes.fault.node
    assert nodes.guards["s1A"].status == Status.INVALID
    # an interrupt is raised on, into the bindings, which print it
    assert ("KeyboardInterrupt" in capfd.readouterr().err) == isinstance(error, KeyboardInterrupt)


def test_register_checks_its_arguments(box_graph):
    robot = box_robot(box_graph, "wide-light")
    factory = bt.BehaviorTreeFactory()
    with pytest.raises(TypeError, match="BehaviorTreeFactory"):
        register(object(), box_graph, robot)
    with pytest.raises(TypeError, match="TaskGraph"):
        register(factory, "box-sorting", robot)
    register(factory, box_graph, robot)
    with pytest.raises(ValueError, match="once per factory"):
        register(factory, box_graph, robot)


@pytest.mark.skipif(not bt.GROOT2_AVAILABLE, reason="behaviortreepy built without ZeroMQ")
def test_a_groot2_publisher_watches_the_task(box_graph):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    robot = box_robot(box_graph, "small-light")
    tree, nodes = task_tree(box_graph, robot)
    publisher = bt.Groot2Publisher(tree, port)
    status, _ = tick(tree, robot)
    assert status == bt.NodeStatus.SUCCESS and [d.chosen for d in nodes.trace] == ["s2"]
    del publisher


@pytest.mark.parametrize(
    ("edit", "refusal"),
    [
        (("<CipTrack.s2 ", "<CipTrack.s9 "), "Node not recognized: CipTrack.s9"),
        (("<CipChoose.ds1 ", "<CipChoose.ds7 "), "Node not recognized: CipChoose.ds7"),
        (('SubTree ID="CipDecide.ds1"', 'SubTree ID="CipDecide.ds7"'), "CipDecide.ds7"),
        (('modality="gripper" ', ""), "mandatory port called [modality]"),
    ],
)
def test_an_xml_naming_what_the_graph_lacks_is_refused_when_the_tree_is_built(
    box_graph, edit, refusal
):
    """BehaviorTree.CPP's own checks refuse it in create_tree, before any tick."""
    robot = box_robot(box_graph, "wide-light")
    factory = bt.BehaviorTreeFactory()
    nodes = register(factory, box_graph, robot)
    text = to_xml(box_graph)
    assert edit[0] in text
    with pytest.raises(RuntimeError) as refused:
        factory.create_tree_from_text(text.replace(*edit))
    print(f"BT.CPP: {refused.value}")
    assert refusal in str(refused.value)
    assert robot.t == 0 and robot.holds == [] and nodes.trace == [] and nodes.fault is None
    assert factory.create_tree_from_text(text).tick_once() == RUNNING  # the export builds
