"""Stopping on ``shutdown()``: what py_trees' ``BehaviourTree.shutdown`` does to a task.

``BehaviourTree.shutdown()`` calls ``shutdown()`` on every node, children first. A node
of a compiled task that is RUNNING then stops itself (INVALID): a tracker holds the
robot, and once its parents have stopped too the next run starts at step 0.
"""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from cip_bt.behaviours.walk import FlatIterate


class StopOnShutdown:
    """Mixin for py_trees behaviours: ``shutdown()`` stops the behaviour if RUNNING.

    Stopping goes through ``stop(INVALID)``, the same path as a preemption, so a
    tracker below holds the robot exactly once, whoever is stopped first. Below a
    :class:`~cip_bt.task_tree.TaskTree` (an ancestor whose ``stops_its_subtree`` is
    true) a behaviour leaves it to that task, whose own ``shutdown()`` py_trees calls
    after its children's and which stops the whole subtree in order with its ticks
    (:mod:`cip_bt.behaviours.line`).
    """

    status: Status
    parent: py_trees.behaviour.Behaviour | None

    def shutdown(self) -> None:
        """Stop (INVALID) if running; a tracker holds the robot as it stops."""
        if self.status == Status.RUNNING and not _below_a_task(self):
            self.stop(Status.INVALID)  # type: ignore[attr-defined]


def _below_a_task(node: StopOnShutdown) -> bool:
    parent = node.parent
    while parent is not None:
        if getattr(parent, "stops_its_subtree", False):
            return True
        parent = parent.parent
    return False


class ActionSequence(StopOnShutdown, FlatIterate, py_trees.composites.Sequence):
    """An action of a compiled task: ``Sequence(memory)[guard, what follows]``.

    A py_trees ``Sequence`` that also stops on ``shutdown()``, so that a compiled tree
    ticked without a :class:`~cip_bt.task_tree.TaskTree` restarts cleanly as well, and
    walks its subtree in one pass (:class:`~cip_bt.behaviours.walk.FlatIterate`).

    Args:
        name: the action's name.
        children: its guard and the subtree of the node it reaches.
    """

    def __init__(self, name: str, *, children: list[py_trees.behaviour.Behaviour]) -> None:
        super().__init__(name=name, memory=True, children=children)
