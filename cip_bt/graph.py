"""The task graph (Sect. 4.3): start, end and decision states as nodes, actions as links.

The graph is the single source of truth of a learned task; behaviour trees are always
compiled from it (:mod:`cip_bt.compiler`). It grows by edits that mirror the paper:

* :meth:`TaskGraph.split` cuts an action in two around a new decision state,
* :meth:`TaskGraph.add_action` attaches a new action to a decision state,
* :meth:`TaskGraph.extend` does both for an anomaly (graph extension, Eq. 5),
* :meth:`TaskGraph.refine` re-encodes an action with one more trial (action refinement).

Every edit checks its arguments and the resulting graph before changing anything, so a
failed edit leaves the graph exactly as it was; a successful one increments
:attr:`TaskGraph.revision` and appends an :class:`Edit` to :attr:`TaskGraph.edits`.

The parts (:class:`Node`, :class:`Action`, :class:`Edit`) are defined in
:mod:`cip_bt.graph_parts`, the invariants in :mod:`cip_bt.graph_checks`, the edits'
steps in :mod:`cip_bt.graph_edits`, and the saved folder in :mod:`cip_bt.graph_folder`;
all of them are importable from here.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from cip_bt import graph_edits
from cip_bt.errors import GraphError
from cip_bt.graph_checks import (
    DEFAULT_PARAMETERS,
    EDIT_KINDS,
    NODE_KINDS,
    ORIGINS,
    check_graph,
    check_model,
    check_name,
    check_parts,
    check_record,
)
from cip_bt.graph_edits import anomaly_fields, anomaly_record
from cip_bt.graph_folder import read_graph, write_graph
from cip_bt.graph_parts import Action, Edit, GraphParts, Node
from cip_bt.learning import ActionModel

__all__ = [
    "DEFAULT_PARAMETERS",
    "EDIT_KINDS",
    "NODE_KINDS",
    "ORIGINS",
    "Action",
    "Edit",
    "GraphError",
    "GraphParts",
    "Node",
    "TaskGraph",
]


class TaskGraph:
    """A task graph of nodes and actions; see the module documentation for the edits.

    Args:
        nodes: the nodes; exactly one of kind "start".
        actions: the actions, in the order their decision states list them.
        name: a name for the task, used in pictures and tree names.
        parameters: ``consecutive`` (e) and ``alpha`` of Eq. 5; defaults fill gaps.
        revision: the revision to start from (loading a saved graph keeps its own).
        edits: the edit log to start from; revisions increase up to ``revision``, and
            details and anomalies are kept in their plain form.

    Raises:
        GraphError: if the nodes, actions, parameters or edits do not form a valid task
            graph (see :mod:`cip_bt.graph_checks`).
    """

    def __init__(
        self,
        nodes: Iterable[Node],
        actions: Iterable[Action],
        *,
        name: str = "task",
        parameters: Mapping[str, float] | None = None,
        revision: int = 0,
        edits: Iterable[Edit] = (),
    ) -> None:
        parts = GraphParts(list(nodes), list(actions), name, parameters, revision, list(edits))
        self._adopt(check_parts(parts))

    # -- construction ---------------------------------------------------------------

    @classmethod
    def from_action(
        cls,
        model: ActionModel,
        name: str = "s1",
        *,
        task_name: str = "task",
        parameters: Mapping[str, float] | None = None,
    ) -> TaskGraph:
        """The graph of a first demonstration: start -> ``name`` -> end (Fig. 3b)."""
        check_model(model, "model")
        check_name(name, "name")
        graph = cls(
            [Node("start", "start"), Node("end", "end")],
            [Action(name, "start", "end", model, "demonstration")],
            name=task_name,
            parameters=parameters,
        )
        summary = f"created {name} ({model.n_steps} steps) from a demonstration"
        created = graph_edits.Change(
            graph._nodes, graph._actions, "create", summary, {"action": name}
        )
        graph._commit(created, None)
        return graph

    # -- queries --------------------------------------------------------------------

    @property
    def nodes(self) -> Mapping[str, Node]:
        """The nodes by id (read-only)."""
        return MappingProxyType(self._nodes)

    @property
    def actions(self) -> Mapping[str, Action]:
        """The actions by name, in insertion order (read-only)."""
        return MappingProxyType(self._actions)

    @property
    def start(self) -> Node:
        """The start node."""
        return next(n for n in self._nodes.values() if n.kind == "start")

    @property
    def decisions(self) -> list[Node]:
        """The decision states, in insertion order."""
        return [n for n in self._nodes.values() if n.kind == "decision"]

    @property
    def consecutive(self) -> int:
        """e, the number of consecutive steps over threshold that raise an anomaly."""
        return int(self.parameters["consecutive"])

    @property
    def alpha(self) -> float:
        """alpha of Eq. 5, placing decision states between t_thresh and t_anomaly."""
        return float(self.parameters["alpha"])

    def outgoing(self, node: str) -> list[Action]:
        """The actions leaving ``node``, in the order they were added."""
        self._require_node(node)
        return [a for a in self._actions.values() if a.source == node]

    def action(self, name: str) -> Action:
        """The action called ``name``; raises GraphError naming the known ones if absent."""
        try:
            return self._actions[name]
        except KeyError:
            raise GraphError(
                f"unknown action {name!r}; the graph has {sorted(self._actions)}"
            ) from None

    def paths(self) -> list[list[str]]:
        """Every path from the start to an end node, as lists of action names."""
        out: list[list[str]] = []

        def walk(node: str, prefix: list[str]) -> None:
            leaving = self.outgoing(node)
            if not leaving:
                out.append(prefix)
            for act in leaving:
                walk(act.target, prefix + [act.name])

        walk(self.start.id, [])
        return out

    def validate(self) -> None:
        """Raise GraphError unless the graph is valid.

        Valid means: one start node; every node reachable from it; every path ends at
        an end node; no cycles; decision states name a modality; every action's model
        is a finite :class:`~cip_bt.learning.ActionModel` of the 15-D state, all at one
        sample rate and noise floor (see :mod:`cip_bt.graph_checks`).
        """
        check_graph(self._nodes, self._actions)

    def summary(self) -> str:
        """A short text picture: one line per path, plus the decision states."""
        lines = [f"{self.name} (revision {self.revision})"]
        for path in self.paths():
            lines.append("  start -> " + " -> ".join(path) + " -> end")
        for node in self.decisions:
            lines.append(
                f"  {node.id}: decides on {node.modality} "
                f"(split of {node.split_action} at step {node.split_step})"
            )
        return "\n".join(lines)

    # -- edits ----------------------------------------------------------------------

    def split(
        self,
        action: str,
        t: int,
        *,
        modality: str,
        anomaly: Any = None,
    ) -> str:
        """Split ``action`` at step ``t`` into ``<action>A`` and ``<action>B`` (Fig. 3g).

        A new decision state between the parts remembers ``modality``, the split step
        and the mean end-effector position there.

        Returns:
            The id of the new decision state.

        Raises:
            GraphError: unknown action, ``t`` outside (0, N), a bad modality, or names
                already taken. The graph is unchanged.
        """
        record = anomaly_record(anomaly)
        change = graph_edits.split(self._nodes, self._actions, action, t, modality=modality)
        return self._commit(change, record)

    def add_action(
        self,
        decision: str,
        model: ActionModel,
        *,
        name: str | None = None,
        anomaly: Any = None,
    ) -> str:
        """Attach a new action leaving the decision state ``decision`` (Fig. 3h).

        The action leads to the graph's end state.

        Returns:
            The new action's name (``s<k>`` with the next free number by default).

        Raises:
            GraphError: unknown or non-decision node, a bad model (not the graph's
                dimension, sample rate or noise floor), a taken name, or an anomaly
                that cannot be saved.
        """
        record = anomaly_record(anomaly)
        change = graph_edits.add_action(self._nodes, self._actions, decision, model, name=name)
        return self._commit(change, record)

    def extend(
        self,
        action: str,
        anomaly: Any,
        model: ActionModel,
        *,
        alpha: float | None = None,
        name: str | None = None,
    ) -> str:
        """Graph extension for an anomaly (Sect. 4.3, Eq. 5), as one edit.

        ``action`` is split at ``t_alpha = t_thresh + alpha * e`` with the anomaly's
        modality, and ``model`` (the new behaviour, s2) is attached to the new
        decision state.

        Args:
            action: the action during which the anomaly was sensed.
            anomaly: anything with ``t_thresh`` and ``modality`` (an
                :class:`~cip_bt.records.AnomalyRecord` or a learning ``Anomaly``).
            model: the encoding of the new action.
            alpha: placement of the decision state; the graph's ``alpha`` by default.
            name: name of the new action; ``s<k>`` by default.

        Returns:
            The id of the new decision state.

        Raises:
            GraphError: see :meth:`split` and :meth:`add_action`; an anomaly of another
                action, without an int ``t_thresh``, or that cannot be saved.
        """
        fields = anomaly_fields(anomaly)
        record = anomaly_record(anomaly)
        alpha = self.alpha if alpha is None else float(alpha)
        change = graph_edits.extend(
            self._nodes,
            self._actions,
            action,
            fields,
            model,
            alpha=alpha,
            consecutive=self.consecutive,
            name=name,
        )
        return self._commit(change, record)

    def refine(self, action: str, trial: np.ndarray, *, anomaly: Any = None) -> None:
        """Re-encode ``action`` with one more trial (action refinement, Sect. 4.3).

        ``trial`` is a whole execution of the action: the samples measured before the
        anomaly followed by the user's or the robot's completion of it.

        Raises:
            GraphError: unknown action, or an anomaly that cannot be saved.
            ValueError: from the model, for a bad trial or one whose encoding is not
                finite.
        """
        current = self.action(action)
        record = anomaly_record(anomaly)
        self._commit(graph_edits.refine(self._nodes, self._actions, current, trial), record)

    # -- parts and files ------------------------------------------------------------

    def to_parts(self) -> GraphParts:
        """The graph's parts, as its constructor takes them (new lists of the same
        immutable nodes, actions and edits)."""
        return GraphParts(
            nodes=list(self._nodes.values()),
            actions=list(self._actions.values()),
            name=self.name,
            parameters=dict(self.parameters),
            revision=self.revision,
            edits=list(self.edits),
        )

    def save(self, folder: str | Path) -> None:
        """Save to ``folder`` in one atomic step; see :mod:`cip_bt.graph_folder`.

        Raises:
            GraphError: the graph is invalid or would not load back equal; nothing is
                written.
            OSError: the files cannot be written; the folder keeps the previous graph.
        """
        write_graph(self.to_parts(), folder)

    @classmethod
    def load(cls, folder: str | Path) -> TaskGraph:
        """Load a graph saved by :meth:`save`; see :mod:`cip_bt.graph_folder`.

        Raises:
            GraphFileError: anything that is not a graph this code would have saved;
                the message names the file and the field.
        """
        return cls._from_checked(read_graph(folder))

    # -- internals ----------------------------------------------------------------------

    @classmethod
    def _from_checked(cls, parts: GraphParts) -> TaskGraph:
        """The graph of parts :func:`~cip_bt.graph_checks.check_parts` returned, without
        checking them again."""
        graph = cls.__new__(cls)
        graph._adopt(parts)
        return graph

    def _adopt(self, parts: GraphParts) -> None:
        """Take checked parts as this graph's."""
        self.name = parts.name
        self.parameters: dict[str, float] = dict(parts.parameters or {})
        self.revision = parts.revision
        self.edits: list[Edit] = list(parts.edits)
        self._nodes = {node.id: node for node in parts.nodes}
        self._actions = {action.name: action for action in parts.actions}

    def _require_node(self, node: str) -> Node:
        try:
            return self._nodes[node]
        except KeyError:
            raise GraphError(
                f"unknown node {node!r}; the graph has {sorted(self._nodes)}"
            ) from None

    def _commit(self, change: graph_edits.Change, anomaly: dict[str, Any] | None) -> str:
        """Check the changed graph, then make it this graph's: a new revision, logged."""
        check_graph(change.nodes, change.actions)
        details = check_record(change.details, "details")
        self._nodes = change.nodes
        self._actions = change.actions
        self.revision += 1
        self.edits.append(
            Edit(
                revision=self.revision,
                kind=change.kind,
                summary=change.summary,
                details=details,
                anomaly=anomaly,
            )
        )
        return change.result
