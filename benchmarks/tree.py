"""Tick cost of a compiled task against bare py_trees, and the cost of an edit.

Prints, measured side by side in one run, each figure beside its target:

* the mean cost of one tick of a compiled task (5 actions, 2 decision states, a fake
  robot) as a :class:`~cip_bt.task_tree.TaskTree` under a host
  ``py_trees.trees.BehaviourTree``, and of a bare py_trees tree of the same shape
  under the same host: a ``PassThrough`` where the task is, a ``PassThrough`` where
  each guard is, ``Sequence(memory)`` where each action is and ``Selector(memory)``
  where each decision state is, with leaves that only count steps. Both are ticked
  by ``BehaviourTree.tick()``; the ratio's target is at most 1.5x;
* an edit (an extension at the deepest action) plus the host's next tick, the
  recompile included, on a graph of 100 decision states (target: at most 5 ms) and
  of 1000;
* ``compile_tree`` (a fresh compile) of both graphs;
* the wall time of a tick when the robot declares ``call_deadline_s``, so that each
  robot call runs on a worker thread of the task's line, beside the same without.

The tick is also measured without a host, by ``tick_once()`` on both roots, to show the
behaviours' own cost apart from the host's walk of the tree. Times are CPU time of this
thread (``time.thread_time``), so that other processes on a shared machine do not count.

Run: ``python benchmarks/tree.py``
"""

from __future__ import annotations

import statistics
import time

import py_trees
from py_trees.common import Status

from cip_bt.compiler import compile_tree
from cip_bt.graph import TaskGraph
from cip_bt.learning import ActionModel
from cip_bt.learning.synthetic import demonstration_and_repetition, grasp_and_lift
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot


class CountSteps(py_trees.behaviour.Behaviour):
    """A trivial leaf: RUNNING for ``n`` ticks, then SUCCESS."""

    def __init__(self, name: str, n: int) -> None:
        super().__init__(name=name)
        self.n = n
        self.k = 0

    def initialise(self) -> None:
        self.k = 0

    def update(self) -> Status:
        self.k += 1
        return Status.SUCCESS if self.k >= self.n else Status.RUNNING


def five_action_graph() -> TaskGraph:
    model = ActionModel.fit(list(demonstration_and_repetition(grasp_and_lift)))
    graph = TaskGraph.from_action(model, task_name="bench")
    graph.split("s1", 100, modality="gripper")
    graph.add_action("ds1", model.split(150)[1])
    graph.split("s1B", 80, modality="wrench")
    graph.add_action("ds2", model.split(200)[1])
    assert len(graph.actions) == 5 and len(graph.decisions) == 2
    return graph


def bare_tree(graph: TaskGraph) -> py_trees.behaviour.Behaviour:
    """The compiled tree's shape, and its decorators, with trivial leaves."""

    def node(node_id: str):
        kind = graph.nodes[node_id].kind
        leaving = graph.outgoing(node_id)
        if kind == "end":
            return py_trees.behaviours.Success(name=node_id)
        if kind == "decision":
            children = [action(a) for a in leaving]
            return py_trees.composites.Selector(name=node_id, memory=True, children=children)
        return action(leaving[0])

    def action(a):
        guard = py_trees.decorators.PassThrough(
            name=f"guard {a.name}", child=CountSteps(a.name, a.n_steps)
        )
        return py_trees.composites.Sequence(
            name=a.name, memory=True, children=[guard, node(a.target)]
        )

    return py_trees.decorators.PassThrough(name=graph.name, child=node(graph.start.id))


class DeadlineRobot(FakeRobot):
    """The fake robot with a deadline per call: each call runs on the line's worker."""

    call_deadline_s = 1.0


def run_ticks(
    root: py_trees.behaviour.Behaviour, step, *, host: bool, clock=time.thread_time
) -> tuple[float, int]:
    """Seconds and ticks of one run, ticked by a host ``BehaviourTree`` or by
    ``tick_once`` on the root."""
    tick = py_trees.trees.BehaviourTree(root).tick if host else root.tick_once
    ticks = 0
    start = clock()
    while True:
        tick()
        step()
        ticks += 1
        if root.status != Status.RUNNING:
            break
    return clock() - start, ticks


def deadline_cost(graph: TaskGraph, repeats: int = 5) -> tuple[float, float]:
    """Median wall seconds per tick under a host, without and with a deadline per call
    (a worker thread's time is no CPU time of this thread: wall time, interleaved)."""
    first = graph.action(graph.outgoing("start")[0].name).model
    costs: dict[type, list[float]] = {FakeRobot: [], DeadlineRobot: []}
    for _ in range(repeats):
        for kind, times in costs.items():
            robot = kind(initial=first.mean[0])
            with TaskTree(graph, robot) as task:
                seconds, ticks = run_ticks(task, robot.step, host=True, clock=time.perf_counter)
            times.append(seconds / ticks)
    return statistics.median(costs[FakeRobot]), statistics.median(costs[DeadlineRobot])


