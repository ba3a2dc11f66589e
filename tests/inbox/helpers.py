"""Questions asked by tasks of the synthetic grasp task on a FakeRobot, for the inbox's
tests: a run recorded by a QuestionKeeper up to its anomaly."""

from __future__ import annotations

from py_trees.common import Status

from cip_bt.graph import TaskGraph
from cip_bt.inbox import Inbox, QuestionKeeper
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot


def ask(inbox: Inbox, graph: TaskGraph, robot: FakeRobot, **context):
    """Run ``graph`` on ``robot`` until it ends; the question it asked (or None)."""
    tree = TaskTree(graph, robot)
    keeper = QuestionKeeper(inbox, tree, snapshot=lambda: {"tick": robot.t})
    keeper.begin()
    try:
        for _ in range(5000):
            tree.tick_once()
            keeper.after_tick(clock=robot.t / 50.0)
            if tree.status != Status.RUNNING:
                break
            robot.step()
    finally:
        tree.close()
    return keeper.finish(**context)


def pushed(model, offset: float = -30.0, start: int = 50) -> FakeRobot:
    """f_z ``offset`` from ``start`` on: a wrench anomaly (at 79 for the defaults)."""
    return FakeRobot(initial=model.mean[0]).deviate("fz", offset, start=start)
