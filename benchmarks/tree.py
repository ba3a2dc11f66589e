"""Tick cost of a compiled task tree against a bare py_trees tree, and recompile time.

Prints, measured side by side in one run:

* the mean cost of one tick of a compiled tree (fake robot; 5 actions, 2 decision
  states) and of a bare py_trees tree of the same shape whose leaves only count
  steps, and their ratio (target: at most 2x);
* the time to compile a graph with 100 decision states (target: at most 20 ms,
  one 50 Hz period), with ``compile_tree`` and with ``TaskTree.recompile``.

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


class FirstChild(py_trees.composites.Selector):
    """A trivial decision: always the first child (same tick path as a DecisionSelector)."""

    def __init__(self, name: str, children) -> None:
        super().__init__(name=name, memory=True, children=children)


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
    """The same shape as the compiled tree, with trivial leaves."""

    def node(node_id: str):
        kind = graph.nodes[node_id].kind
        leaving = graph.outgoing(node_id)
        if kind == "end":
            return py_trees.behaviours.Success(name=node_id)
        if kind == "decision":
            return FirstChild(node_id, [action(a) for a in leaving])
        return action(leaving[0])

    def action(a):
        guard = py_trees.decorators.PassThrough(
            name=f"guard {a.name}", child=CountSteps(a.name, a.n_steps)
        )
        return py_trees.composites.Sequence(
            name=a.name, memory=True, children=[guard, node(a.target)]
        )

    return node(graph.start.id)


def run_ticks(root, step) -> tuple[float, int]:
    ticks = 0
    start = time.perf_counter()
    while True:
        root.tick_once()
        step()
        ticks += 1
        if root.status != Status.RUNNING:
            break
    return time.perf_counter() - start, ticks


def robot_calls(model: ActionModel, n: int = 20_000) -> float:
    """Seconds one measure() and one command() of the fake robot take: its part of a tick."""
    robot = FakeRobot(initial=model.mean[0])
    target = model.mean[1]
    start = time.perf_counter()
    for _ in range(n):
        robot.measure()
        robot.command(target)
    return (time.perf_counter() - start) / n


def tick_costs(graph: TaskGraph, repeats: int = 7) -> tuple[float, float, float]:
    first = graph.action(graph.outgoing("start")[0].name).model
    compiled, bare, robot_share = [], [], []
    for _ in range(repeats):
        robot = FakeRobot(initial=first.mean[0])
        root = compile_tree(graph, robot, namespace="/bench")
        seconds, ticks = run_ticks(root, robot.step)
        assert root.status == Status.SUCCESS
        compiled.append(seconds / ticks)
        plain = bare_tree(graph)
        seconds, ticks_bare = run_ticks(plain, lambda: None)
        assert ticks_bare == ticks, (ticks_bare, ticks)
        bare.append(seconds / ticks)
        robot_share.append(robot_calls(first))
    return statistics.median(compiled), statistics.median(bare), statistics.median(robot_share)


def hundred_decision_graph() -> TaskGraph:
    model = ActionModel.fit(list(demonstration_and_repetition(grasp_and_lift)))
    long = ActionModel.fit(
        [grasp_and_lift(seed=1, time_scale=2.0), grasp_and_lift(seed=2, time_scale=2.1)]
    )
    graph = TaskGraph.from_action(long, task_name="wide")
    tail = "s1"
    branch = model.split(250)[1]
    for _ in range(100):
        decision = graph.split(tail, 5, modality="pose")
        graph.add_action(decision, branch)
        tail = f"{tail}B"
    assert len(graph.decisions) == 100
    return graph


def compile_times(graph: TaskGraph, repeats: int = 15) -> tuple[float, float]:
    robot = FakeRobot(initial=graph.action("s1A").model.mean[0])
    direct = []
    for _ in range(repeats):
        start = time.perf_counter()
        compile_tree(graph, robot, namespace="/bench100")
        direct.append(time.perf_counter() - start)
    task = TaskTree(graph, robot)
    swaps = []
    for _ in range(repeats):
        start = time.perf_counter()
        task.recompile()
        swaps.append(time.perf_counter() - start)
    return statistics.median(direct), statistics.median(swaps)


def main() -> None:
    graph = five_action_graph()
    compiled, bare, robot = tick_costs(graph)
    print("tick cost, 5 actions and 2 decision states (median of 7 runs):")
    print(f"  compiled cip_bt tree (fake robot): {compiled * 1e6:8.1f} us/tick")
    print(f"  bare py_trees tree, same shape:    {bare * 1e6:8.1f} us/tick")
    print(f"  ratio:                             {compiled / bare:8.2f}x  (target <= 2x)")
    print(f"  of the compiled tick, the fake robot's own calls: {robot * 1e6:.1f} us; "
          f"without them the ratio is {(compiled - robot) / bare:.2f}x")
    big = hundred_decision_graph()
    direct, swap = compile_times(big)
    nodes = len(big.actions)
    print(f"recompile, 100 decision states and {nodes} actions (median of 15):")
    print(f"  compile_tree:        {direct * 1e3:6.2f} ms  (target <= 20 ms)")
    print(f"  TaskTree.recompile:  {swap * 1e3:6.2f} ms")


if __name__ == "__main__":
    main()
