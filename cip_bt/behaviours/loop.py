"""Loops of a compiled task: a back edge restarts its loop, at most ``retries`` times.

A back edge of the task graph (an action with a retry limit, leading back to an earlier
node) compiles to its guarded action followed by a :class:`LoopBack` leaf; the node it
leads to compiles to a :class:`RetryLoop` around the subtree from that node on, which
encloses every back edge leading there (the graph's checks make sure). The compiler
never follows a back edge, so a tree is finite and a tick never recurses.

One pass of a loop: the subtree runs; when a back edge's action completes, its
``LoopBack`` fails, the subtree fails, and the loop, seeing that the failure was its
own back edge's, stops the subtree (every node INVALID) and returns RUNNING. The next
tick starts the subtree afresh, as py_trees' ``Retry`` does: every action at step 0,
every monitor reset, every decision state choosing again. Any other failure (an
anomaly, a fault, an inner loop's limit) passes through at once: only the back edge
asks for another try.

The limit counts per back edge and per run of the loop: when a back edge completes
once more after its ``retries`` retries, the loop holds the robot (where the back edge
ended), publishes a :class:`~cip_bt.records.RetryLimitRecord` and fails. Each retry is
a :class:`~cip_bt.records.RetryRecord` on the board.
"""

from __future__ import annotations

from collections.abc import Mapping

import py_trees
from py_trees.common import Status

from cip_bt.behaviours.board import TaskBoard
from cip_bt.behaviours.robot_io import RobotIO
from cip_bt.behaviours.stopping import StopOnShutdown
from cip_bt.behaviours.walk import FlatIterate
from cip_bt.records import RetryLimitRecord, RetryRecord
from cip_bt.robot import Robot


class LoopBack(py_trees.behaviour.Behaviour):
    """The end of a back edge: fails at once, which its :class:`RetryLoop` reads as
    "try again". It commands nothing; the robot rests where the back edge ended.

    Args:
        name: the behaviour's name (``back to <node>`` in compiled trees).
        loop: id of the node the back edge leads to (its loop's name).
        action: the back edge's name.
    """

    def __init__(self, name: str, *, loop: str, action: str) -> None:
        super().__init__(name=name)
        self.loop = loop
        self.action = action

    def update(self) -> Status:
        """Ask the loop for another try."""
        self.feedback_message = f"{self.action} done: back to {self.loop}"
        return Status.FAILURE


class RetryLoop(StopOnShutdown, FlatIterate, py_trees.decorators.Decorator):
    """Run the subtree from a node again each time one of its back edges comes round.

    See the module documentation for the life cycle. Stopping the loop (preemption,
    ``shutdown()``) stops the subtree, whose running tracker holds the robot.

    Args:
        name: the id of the node the loop restarts from.
        child: the subtree from that node on; it must hold a :class:`LoopBack` for each
            back edge in ``limits`` (ValueError otherwise).
        limits: the retry limit of each back edge leading to the node, by name.
        robot: what is held when a limit is reached.
        board: where retries and the limit are published.
    """

    def __init__(
        self,
        name: str,
        *,
        child: py_trees.behaviour.Behaviour,
        limits: Mapping[str, int],
        robot: Robot,
        board: TaskBoard,
    ) -> None:
        super().__init__(name=name, child=child)
        self.backs = [
            node
            for node in child.iterate()
            if isinstance(node, LoopBack) and node.loop == name and node.action in limits
        ]
        missing = sorted(set(limits) - {back.action for back in self.backs})
        if missing or not limits:
            raise ValueError(f"{name}: no LoopBack in the subtree for back edges {missing}")
        self.limits = {action: int(limit) for action, limit in limits.items()}
        self.counts = dict.fromkeys(self.limits, 0)
        self.io = RobotIO(robot, node=name, board=board)
        self.board = board
        self.limit: RetryLimitRecord | None = None

    def initialise(self) -> None:
        """A new run of the loop: no retries yet."""
        self.counts = dict.fromkeys(self.limits, 0)
        self.limit = None
        self.feedback_message = "first try"

    def update(self) -> Status:
        """Pass the subtree's status on, unless its own back edge failed it."""
        status = self.decorated.status
        if status != Status.FAILURE:
            return status
        back = next((b for b in self.backs if b.status == Status.FAILURE), None)
        if back is None:
            return Status.FAILURE  # an anomaly, a fault, an inner limit: no retry
        done, limit = self.counts[back.action], self.limits[back.action]
        if done < limit:
            self.counts[back.action] = done + 1
            self.board.record_retry(
                RetryRecord(loop=self.name, action=back.action, retry=done + 1, retries=limit)
            )
            self.decorated.stop(Status.INVALID)  # the next tick starts it afresh
            self.feedback_message = f"retry {done + 1} of {limit} after {back.action}"
            return Status.RUNNING
        problem = self.io.hold(-1, why=f"at the retry limit of {self.name}")
        self.limit = RetryLimitRecord(loop=self.name, action=back.action, retries=limit)
        self.board.publish_retry_limit(self.limit)
        self.feedback_message = self.limit.describe()
        if problem is not None:
            self.feedback_message += f"; {problem.reason}"
        return Status.FAILURE
