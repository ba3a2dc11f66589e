"""StopOnShutdown: ``shutdown()`` stops a RUNNING behaviour through ``stop(INVALID)``
exactly once, leaves one that is not running as it is, and the next tick starts afresh."""

from __future__ import annotations

import py_trees
from py_trees.common import Status
from status_table import N, R, S

from cip_bt.behaviours import ActionSequence, StopOnShutdown


class Counted(StopOnShutdown, py_trees.behaviour.Behaviour):
    """RUNNING for ``ticks`` ticks, then SUCCESS; counts its starts and stops."""

    def __init__(self, name: str = "counted", *, ticks: int = 100) -> None:
        super().__init__(name=name)
        self.ticks = ticks
        self.started = 0
        self.stopped: list[Status] = []
        self._count = 0

    def initialise(self) -> None:
        self.started += 1
        self._count = 0

    def update(self) -> Status:
        self._count += 1
        return Status.SUCCESS if self._count >= self.ticks else Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        self.stopped.append(new_status)


def test_shutdown_while_running_stops_it_once_and_it_restarts():
    node = Counted()
    node.tick_once()
    assert (node.status, node.started, node.stopped) == (R, 1, [])
    node.shutdown()
    assert (node.status, node.stopped) == (N, [N])
    node.shutdown()
    assert node.stopped == [N]  # no second stop
    node.tick_once()
    assert (node.status, node.started) == (R, 2)


def test_shutdown_leaves_what_is_not_running_alone():
    node = Counted()
    node.shutdown()
    assert (node.status, node.stopped) == (N, [])
    done = Counted(ticks=1)
    done.tick_once()
    assert (done.status, done.stopped) == (S, [S])
    done.shutdown()
    assert (done.status, done.stopped) == (S, [S])


def test_a_tree_shutdown_stops_parent_and_child_once_each_children_first():
    child = Counted("child")
    parent = ActionSequence("parent", children=[child, Counted("next")])
    tree = py_trees.trees.BehaviourTree(parent)
    tree.tick()
    assert (parent.status, child.status) == (R, R)
    tree.shutdown()
    assert (parent.status, child.status) == (N, N)
    assert child.stopped == [N] and parent.children[1].stopped == []
    tree.tick()
    assert (parent.status, child.status, child.started) == (R, R, 2)
