"""``TaskTree``: a learned task as one behaviour of a host application's tree."""

from __future__ import annotations

import weakref
from typing import Any

import py_trees
from py_trees.common import Status

from cip_bt.behaviours import (
    BoardRecords,
    FlatIterate,
    StopOnShutdown,
    TaskBoard,
    unique_namespace,
)
from cip_bt.compiler import CompiledTree
from cip_bt.graph import TaskGraph
from cip_bt.policies import TaskPolicies
from cip_bt.robot import Robot


class TaskTree(BoardRecords, StopOnShutdown, FlatIterate, py_trees.decorators.Decorator):
    """Owns the tree compiled from a task graph and keeps it in step with the graph.

    Put it anywhere in a host tree. Its child is the compiled task; whenever the graph's
    :attr:`~cip_bt.graph.TaskGraph.revision` changes, a recompiled child is swapped in
    at the start of the next run (never in the middle of one: an edit made while the
    task is RUNNING waits until it finishes). The host tree itself is never rebuilt.

    Every way a running task stops holds the robot exactly once and leaves the task
    INVALID, so the next tick starts it at step 0: a preemption (``stop(INVALID)``
    while RUNNING, e.g. a higher-priority branch), ``BehaviourTree.shutdown()`` and
    :meth:`close`. ``BehaviourTree.interrupt()`` does not stop the task (see
    "Stopping a task" in docs/embedding.md).

    The records live on the blackboard under :attr:`namespace`, written by a client
    named ``cip_bt/<name>``. ``shutdown()`` and :meth:`close` (also ``with TaskTree(...)
    as task:``) release the keys and the client; the last records stay readable here,
    and the next run registers them again. A task that is garbage-collected without
    being closed releases them then.

    The tree is compiled in the constructor rather than in ``setup()`` so that an
    invalid graph is reported where the task is created; compiling is cheap, and a
    recompile builds only what the edits changed (:attr:`compiled`, a
    :class:`~cip_bt.compiler.CompiledTree`).

    Args:
        graph: the task graph (the single source of truth).
        robot: what the behaviours command and measure.
        namespace: blackboard namespace of this task's records; a fresh
            ``/cip_bt/task<k>`` by default, so two tasks never share keys.
        name: the behaviour's name; the graph's name by default.
        monitoring: False runs every action without anomaly detection (as when a user,
            not the robot, decides where decision states go).
        policies: what the robot does at an anomaly while its question waits
            (:class:`~cip_bt.policies.TaskPolicies`: hold, retreat, reject and
            continue); None holds where it stopped. The task's :attr:`policy` says
            what a policy did.

    Attributes:
        compiled: the :class:`~cip_bt.compiler.CompiledTree` whose root is the child.
    """

    def __init__(
        self,
        graph: TaskGraph,
        robot: Robot,
        *,
        namespace: str | None = None,
        name: str | None = None,
        monitoring: bool = True,
        policies: TaskPolicies | None = None,
    ) -> None:
        self.graph = graph
        self.robot = robot
        self.monitoring = bool(monitoring)
        self.policies = policies
        name = name or graph.name
        self.board = TaskBoard(namespace or unique_namespace(), name=f"cip_bt/{name}")
        # Cleanup if it is dropped unclosed; holds the board, never the task.
        self._release = weakref.finalize(self, self.board.close)
        self.compiled = CompiledTree(
            graph, robot, board=self.board, monitoring=self.monitoring, policies=policies
        )
        super().__init__(name=name, child=self.compiled.root)
        self.compiled_revision = graph.revision
        self._tip: py_trees.behaviour.Behaviour | None = None
        self._tip_message = ""
        self._tip_text = ""

    def recompile(self) -> None:
        """Compile the graph now and replace the child (not while RUNNING).

        Only what the edits changed is built; the rest of the previous tree is kept
        (see :class:`~cip_bt.compiler.CompiledTree`). A child that is not INVALID is
        stopped first, so a running tracker holds the robot.
        """
        if self.status == Status.RUNNING:
            raise RuntimeError(f"{self.name}: cannot recompile while the task is running")
        old = self.decorated
        root = self.compiled.recompile(self.graph, robot=self.robot, monitoring=self.monitoring)
        old.parent = None
        self.children[0] = root
        self.decorated = root
        root.parent = self
        self.compiled_revision = self.graph.revision

    def setup(self, **kwargs: Any) -> None:
        """Register the task's blackboard keys (again, after a shutdown)."""
        self.board.open()

    def shutdown(self) -> None:
        """Stop the task if it runs (the robot is held once), then release its keys."""
        super().shutdown()
        self.board.close()

    def close(self) -> None:
        """Stop the task if it runs and release its blackboard keys and client."""
        self.shutdown()

    def __enter__(self) -> TaskTree:
        """The task itself; leaving the block closes it."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the task, whatever ended the block."""
        self.close()

    def initialise(self) -> None:
        """Start a run: swap in a recompiled tree if the graph changed, clear the records.

        py_trees' ``Decorator.tick`` calls ``initialise()`` when a run starts and only
        then ticks ``self.decorated``, so the tree swapped in here is the one ticked.
        """
        if self.graph.revision != self.compiled_revision:
            self.recompile()
        self.board.reset()
        self.feedback_message = f"revision {self.compiled_revision}"

    def update(self) -> Status:
        """Reflect the task's status; the feedback names the reason of a failure."""
        status = self.decorated.status
        if status == Status.FAILURE:
            reasons = []
            if self.anomaly is not None:
                reasons.append(self.anomaly.describe())
            if self.fault is not None:
                reasons.append(f"fault in {self.fault.node}: {self.fault.reason}")
            if self.retry_limit is not None:
                reasons.append(self.retry_limit.describe())
            if self.policy is not None:
                reasons.append(self.policy.describe())
            if reasons:
                self.feedback_message = "; ".join(reasons)
        elif status == Status.SUCCESS:
            chosen = ", ".join(f"{d.decision}->{d.chosen}" for d in self.board.trace)
            self.feedback_message = f"done ({chosen})" if chosen else "done"
        else:
            self._follow_tip = True  # formatted when read, or when the task stops
        return status

    @property
    def feedback_message(self) -> str:
        """What the task is doing: while RUNNING ``<tip>: <its feedback>`` (the running
        tracker, say), else the reason it ended or the revision it started with."""
        if self._follow_tip:
            return self._running_message()
        return self._feedback

    @feedback_message.setter
    def feedback_message(self, text: str) -> None:
        self._follow_tip = False
        self._feedback = text

    def terminate(self, new_status: Status) -> None:
        """Keep the running message as it was at the last tick (the tip is still there)."""
        if self._follow_tip:
            self.feedback_message = self._running_message()

    def _running_message(self) -> str:
        """``<tip>: <its feedback>``, formatted again only when either changed (a tick
        mostly finds the same tracker with the same message)."""
        tip = self.decorated.tip()
        if tip is None:
            return ""
        message = tip.feedback_message
        if tip is not self._tip or message is not self._tip_message:
            self._tip, self._tip_message = tip, message
            self._tip_text = f"{tip.name}: {message}"
        return self._tip_text
