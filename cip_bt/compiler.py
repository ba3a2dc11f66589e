"""Compile a task graph into a py_trees behaviour tree.

Shape of a compiled tree:

* an action becomes an :class:`~cip_bt.behaviours.ActionSequence` (a py_trees
  ``Sequence(memory)`` that also stops on ``shutdown()``) named after it, holding its
  :class:`~cip_bt.behaviours.AnomalyGuard` (around a
  :class:`~cip_bt.behaviours.TrackAction`) and the subtree of the node it reaches;
* a decision state becomes a :class:`~cip_bt.behaviours.DecisionSelector` over the
  sequences of its outgoing actions, comparing on its modalities in units of the
  sensors' resolution (the models' noise floor; see the selector's documentation);
* an end state becomes a ``Success`` leaf named ``end after <action>``;
* a merge node (several actions lead there) is where they go on as one: the subtree
  from it is built once for each way in, so py_trees holds it twice, but each copy's
  actions track and are monitored against the one model of the graph's action (the
  same :class:`~cip_bt.learning.ActionModel` object; a refinement changes every copy
  at the next compilation);
* a back edge (an action with a retry limit) becomes its guarded action followed by a
  :class:`~cip_bt.behaviours.LoopBack` leaf, never the subtree of the node it leads
  to; that node's subtree is wrapped in a :class:`~cip_bt.behaviours.RetryLoop`, which
  restarts it each time a back edge comes round, up to its limit. So the tree is finite
  however the graph loops, and a tick never recurses along a loop.

The tree is always derived from the graph and never edited by hand: after an edit,
compile again (:class:`~cip_bt.task_tree.TaskTree` does so by itself).

Recompiling builds only what an edit changed. A :class:`CompiledTree` remembers each
behaviour it built by what it was built from: an action's guard and tracker by the
action's name, model (the object: models are immutable), monitoring switch and the
graph's ``alpha`` and ``consecutive``; a decision state by its id, modalities and its
actions' names and models; an action's sequence by its name; an end leaf and a
``LoopBack`` by their names. :meth:`CompiledTree.recompile` walks the edited graph as
``compile_tree`` does and takes, for each behaviour, one with the same key from the
previous tree (stopped first, so a running tracker holds the robot), linked to its new
children; only what has no match is built. The result has the structure, names, types
and parameters a fresh ``compile_tree`` would give. ``RetryLoop`` is always built anew
(it finds its ``LoopBack`` leaves in its subtree when built).

Every behaviour gets its py_trees ``id`` from :func:`sequential_ids`: a per-process random
128-bit base plus a counter, unique as ``uuid4`` ids are, at a fraction of their cost.
"""

from __future__ import annotations

import gc
import itertools
import threading
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from types import SimpleNamespace
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.behaviours import (
    ActionSequence,
    AnomalyGuard,
    DecisionSelector,
    LoopBack,
    RetryLoop,
    TaskBoard,
    TrackAction,
)
from cip_bt.graph import Action, TaskGraph
from cip_bt.learning import AnomalyMonitor
from cip_bt.robot import Robot, check_robot_layout


def compile_tree(
    graph: TaskGraph,
    robot: Robot,
    *,
    namespace: str | None = None,
    board: TaskBoard | None = None,
    monitoring: bool | Mapping[str, bool] = True,
) -> py_trees.behaviour.Behaviour:
    """Build the behaviour tree of ``graph``; its root is the first action's sequence.

    Args:
        graph: the task graph; validated first.
        robot: what the behaviours command and measure.
        namespace: blackboard namespace of the records; ``/cip_bt/<graph name>`` by
            default. Ignored when ``board`` is given.
        board: an existing board to publish on (a :class:`~cip_bt.task_tree.TaskTree`
            keeps one across recompilations, and closes it on ``shutdown()``); pass
            one to be able to release its keys with ``board.close()``.
        monitoring: False to switch anomaly detection off everywhere, or a mapping of
            action names to switches (actions not named stay monitored).

    Returns:
        The root behaviour.

    Raises:
        ValueError: the robot does not measure the graph's state layout (a graph taught
            with a camera on a robot without one).
    """
    graph.validate()
    if board is None:
        board = TaskBoard(namespace or f"/cip_bt/{graph.name}")
    return CompiledTree.of_valid(graph, robot, board=board, monitoring=monitoring).root


