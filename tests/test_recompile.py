"""Recompiling after edits builds only what changed, and gives what a fresh compile gives.

The property: after any sequence of edits (split, add_action, extend, add_branch,
merge with and without loops, refine), with runs of the task in between, the tree a
:class:`~cip_bt.task_tree.TaskTree` recompiled has the structure, names, node types
and parameters of a fresh ``compile_tree`` of the same graph, every node INVALID and
linked to its parent, and unique ids.
"""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from py_trees.common import Status

from cip_bt.behaviours import (
    ActionSequence,
    AnomalyGuard,
    DecisionSelector,
    LoopBack,
    RetryLoop,
    TrackAction,
)
from cip_bt.compiler import CompiledTree, compile_tree, sequential_ids
from cip_bt.errors import GraphError
from cip_bt.graph import TaskGraph
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot, tick_until_done

MODALITIES = ("pose", "wrench", "gripper")


def describe(node: py_trees.behaviour.Behaviour) -> tuple:
    """What a fresh compile decides about ``node`` and its subtree, as plain values."""
    own: tuple = ()
    if isinstance(node, AnomalyGuard):
        own = (node.alpha, node.monitoring, node.monitor.consecutive, id(node.monitor.model))
        assert node.tracker is node.children[0]
    elif isinstance(node, TrackAction):
        own = (node.action, id(node.model), node.start_step, node.io.node)
    elif isinstance(node, DecisionSelector):
        own = (
            node.modality,
            tuple(node.labels),
            node._references.tolist(),
            node.scale.tolist(),
            node.io.node,
        )
    elif isinstance(node, RetryLoop):
        own = (sorted(node.limits.items()), sorted((b.name, b.action) for b in node.backs))
    elif isinstance(node, LoopBack):
        own = (node.loop, node.action)
    elif isinstance(node, ActionSequence):
        own = (node.memory,)
    children = tuple(describe(child) for child in node.children)
    return (type(node).__name__, node.name, own, children)


def check_like_fresh(task: TaskTree) -> None:
    """The task's tree is what compile_tree gives, INVALID, linked, with unique ids."""
    fresh = compile_tree(task.graph, task.robot, namespace="/cip_bt/fresh")
    root = task.decorated
    assert describe(root) == describe(fresh)
    nodes = list(root.iterate())
    assert len({node.id for node in nodes}) == len(nodes)
    assert root.parent is task
    for node in nodes:
        assert node.status == Status.INVALID, node.name
        for child in node.children:
            assert child.parent is node, (child.name, node.name)
        io = getattr(node, "io", None)
        if io is not None:
            assert io.board is task.board and io.robot is task.robot


class Nothing(Exception):
    """No node or action an edit could apply to."""


class Editor:
    """Random edits of a graph, each drawn from integers; an edit the graph refuses
    (GraphError) leaves it unchanged and is skipped."""

    def __init__(self, graph: TaskGraph, models, draw) -> None:
        self.graph = graph
        self.models = models
        self.draw = draw
        self.refined = False

    def pick(self, items):
        items = list(items)
        if not items:
            raise Nothing
        return items[self.draw(len(items))]

    def apply(self, kind: str) -> None:
        try:
            getattr(self, kind)(self.graph)
        except (GraphError, Nothing):
            pass

    def split(self, graph):
        action = self.pick(a for a in graph.actions.values() if a.n_steps > 2)
        graph.split(action.name, 1 + self.draw(action.n_steps - 2), modality=self.modality())

    def add_action(self, graph):
        graph.add_action(self.pick(n.id for n in graph.decisions), self.pick(self.models))

    def extend(self, graph):
        action = self.pick(a for a in graph.actions.values() if a.n_steps > 40)
        anomaly = {"action": action.name, "t_thresh": self.draw(action.n_steps - 35)}
        anomaly["modality"] = self.modality()
        graph.extend(action.name, anomaly, self.pick(self.models))

    def add_branch(self, graph):
        decision = self.pick(n.id for n in graph.decisions)
        branch = self.pick(graph.outgoing(decision)).name
        anomaly = {"action": branch, "t_thresh": 3, "modality": self.modality()}
        graph.add_branch(decision, self.pick(self.models), anomaly=anomaly)

    def merge(self, graph):
        ending = [a for a in graph.actions.values() if graph.nodes[a.target].kind == "end"]
        action = self.pick(ending)
        into = self.pick(a for a in graph.actions.values() if a.name != action.name)
        retries = self.pick([None, 1, 2])
        graph.merge(action.name, into.name, self.draw(into.n_steps), retries=retries)

    def refine(self, graph):
        if self.refined:  # a fit each: once per sequence keeps the test quick
            return
        self.refined = True
        action = self.pick(a for a in graph.actions.values() if a.n_steps >= 60)
        trial = np.array(action.model.trials[0])
        trial[:, :3] += 1e-4
        graph.refine(action.name, trial)

    def modality(self) -> str:
        return MODALITIES[self.draw(3)]


