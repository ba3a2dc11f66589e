"""Embed a learned cip_bt task in a host application's own py_trees tree.

The host waits for a part, runs the task, then reports what the task decided. The task
is a saved graph (``--graph DIR``); without one, a synthetic two-branch grasp task is
taught, saved and loaded again. A fake robot stands in for the real one, so this runs
anywhere:

    python examples/embed_in_host_tree.py
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import py_trees
from py_trees.common import Status

from cip_bt.graph import TaskGraph
from cip_bt.task_tree import TaskTree
from cip_bt.testing import grasp_robot, grasp_task, tick_until_done


class WaitForPart(py_trees.behaviour.Behaviour):
    """The host's own behaviour: RUNNING for a few ticks, then the part is there."""

    def __init__(self, name: str = "wait for part", *, ticks: int = 3) -> None:
        super().__init__(name=name)
        self.ticks = ticks
        self._left = ticks

    def initialise(self) -> None:
        self._left = self.ticks

    def update(self) -> Status:
        self._left -= 1
        return Status.SUCCESS if self._left <= 0 else Status.RUNNING


class Report(py_trees.behaviour.Behaviour):
    """The host's own behaviour: read what the task did and keep it."""

    def __init__(self, task: TaskTree, name: str = "report") -> None:
        super().__init__(name=name)
        self.task = task
        self.lines: list[str] = []

    def update(self) -> Status:
        chosen = ", ".join(f"{d.decision} -> {d.chosen}" for d in self.task.trace) or "none"
        self.lines.append(f"task {self.task.name} done; decisions: {chosen}")
        return Status.SUCCESS


def load_or_teach(folder: Path | None) -> TaskGraph:
    """The saved graph in ``folder``, or a freshly taught synthetic one saved and reloaded."""
    if folder is not None:
        return TaskGraph.load(folder)
    with tempfile.TemporaryDirectory() as tmp:
        grasp_task(seed=0).graph.save(tmp)
        return TaskGraph.load(tmp)


def run(graph: TaskGraph, condition: str) -> tuple[Status, int, list[str]]:
    """Run the host tree once on ``condition``; return status, ticks and the report."""
    robot = grasp_robot(graph.action(graph.outgoing(graph.start.id)[0].name).model, condition)
    task = TaskTree(graph, robot, namespace="/host/sorting")
    report = Report(task)
    host = py_trees.composites.Sequence("host", memory=True, children=[WaitForPart(), task, report])
    result = tick_until_done(py_trees.trees.BehaviourTree(host), step=robot.step)
    return result.status, result.ticks, report.lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", type=Path, default=None, help="a saved graph folder")
    args = parser.parse_args(argv)
    graph = load_or_teach(args.graph)
    print(graph.summary())
    for condition in ("wide", "small"):
        status, ticks, lines = run(graph, condition)
        print(f"{condition}: host {status.name} after {ticks} ticks; " + " ".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