class CompiledTree:
    """The tree of a task graph, recompiled after edits by building only what changed.

    See the module documentation for what is kept. The behaviours of the previous tree
    move into the new one: after :meth:`recompile` the previous :attr:`root` must not
    be ticked again.

    Args:
        graph: the task graph; validated first.
        robot: what the behaviours command and measure.
        board: the board every behaviour publishes on.
        monitoring: as for :func:`compile_tree`.

    Attributes:
        root: the root behaviour of the latest compilation.
        built: how many behaviours the latest compilation built (the others were kept).
    """

    def __init__(
        self,
        graph: TaskGraph,
        robot: Robot,
        *,
        board: TaskBoard,
        monitoring: bool | Mapping[str, bool] = True,
    ) -> None:
        graph.validate()
        self.robot = robot
        self.board = board
        self.built = 0
        self._kept: dict[tuple, list[py_trees.behaviour.Behaviour]] = {}
        self.root = self._compile(graph, _switches(graph, monitoring))

    @classmethod
    def of_valid(
        cls,
        graph: TaskGraph,
        robot: Robot,
        *,
        board: TaskBoard,
        monitoring: bool | Mapping[str, bool] = True,
    ) -> CompiledTree:
        """The compiled tree of a graph the caller has just validated."""
        compiled = cls.__new__(cls)
        compiled.robot = robot
        compiled.board = board
        compiled.built = 0
        compiled._kept = {}
        compiled.root = compiled._compile(graph, _switches(graph, monitoring))
        return compiled

    def recompile(
        self,
        graph: TaskGraph,
        *,
        robot: Robot | None = None,
        monitoring: bool | Mapping[str, bool] = True,
    ) -> py_trees.behaviour.Behaviour:
        """Compile ``graph`` again, keeping every behaviour whose key is unchanged.

        The previous tree is stopped first if it is not INVALID (a running tracker
        holds the robot, as when a fresh tree replaces it). With another ``robot``
        nothing is kept: every behaviour is built for the new robot.

        Returns:
            The new root (also :attr:`root`).

        Raises:
            GraphError: the graph is invalid; the previous tree is kept as it was.
            ValueError: ``monitoring`` names unknown actions; the same.
        """
        graph.validate()
        switches = _switches(graph, monitoring)
        if self.root.status != Status.INVALID:
            self.root.stop(Status.INVALID)
        spare = self._kept
        if robot is not None and robot is not self.robot:
            self.robot, spare = robot, {}
        self.root = self._compile(graph, switches, spare=spare)
        return self.root

    def _compile(
        self,
        graph: TaskGraph,
        switches: Mapping[str, bool],
        spare: dict[tuple, list[py_trees.behaviour.Behaviour]] | None = None,
    ) -> py_trees.behaviour.Behaviour:
        compiler = _Compiler(graph, self.robot, self.board, switches, spare)
        self._kept = {}  # a failed build keeps nothing it may have relinked
        with sequential_ids(), _collector_paused():
            root = compiler.node(graph.start.id)
        self._kept = compiler.made
        self.built = compiler.built
        return root


def compile_action(
    action: Action,
    robot: Robot,
    *,
    board: TaskBoard,
    alpha: float,
    consecutive: int,
    start_step: int = 0,
    monitoring: bool = True,
) -> AnomalyGuard:
    """The guarded tracker of one action: ``AnomalyGuard(TrackAction)``.

    With ``start_step`` and ``monitoring=False`` it resumes an action after an
    anomaly without watching it, as auto-refine does (Sect. 4.3).
    """
    tracker = TrackAction(
        f"track {action.name}",
        action=action.name,
        model=action.model,
        robot=robot,
        start_step=start_step,
        board=board,
    )
    return AnomalyGuard(
        f"guard {action.name}",
        child=tracker,
        monitor=AnomalyMonitor(action.model, consecutive=consecutive),
        board=board,
        alpha=alpha,
        monitoring=monitoring,
    )


Behaviour = py_trees.behaviour.Behaviour