EDITS = ("split", "add_action", "extend", "add_branch", "merge", "refine")


@pytest.fixture(scope="module")
def models(s1_model, s2_model):
    return [s2_model, s1_model.split(150)[1], s1_model.split(250)[1]]


@settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    steps=st.lists(
        st.tuples(st.sampled_from(EDITS), st.integers(0, 60), st.booleans()),
        min_size=1,
        max_size=8,
    ),
    data=st.data(),
)
def test_an_incremental_recompile_equals_a_fresh_compile(s1_model, models, steps, data):
    graph = TaskGraph.from_action(s1_model, task_name="edited")
    robot = FakeRobot(initial=s1_model.mean[0])
    editor = Editor(graph, models, lambda n: data.draw(st.integers(0, max(n - 1, 0))))
    with TaskTree(graph, robot) as task:
        for kind, ticks, swap_by_tick in steps:
            for _ in range(ticks):  # a run, perhaps left RUNNING
                task.tick_once()
                robot.step()
            editor.apply(kind)
            if task.status == Status.RUNNING:
                task.stop(Status.INVALID)
            if swap_by_tick:
                task.tick_once()  # initialise() recompiles, then the tick runs
                task.stop(Status.INVALID)
            else:
                task.recompile()
            check_like_fresh(task)


def test_an_edit_builds_only_what_it_changed(s1_model, models):
    graph = TaskGraph.from_action(s1_model, task_name="chain")
    tail = "s1"
    for _ in range(5):
        graph.add_action(graph.split(tail, 20, modality="pose"), models[0])
        tail = f"{tail}B"
    compiled = CompiledTree(graph, FakeRobot(initial=s1_model.mean[0]), board=board("chain"))
    everything = compiled.built
    kept = {node.name: node for node in compiled.root.iterate()}
    graph.add_action("ds5", models[1])  # one more branch at the deepest decision state
    compiled.recompile(graph)
    # ds5 (its branches changed), the new branch's sequence, guard, tracker and end leaf
    assert compiled.built == 5 and everything == len(kept)
    again = {node.name: node for node in compiled.root.iterate()}
    new = {name for name in again if again[name] is not kept.get(name)}
    assert new == {"ds5", "s7", "guard s7", "track s7", "end after s7"}
    assert [c.name for c in again["ds5"].children] == ["s1BBBBB", "s6", "s7"]


def board(name):
    from cip_bt.behaviours import TaskBoard

    return TaskBoard(f"/recompile/{name}")


def test_a_refinement_rebuilds_the_refined_action_and_the_decisions_it_leaves(
    extended_graph,
):
    robot = FakeRobot(initial=extended_graph.action("s1A").model.mean[0])
    compiled = CompiledTree(extended_graph, robot, board=board("refine"))
    before = {node.name: node for node in compiled.root.iterate()}
    s2 = extended_graph.action("s2")
    extended_graph.refine("s2", np.array(s2.model.trials[0]))
    compiled.recompile(extended_graph)
    after = {node.name: node for node in compiled.root.iterate()}
    rebuilt = {name for name in after if after[name] is not before[name]}
    # the decision state compares on s2's first mean sample: built again too
    assert rebuilt == {"ds1", "guard s2", "track s2"}
    assert after["track s2"].model is extended_graph.action("s2").model


def running(graph: TaskGraph, name: str, ticks: int):
    """A compiled tree of ``graph`` on a fake robot, ticked ``ticks`` times."""
    robot = FakeRobot(initial=graph.action("s1A").model.mean[0])
    compiled = CompiledTree(graph, robot, board=board(name))
    for _ in range(ticks):
        compiled.root.tick_once()
        robot.step()
    return compiled, compiled.root, robot


def test_a_running_tree_stopped_by_recompile_holds_the_robot_once(extended_graph):
    compiled, root, robot = running(extended_graph, "running", 12)
    tracker = next(n for n in root.iterate() if n.name == "track s1A")
    assert tracker.status == Status.RUNNING and tracker.last_step == 11
    extended_graph.add_action("ds1", extended_graph.action("s2").model)
    new_root = compiled.recompile(extended_graph)
    assert robot.holds == [12]  # once, where the tracker stopped (robot.t when held)
    assert new_root is root  # s1A's sequence is kept; its tracker starts again at 0
    assert tracker.status == Status.INVALID
    commands = len(robot.commands)
    new_root.tick_once()
    assert tracker.last_step == 0 and len(robot.commands) == commands + 1
    assert robot.holds == [12]