def tick_costs(graph: TaskGraph, *, host: bool, repeats: int = 9) -> tuple[float, float]:
    """Median seconds per tick: the compiled task, the bare tree (interleaved)."""
    first = graph.action(graph.outgoing("start")[0].name).model
    compiled, bare = [], []
    for _ in range(repeats):
        robot = FakeRobot(initial=first.mean[0])
        task = TaskTree(graph, robot, namespace="/bench")
        seconds, ticks = run_ticks(task, robot.step, host=host)
        assert task.status == Status.SUCCESS
        task.close()
        compiled.append(seconds / ticks)
        seconds, ticks_bare = run_ticks(bare_tree(graph), int, host=host)
        assert ticks_bare == ticks, (ticks_bare, ticks)
        bare.append(seconds / ticks)
    return statistics.median(compiled), statistics.median(bare)


def decision_chain(decisions: int) -> tuple[TaskGraph, ActionModel]:
    """A graph of ``decisions`` decision states, and the model its branches use.

    A long action split into a chain of up to 100 decision states, each with a short
    branch; past 100, the branches are split in turn (up to 9 times each).
    """
    model = ActionModel.fit(list(demonstration_and_repetition(grasp_and_lift)))
    long = ActionModel.fit(
        [grasp_and_lift(seed=1, time_scale=2.0), grasp_and_lift(seed=2, time_scale=2.1)]
    )
    graph = TaskGraph.from_action(long, task_name="wide")
    branch = model.split(250)[1]
    tail, branches = "s1", []
    for _ in range(min(decisions, 100)):
        decision = graph.split(tail, 5, modality="pose")
        branches.append(graph.add_action(decision, branch))
        tail = f"{tail}B"
    more = decisions - len(graph.decisions)
    for k in range(more):
        name = branches[k % len(branches)] + "B" * (k // len(branches))
        graph.split(name, 5, modality="pose")
        graph.add_action(f"ds{len(graph.decisions)}", branch)
    assert len(graph.decisions) == decisions
    return graph, branch


def compile_time(graph: TaskGraph, repeats: int) -> float:
    robot = FakeRobot(initial=graph.action("s1A").model.mean[0])
    times = []
    for _ in range(repeats):
        start = time.thread_time()
        compile_tree(graph, robot, namespace="/bench_compile")
        times.append(time.thread_time() - start)
    return statistics.median(times)


def depth(action) -> int:
    """How deep an action of :func:`decision_chain` lies: its name's length."""
    return len(action.name)


def edit_and_tick(graph: TaskGraph, branch: ActionModel, repeats: int) -> float:
    """Median seconds of an extension at the deepest action plus the host's next tick."""
    robot = FakeRobot(initial=graph.action("s1A").model.mean[0])
    task = TaskTree(graph, robot, namespace="/bench_edit")
    host = py_trees.trees.BehaviourTree(task)
    host.tick()
    times = []
    for _ in range(repeats):
        task.stop(Status.INVALID)  # an anomaly stopped the task; the user teaches
        deepest = max((a for a in graph.actions.values() if a.n_steps > 2), key=depth).name
        anomaly = {"action": deepest, "t_thresh": 1, "modality": "wrench"}
        start = time.thread_time()
        graph.extend(deepest, anomaly, branch, alpha=0.01)
        host.tick()
        times.append(time.thread_time() - start)
        assert task.status == Status.RUNNING and task.compiled_revision == graph.revision
    task.close()
    return statistics.median(times)


def main() -> None:
    graph = five_action_graph()
    compiled, bare = tick_costs(graph, host=True)
    alone, bare_alone = tick_costs(graph, host=False)
    print("tick, 5 actions and 2 decision states, CPU time (median of 9 runs each):")
    print("  under a host BehaviourTree (its tick() walks the whole tree after ticking):")
    print(f"    compiled task (TaskTree, fake robot): {compiled * 1e6:8.1f} us/tick")
    print(f"    bare py_trees tree, same shape:       {bare * 1e6:8.1f} us/tick")
    print(f"    ratio:                                {compiled / bare:8.2f}x  (target <= 1.5x)")
    print("  ticked by tick_once() on the root, no host (the behaviours' own cost):")
    print(f"    compiled task (TaskTree, fake robot): {alone * 1e6:8.1f} us/tick")
    print(f"    bare py_trees tree, same shape:       {bare_alone * 1e6:8.1f} us/tick")
    print(f"    ratio:                                {alone / bare_alone:8.2f}x  (no target)")
    direct, worker = deadline_cost(graph)
    print("  a robot with call_deadline_s (each call on a worker thread), wall time:")
    print(f"    calls on the ticking thread:          {direct * 1e6:8.1f} us/tick")
    print(f"    calls on the worker, with a deadline: {worker * 1e6:8.1f} us/tick  (no target)")
    for decisions, repeats in ((100, 15), (1000, 5)):
        big, branch = decision_chain(decisions)
        nodes = len(big.actions)
        direct = compile_time(big, repeats)
        edit = edit_and_tick(big, branch, repeats)
        target = "(target <= 5 ms)" if decisions == 100 else "(no target)"
        print(f"{decisions} decision states, {nodes} actions, CPU time (median of {repeats}):")
        print(f"  compile_tree, a fresh compile:        {direct * 1e3:8.2f} ms  (no target)")
        print(f"  an edit plus the host's next tick:    {edit * 1e3:8.2f} ms  {target}")


if __name__ == "__main__":
    main()
