"""Compile a task graph into a py_trees behaviour tree.

Shape of a compiled tree:

* an action becomes an :class:`~cip_bt.behaviours.ActionSequence` (a py_trees
  ``Sequence(memory)`` that also stops on ``shutdown()``) named after it, holding its
  :class:`~cip_bt.behaviours.AnomalyGuard` (around a
  :class:`~cip_bt.behaviours.TrackAction`) and the subtree of the node it reaches;
* a decision state becomes a :class:`~cip_bt.behaviours.DecisionSelector` over the
  sequences of its outgoing actions, comparing in units of the sensors' resolution
  (the models' noise floor; see the selector's documentation);
* an end state becomes a ``Success`` leaf named ``end after <action>``.

The tree is always derived from the graph and never edited by hand: after an edit,
compile again (:class:`~cip_bt.task_tree.TaskTree` does so by itself).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import py_trees

from cip_bt.behaviours import (
    ActionSequence,
    AnomalyGuard,
    DecisionSelector,
    TaskBoard,
    TrackAction,
)
from cip_bt.graph import Action, TaskGraph
from cip_bt.learning import AnomalyMonitor
from cip_bt.robot import Robot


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
    """
    graph.validate()
    if board is None:
        board = TaskBoard(namespace or f"/cip_bt/{graph.name}")
    return _Compiler(graph, robot, board, _switches(graph, monitoring)).node(graph.start.id)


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


class _Compiler:
    """Builds the subtrees of one graph's nodes and actions."""

    def __init__(
        self, graph: TaskGraph, robot: Robot, board: TaskBoard, switches: Mapping[str, bool]
    ) -> None:
        self.graph = graph
        self.robot = robot
        self.board = board
        self.switches = switches
        self.outgoing: dict[str, list[Action]] = {node_id: [] for node_id in graph.nodes}
        for action in graph.actions.values():
            self.outgoing[action.source].append(action)

    def node(self, node_id: str, after: str = "") -> py_trees.behaviour.Behaviour:
        """The subtree from ``node_id`` on: an end leaf, a decision state, an action."""
        node = self.graph.nodes[node_id]
        leaving = self.outgoing[node_id]
        if node.kind == "end":
            # One leaf per path into the (shared) end state, each named uniquely.
            return py_trees.behaviours.Success(name=f"{node_id} after {after}")
        if node.kind == "decision":
            assert node.modality is not None  # graph.validate() made sure
            return DecisionSelector(
                node_id,
                modality=node.modality,
                robot=self.robot,
                references=[a.model.mean[0] for a in leaving],
                labels=[a.name for a in leaving],
                scale=np.max([a.model.noise_floor for a in leaving], axis=0),
                board=self.board,
                children=[self.action(a) for a in leaving],
            )
        return self.action(leaving[0])

    def action(self, action: Action) -> py_trees.behaviour.Behaviour:
        """``ActionSequence[AnomalyGuard(TrackAction), what follows]``."""
        guard = compile_action(
            action,
            self.robot,
            board=self.board,
            alpha=self.graph.alpha,
            consecutive=self.graph.consecutive,
            monitoring=self.switches[action.name],
        )
        return ActionSequence(
            action.name, children=[guard, self.node(action.target, after=action.name)]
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