def test_a_task_stopped_for_an_edit_holds_once_and_restarts_at_step_0(extended_graph):
    robot = FakeRobot(initial=extended_graph.action("s1A").model.mean[0])
    with TaskTree(extended_graph, robot) as task:
        host = py_trees.trees.BehaviourTree(task)
        for _ in range(8):
            host.tick()
            robot.step()
        task.stop(Status.INVALID)  # a higher-priority branch, or the user editing
        assert robot.holds == [8]
        extended_graph.split("s2", 30, modality="wrench")
        host.tick()  # the next run recompiles first
        assert task.compiled_revision == extended_graph.revision and robot.holds == [8]
        tracker = next(n for n in task.iterate() if n.name == "track s1A")
        assert tracker.status == Status.RUNNING and tracker.last_step == 0
        check_after = compile_tree(extended_graph, robot, namespace="/cip_bt/after")
        assert describe(task.decorated) == describe(check_after)
        result = tick_until_done(host.root, step=robot.step)
        assert result.status in (Status.SUCCESS, Status.FAILURE)


def test_a_refused_graph_keeps_the_previous_tree(extended_graph):
    robot = FakeRobot(initial=extended_graph.action("s1A").model.mean[0])
    compiled = CompiledTree(extended_graph, robot, board=board("refused"))
    root = compiled.root
    shape = describe(root)
    extended_graph._actions = {}  # broken behind the graph's back: validation refuses it
    with pytest.raises(GraphError):
        compiled.recompile(extended_graph)
    assert compiled.root is root and describe(root) == shape


def test_another_robot_rebuilds_everything(extended_graph):
    first = FakeRobot(initial=extended_graph.action("s1A").model.mean[0])
    compiled = CompiledTree(extended_graph, first, board=board("robots"))
    everything = compiled.built
    second = FakeRobot(initial=extended_graph.action("s1A").model.mean[0])
    compiled.recompile(extended_graph, robot=second)
    assert compiled.built == everything
    assert all(n.io.robot is second for n in compiled.root.iterate() if hasattr(n, "io"))


def test_sequential_ids_are_unique_uuids_and_scoped():
    import uuid

    with sequential_ids():
        made = [py_trees.behaviours.Success(name=f"n{k}") for k in range(1000)]
    assert all(isinstance(node.id, uuid.UUID) for node in made)
    assert len({node.id for node in made}) == 1000
    assert py_trees.behaviour.uuid is uuid  # restored after the block
    outside = py_trees.behaviours.Success(name="outside")
    assert outside.id.version == 4 and outside.id not in {node.id for node in made}


def test_compiled_trees_iterate_in_py_trees_order(loop_graph, merge_graph, extended_graph):
    from cip_bt.behaviours import post_order

    def recursive(node):  # Behaviour.iterate as py_trees writes it
        for child in node.children:
            yield from recursive(child)
        yield node

    for graph in (loop_graph, merge_graph, extended_graph):
        robot = FakeRobot(initial=graph.action(graph.outgoing("start")[0].name).model.mean[0])
        with TaskTree(graph, robot) as task:
            host = py_trees.composites.Sequence("host", memory=True, children=[task])
            assert list(host.iterate()) == list(recursive(host))
            assert list(task.iterate()) == post_order(task) == list(recursive(task))
            assert list(task.iterate(direct_descendants=True)) == [task.decorated, task]
            for node in task.iterate():
                assert list(node.iterate()) == list(recursive(node))


def test_a_monitoring_switch_rebuilds_only_that_guard(extended_graph):
    robot = FakeRobot(initial=extended_graph.action("s1A").model.mean[0])
    compiled = CompiledTree(extended_graph, robot, board=board("switch"))
    before = {node.name: node for node in compiled.root.iterate()}
    compiled.recompile(extended_graph, monitoring={"s2": False})
    after = {node.name: node for node in compiled.root.iterate()}
    assert {name for name in after if after[name] is not before[name]} == {"guard s2", "track s2"}
    assert after["guard s2"].monitoring is False and after["guard s1B"].monitoring is True
    fresh = compile_tree(extended_graph, robot, namespace="/switch", monitoring={"s2": False})
    assert describe(compiled.root) == describe(fresh)


def test_a_refused_monitoring_switch_keeps_the_previous_tree_running(extended_graph):
    compiled, root, robot = running(extended_graph, "refused-switch", 3)
    with pytest.raises(ValueError, match="unknown actions"):
        compiled.recompile(extended_graph, monitoring={"s9": False})
    assert compiled.root is root and root.status == Status.RUNNING and robot.holds == []
    root.stop(Status.INVALID)
    assert robot.holds == [3]
