"""One task, ticked in py_trees and in BehaviorTree.CPP with the same robot inputs.

``python -m cip_bt.btcpp.compare`` runs the shipped box-sorting graph on a
:class:`~cip_bt.testing.FakeRobot` for each of :data:`BOX_CONDITIONS` in each of
:data:`RUNS` and prints status, ticks, decisions, anomaly and the ticks at which the
robot was held.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from cip_bt.behaviours import TaskBoard, unique_namespace
from cip_bt.graph import TaskGraph
from cip_bt.robot import Robot
from cip_bt.state import DIMENSION_NAMES
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot, tick_until_done

BOX_CONDITIONS = ("wide-light", "wide-heavy", "small-light", "small-heavy", "wide-collision")
"""Box-sorting conditions a :func:`box_robot` scripts."""
HEAVIER = 4.9
"""How much more a heavy box pulls down while held [N] (0.5 kg)."""
COLLISION = (-20.0, 250)
"""A collision pressing down [N] from this tick on."""
MAX_TICKS = 5000


@dataclass(frozen=True)
class Outcome:
    """What one run did, in terms both tree libraries share.

    Attributes:
        status: "SUCCESS", "FAILURE" or "RUNNING" (``max_ticks`` ran out).
        ticks: ticks until the task ended.
        path: the chosen branches.
        anomaly: (action, t_thresh, t_anomaly, modality) of the anomaly, or None.
        fault: the fault's reason, or None.
        holds: the robot's step at each ``hold()``.
    """

    status: str
    ticks: int
    path: tuple[str, ...]
    anomaly: tuple[str, int, int, str] | None
    fault: str | None
    holds: tuple[int, ...]

    def row(self) -> str:
        """One table row."""
        anomaly = "-" if self.anomaly is None else "{} {}..{} {}".format(*self.anomaly)
        path = ",".join(self.path) or "-"
        holds = ",".join(map(str, self.holds)) or "-"
        return f"{self.status:8s} {self.ticks:5d}  {path:6s} {anomaly:22s} {holds}"


def run_py_trees(graph: TaskGraph, robot: Robot, *, step: Callable[[], None]) -> Outcome:
    """Tick a :class:`~cip_bt.task_tree.TaskTree` until it ends."""
    task = TaskTree(graph, robot)
    result = tick_until_done(task, step=step, max_ticks=MAX_TICKS)
    return _outcome(result.status.name, result.ticks, task, robot)


def run_btcpp(graph: TaskGraph, robot: Robot, *, step: Callable[[], None]) -> Outcome:
    """Tick the exported XML in a BehaviorTree.CPP tree until it ends."""
    import behaviortreepy as bt

    from cip_bt.btcpp import register, to_xml

    factory = bt.BehaviorTreeFactory()
    nodes = register(factory, graph, robot)
    tree = factory.create_tree_from_text(to_xml(graph))
    status, ticks = bt.NodeStatus.RUNNING, 0
    while status == bt.NodeStatus.RUNNING and ticks < MAX_TICKS:
        status = tree.tick_once()
        ticks += 1
        step()
    return _outcome(status.name, ticks, nodes, robot)


def run_from_xml(graph: TaskGraph, robot: Robot, *, step: Callable[[], None]) -> Outcome:
    """Tick the py_trees tree that :func:`~cip_bt.btcpp.from_xml` builds from the XML."""
    from cip_bt.btcpp import from_xml, to_xml

    board = TaskBoard(unique_namespace("cip_bt_xml"))
    root = from_xml(to_xml(graph), graph, robot, board=board)
    result = tick_until_done(root, step=step, max_ticks=MAX_TICKS)
    return _outcome(result.status.name, result.ticks, board, robot)


def box_robot(graph: TaskGraph, condition: str) -> FakeRobot:
    """A fake robot for a box-sorting condition, for the shipped box-sorting graph.

    It follows the commands (a wide, light box, as demonstrated), except: a small box
    stops the fingers at the small branch's grasp width from the grasp command (the
    head's h turning positive) until that branch releases; a heavy box pulls
    :data:`HEAVIER` N more while held; a collision presses with :data:`COLLISION`.
    """
    if condition not in BOX_CONDITIONS:
        raise ValueError(f"condition must be one of {BOX_CONDITIONS}, got {condition!r}")
    head = graph.outgoing(graph.start.id)[0]
    branches = graph.outgoing(head.target)
    g, h = DIMENSION_NAMES.index("g"), DIMENSION_NAMES.index("h")
    # the small branch starts with the narrowest grip
    small = min(branches, key=lambda a: a.model.mean[0, g])
    wide = max(branches, key=lambda a: a.model.mean[0, g])
    branch = small if condition.startswith("small") else wide
    grasp = int(np.argmax(head.model.mean[:, h] > 0))
    width = float(branch.model.mean[0, g])
    release = head.n_steps - 1 + int(np.argmax(branch.model.mean[:, g] > width + 0.005))
    robot = FakeRobot(initial=head.model.mean[0])
    if branch is small:
        robot.override("g", width, start=grasp, stop=release)
    if condition.endswith("heavy"):
        robot.deviate("fz", -HEAVIER, start=grasp, stop=release)
    if condition.endswith("collision"):
        robot.deviate("fz", COLLISION[0], start=COLLISION[1])
    return robot


RUNS = {"py_trees": run_py_trees, "BT.CPP": run_btcpp, "from_xml": run_from_xml}
"""The ways to run a task: compiled for py_trees, in BT.CPP, and from the XML in py_trees."""


def compare(graph: TaskGraph, condition: str) -> dict[str, Outcome]:
    """The outcome of one box-sorting condition in each of :data:`RUNS`."""
    outcomes = {}
    for label, run in RUNS.items():
        robot = box_robot(graph, condition)
        outcomes[label] = run(graph, robot, step=robot.step)
    return outcomes


def main(argv: Sequence[str] | None = None) -> int:
    """Print the comparison for every box-sorting condition; 1 if any pair differs."""
    from cip_bt.data import shipped_tree

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("graph", nargs="?", default=str(shipped_tree("box-sorting")))
    graph = TaskGraph.load(parser.parse_args(argv).graph)
    print(f"{'condition':15s} {'tree':8s} status   ticks  path   {'anomaly':22s} holds")
    differ = 0
    for condition in BOX_CONDITIONS:
        outcomes = compare(graph, condition)
        differ += len(set(outcomes.values())) > 1
        for label, outcome in outcomes.items():
            print(f"{condition:15s} {label:8s} {outcome.row()}")
    print("identical" if not differ else f"{differ} condition(s) differ")
    return 1 if differ else 0


def _outcome(status: str, ticks: int, task, robot: Robot) -> Outcome:
    anomaly = task.anomaly
    return Outcome(
        status=status,
        ticks=ticks,
        path=tuple(d.chosen for d in task.trace),
        anomaly=None
        if anomaly is None
        else (anomaly.action, anomaly.t_thresh, anomaly.t_anomaly, anomaly.modality),
        fault=None if task.fault is None else task.fault.reason,
        holds=tuple(getattr(robot, "holds", ())),
    )


if __name__ == "__main__":
    raise SystemExit(main())