class _Compiler:
    """Builds the subtrees of one graph's nodes and actions, taking unchanged behaviours
    from ``spare`` (key -> behaviours of the previous tree)."""

    def __init__(
        self,
        graph: TaskGraph,
        robot: Robot,
        board: TaskBoard,
        switches: Mapping[str, bool],
        spare: dict[tuple, list[Behaviour]] | None,
    ) -> None:
        check_robot_layout(robot, graph.layout, what=f"the graph {graph.name!r}")
        self.graph = graph
        self.robot = robot
        self.board = board
        self.switches = switches
        self.spare = spare or {}
        self.made: dict[tuple, list[Behaviour]] = {}
        self.built = 0
        self.alpha = graph.alpha
        self.consecutive = graph.consecutive
        self.outgoing: dict[str, list[Action]] = {node_id: [] for node_id in graph.nodes}
        self.backs: dict[str, list[Action]] = {node_id: [] for node_id in graph.nodes}
        for action in graph.actions.values():
            self.outgoing[action.source].append(action)
            if action.back_edge:
                self.backs[action.target].append(action)

    def take(
        self,
        key: tuple,
        build: Callable[[], Behaviour],
        children: Sequence[Behaviour] = (),
        *,
        size: int = 1,
    ) -> Behaviour:
        """A kept behaviour of ``key`` linked to ``children``, or a new one from ``build``
        (``size`` behaviours: a guard comes with its tracker)."""
        kept = self.spare.get(key)
        if kept:
            node = kept.pop()
            if node.status != Status.INVALID:
                node.stop(Status.INVALID)
            if children:
                node.children = list(children)
                for child in children:
                    child.parent = node
        else:
            for child in children:  # kept ones still name their previous parent
                child.parent = None
            node = build()
            self.built += size
        self.made.setdefault(key, []).append(node)
        return node

    def node(self, node_id: str, after: str = "") -> Behaviour:
        """The subtree from ``node_id`` on, in its loop if back edges lead there."""
        body = self.body(node_id, after)
        backs = self.backs[node_id]
        if not backs:
            return body
        self.built += 1
        return RetryLoop(
            node_id,
            child=body,
            limits={a.name: int(a.retries or 0) for a in backs},
            robot=self.robot,
            board=self.board,
        )

    def body(self, node_id: str, after: str) -> Behaviour:
        """An end leaf, a decision state, or the action leaving a start or merge node."""
        node = self.graph.nodes[node_id]
        leaving = self.outgoing[node_id]
        if node.kind == "end":
            # One leaf per path into the (shared) end state, each named uniquely.
            name = f"{node_id} after {after}"
            return self.take(("end", name), lambda: py_trees.behaviours.Success(name=name))
        if node.kind == "decision":
            children = [self.action(a) for a in leaving]
            modality = "+".join(node.modalities)
            key = ("decision", node_id, modality, *((a.name, id(a.model)) for a in leaving))
            return self.take(
                key,
                lambda: DecisionSelector(
                    node_id,
                    modality=modality,
                    robot=self.robot,
                    references=[a.model.mean[0] for a in leaving],
                    labels=[a.name for a in leaving],
                    scale=np.max([a.model.noise_floor for a in leaving], axis=0),
                    board=self.board,
                    children=children,
                ),
                children,
            )
        return self.action(leaving[0])

    def action(self, action: Action) -> Behaviour:
        """``ActionSequence[AnomalyGuard(TrackAction), what follows]``; what follows a
        back edge is its ``LoopBack``."""
        monitoring = self.switches[action.name]
        guard = self.take(
            ("guard", action.name, id(action.model), monitoring, self.alpha, self.consecutive),
            lambda: compile_action(
                action,
                self.robot,
                board=self.board,
                alpha=self.alpha,
                consecutive=self.consecutive,
                monitoring=monitoring,
            ),
            size=2,
        )
        if action.back_edge:
            name = f"back to {action.target}"
            follow = self.take(
                ("back", name, action.name),
                lambda: LoopBack(name, loop=action.target, action=action.name),
            )
        else:
            follow = self.node(action.target, after=action.name)
        children = [guard, follow]
        return self.take(
            ("sequence", action.name),
            lambda: ActionSequence(action.name, children=children),
            children,
        )


def _switches(graph: TaskGraph, monitoring: bool | Mapping[str, bool]) -> dict[str, bool]:
    if isinstance(monitoring, bool):
        return {name: monitoring for name in graph.actions}
    unknown = sorted(set(monitoring) - set(graph.actions))
    if unknown:
        raise ValueError(
            f"monitoring names unknown actions {unknown}; the graph has {sorted(graph.actions)}"
        )
    return {name: bool(monitoring.get(name, True)) for name in graph.actions}


_BASE = uuid.uuid4().int
_COUNTER = itertools.count()
_MASK = (1 << 128) - 1
_IDS_LOCK = threading.RLock()


def _next_id() -> uuid.UUID:
    return uuid.UUID(int=(_BASE + next(_COUNTER)) & _MASK)


_SEQUENTIAL = SimpleNamespace(uuid4=_next_id)


@contextmanager
def sequential_ids() -> Iterator[None]:
    """Behaviours built inside get their ``id`` from a random base plus a counter.

    py_trees gives every behaviour ``uuid.uuid4()`` (an OS random read each), looking
    ``uuid`` up in ``py_trees.behaviour``; inside this block that name stands for an
    object whose ``uuid4`` counts up from a random base drawn once per process. The ids
    are ``uuid.UUID`` values, never repeated within a process, and collide across
    processes no more often than random ones. Other threads building behaviours
    meanwhile get such ids too, which are as unique; compilations in several threads
    take turns.
    """
    module: Any = py_trees.behaviour
    with _IDS_LOCK:
        saved = module.uuid
        module.uuid = _SEQUENTIAL
        try:
            yield
        finally:
            module.uuid = saved


@contextmanager
def _collector_paused() -> Iterator[None]:
    """No cyclic garbage collection while a tree is built.

    Building allocates many small containers (each behaviour has its lists, logger and
    tick generator), which makes the collector run often and, with a large tree alive,
    walk every object: half of a compile of 1000 decision states. Nothing built here
    is garbage yet, so pausing it loses nothing; it resumes (if it ran) afterwards.
    """
    running = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if running:
            gc.enable()
