"""``TaskTree``: a learned task as one behaviour of a host application's tree."""

from __future__ import annotations

import gc
import threading
import weakref
from collections.abc import Iterator
from typing import Any

import py_trees
from py_trees.common import Status

from cip_bt.behaviours import (
    BoardRecords,
    FlatIterate,
    RobotIO,
    StopOnShutdown,
    TaskBoard,
    post_order,
    unique_namespace,
)
from cip_bt.behaviours.line import RobotLine
from cip_bt.compiler import CompiledTree
from cip_bt.errors import NamespaceError
from cip_bt.graph import TaskGraph
from cip_bt.robot import Robot

# The namespaces of open tasks: a second task under one would read and overwrite the
# first's records. Weak: a task dropped unclosed lets go when it is collected. An RLock,
# so that close() from a signal handler never waits for its own thread.
_OPEN: dict[str, weakref.ref] = {}
_OPEN_LOCK = threading.RLock()


class TaskTree(BoardRecords, StopOnShutdown, FlatIterate, py_trees.decorators.Decorator):
    """Owns the tree compiled from a task graph and keeps it in step with the graph.

    Put it anywhere in a host tree. Its child is the compiled task; whenever the graph's
    :attr:`~cip_bt.graph.TaskGraph.revision` changes, a recompiled child is swapped in
    at the start of the next run (never in the middle of one: an edit made while the
    task is RUNNING waits until it finishes). The host tree itself is never rebuilt.

    Every way a running task stops holds the robot and leaves the task INVALID, so the
    next tick starts it at step 0: a preemption (``stop(INVALID)`` while RUNNING, e.g. a
    higher-priority branch), ``BehaviourTree.shutdown()``, :meth:`shutdown`,
    :meth:`close` and :meth:`interrupt` (``BehaviourTree.interrupt()`` stops nothing:
    see "Stopping a task" in docs/embedding.md).

    **Stopping is atomic with respect to ticking.** :meth:`close`, :meth:`shutdown` and
    :meth:`interrupt` may be called from any thread or from a signal handler: when they
    return, no robot call of the stopped run is made any more and the task is not
    RUNNING. Each tick is marked on the task's :class:`~cip_bt.behaviours.line.RobotLine`;
    a stop from another thread refuses the tick's further robot calls and waits for it
    to end; a stop from a signal handler in the middle of a tick holds the robot at
    once, and the tick, when it resumes, holds again after the call it was in and ends
    with the task INVALID (see :mod:`cip_bt.behaviours.line`). This is why :meth:`tick`
    is overridden: it marks the tick on the line, and otherwise is py_trees' own. A
    tick that begins after a stop begins a new run: a host that stops on a signal also
    stops ticking.

    The records live on the blackboard under :attr:`namespace`, written by a client
    named ``cip_bt/<name>``. ``shutdown()`` and :meth:`close` (also ``with TaskTree(...)
    as task:``) release the keys and the client; the last records stay readable here,
    and the next run registers them again. A task that is garbage-collected without
    being closed releases them then. A namespace belongs to one open task: a second
    task given it raises :class:`~cip_bt.errors.NamespaceError` until the first is
    closed (:meth:`close` releases it; ``shutdown()`` does not), and so does the next
    run of a closed task whose namespace another task took meanwhile.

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

    Attributes:
        compiled: the :class:`~cip_bt.compiler.CompiledTree` whose root is the child.

    Raises:
        NamespaceError: ``namespace`` is held by another open task.
        GraphError: the graph does not compile.
    """

    stops_its_subtree = True
    """Its behaviours leave stopping at ``BehaviourTree.shutdown()`` to it, under its line."""

    def __init__(
        self,
        graph: TaskGraph,
        robot: Robot,
        *,
        namespace: str | None = None,
        name: str | None = None,
        monitoring: bool = True,
    ) -> None:
        self.graph = graph
        self.robot = robot
        self.monitoring = bool(monitoring)
        name = name or graph.name
        namespace = "/" + (namespace or unique_namespace()).strip("/")
        _claim(namespace, self, name)
        try:
            self.board = TaskBoard(namespace, name=f"cip_bt/{name}")
            # Cleanup if it is dropped unclosed; holds the board, never the task.
            self._release = weakref.finalize(self, self.board.close)
            self.compiled = CompiledTree(graph, robot, board=self.board, monitoring=self.monitoring)
            self._stopper = RobotIO(robot, node=name, board=self.board)
        except BaseException:
            _unclaim(namespace, self)
            raise
        self._claimed = True
        super().__init__(name=name, child=self.compiled.root)
        self.compiled_revision = graph.revision
        self._tip: py_trees.behaviour.Behaviour | None = None
        self._tip_message = ""
        self._tip_text = ""
        self._release_after_tick = False
        self._line = self.board.line
        self._walk: list[py_trees.behaviour.Behaviour] | None = None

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
        self._walk = None
        self.compiled_revision = self.graph.revision

    def setup(self, **kwargs: Any) -> None:
        """Register the task's blackboard keys (again, after a shutdown)."""
        self._claim_again()
        self.board.open()

    def shutdown(self) -> None:
        """Stop the task if it runs (the robot is held), then release its keys; from any
        thread or a signal handler (see the class)."""
        self._stop(release=True)

    def close(self) -> None:
        """Stop the task if it runs, release its keys and client and its namespace; from
        any thread or a signal handler."""
        self._stop(release=True)
        if self._claimed:
            _unclaim(self.board.namespace, self)
            self._claimed = False

    def interrupt(self) -> None:
        """Stop the task if it runs (the robot is held); the keys stay registered, and the
        next tick starts a new run. From any thread or a signal handler."""
        self._stop(release=False)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """py_trees' tick of a decorator, holding the task's line throughout (see the
        class): a stop comes between two ticks, or is finished by the tick it cut into."""
        line = self._line
        line.begin_tick()
        ended = False
        try:
            for node in super().tick():
                if node is self:  # the tick's last node: done before the host sees it
                    ended = True
                    if line.stopping:
                        self._end_stopped_tick(line)
                    else:
                        line.end_tick()
                yield node
        finally:
            if not ended:
                self._end_stopped_tick(line)

    def iterate(self, direct_descendants: bool = False) -> Iterator[py_trees.behaviour.Behaviour]:
        """:class:`~cip_bt.behaviours.FlatIterate`'s walk, from a list kept until the next
        recompile: the compiled tree's shape changes only then, and a host
        ``BehaviourTree`` walks it after every tick."""
        if direct_descendants:
            return super().iterate(direct_descendants=True)
        walk = self._walk
        if walk is None:
            walk = self._walk = post_order(self)
        return iter(walk)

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
        self._claim_again()
        if self.graph.revision != self.compiled_revision:
            self.recompile()
        self.board.reset()
        self.feedback_message = f"revision {self.compiled_revision}"

    def update(self) -> Status:
        """Reflect the task's status; the feedback names the reason of a failure."""
        if self._line.stopping:
            self.feedback_message = "stopped"
            return Status.INVALID  # py_trees' tick then stops the whole task
        status = self.decorated.status
        if status == Status.FAILURE:
            reasons = []
            if self.anomaly is not None:
                reasons.append(self.anomaly.describe())
            if self.fault is not None:
                reasons.append(f"fault in {self.fault.node}: {self.fault.reason}")
            if self.retry_limit is not None:
                reasons.append(self.retry_limit.describe())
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

    # -- stopping ---------------------------------------------------------------------

    def _stop(self, *, release: bool) -> None:
        self.board.line.stop(lambda mid_tick: self._halt(mid_tick, release=release))

    def _halt(self, mid_tick: bool, *, release: bool) -> None:
        """Stop under the line; in the middle of this thread's tick (a signal handler),
        hold now and leave the rest to the tick's end."""
        if mid_tick:
            self._stopper.hold(-1, why="when the task was stopped in the middle of a tick")
            self._release_after_tick = self._release_after_tick or release
            self.status = Status.INVALID
            self.feedback_message = "stopped"
            return
        StopOnShutdown.shutdown(self)  # stop(INVALID) if RUNNING: trackers hold
        if release:
            self.board.close()

    def _end_stopped_tick(self, line: RobotLine) -> None:
        """The end of a tick that a stop came in, or that raised: the stop is finished."""
        try:
            if line.stopping:
                self.stop(Status.INVALID)
                self.feedback_message = "stopped"
                if self._release_after_tick:
                    self._release_after_tick = False
                    self.board.close()
        finally:
            line.end_tick()

    def _claim_again(self) -> None:
        """Take the namespace back at the start of a run after :meth:`close`."""
        if not self._claimed:
            _claim(self.board.namespace, self, self.name)
            self._claimed = True


def _claim(namespace: str, task: TaskTree, name: str) -> None:
    """Make ``namespace`` the open task's; NamespaceError if another open task has it."""
    with _OPEN_LOCK:
        held = _OPEN.get(namespace)
        other = held() if held is not None else None
        if other is not None and other is not task:
            other = None  # not kept alive by this very check
            gc.collect()  # a task dropped unclosed, kept only by its own cycles, lets go
            other = held() if held is not None else None
        if other is not None and other is not task:
            raise NamespaceError(
                f"namespace {namespace!r} is held by the open task {other.name!r}; two "
                "tasks under one namespace read each other's records: close() that task "
                f"first, or give {name!r} another namespace (or none: a fresh one)"
            )
        _OPEN[namespace] = weakref.ref(task)


def _unclaim(namespace: str, task: TaskTree) -> None:
    with _OPEN_LOCK:
        held = _OPEN.get(namespace)
        if held is not None and held() in (task, None):
            del _OPEN[namespace]
