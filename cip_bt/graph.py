"""The task graph (Sect. 4.3): start, end and decision states as nodes, actions as links.

The graph is the single source of truth of a learned task; behaviour trees are always
compiled from it (:mod:`cip_bt.compiler`). It grows by edits that mirror the paper:

* :meth:`TaskGraph.split` cuts an action in two around a new decision state,
* :meth:`TaskGraph.add_action` attaches a new action to a decision state,
* :meth:`TaskGraph.extend` does both for an anomaly (graph extension, Eq. 5),
* :meth:`TaskGraph.add_branch` gives a decision state another branch for an anomaly
  sensed before its branch moved on from the state,
* :meth:`TaskGraph.merge` lets a new action end at a state of another one, so the task
  goes on from there as one (a shared rest, or a loop back with a retry limit),
* :meth:`TaskGraph.refine` re-encodes an action with one more trial (action refinement).

Which of extend and add_branch an anomaly calls for, and which state a new action's end
matches, are :mod:`cip_bt.graph_match`'s rules (:meth:`TaskGraph.branch_decision`,
:meth:`TaskGraph.merge_match`).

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
from cip_bt.graph_match import MergeMatch
from cip_bt.graph_parts import Action, Edit, GraphParts, Node
from cip_bt.graph_queries import GraphQueries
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
    "MergeMatch",
    "Node",
    "TaskGraph",
]


class TaskGraph(GraphQueries):
    """A task graph of nodes and actions; see the module documentation for the edits,
    :class:`~cip_bt.graph_queries.GraphQueries` for what it can be asked.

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

    def add_branch(
        self, decision: str, model: ActionModel, *, anomaly: Any, name: str | None = None
    ) -> str:
        """Another branch of ``decision`` for ``anomaly``, sensed early in one of its
        branches (see :meth:`branch_decision`): ``model`` leaves the state for the end.

        Its samples should be those measured in the anomalous branch from its step 0
        up to the anomaly, followed by the user's demonstration. Eq. 6 then chooses
        among all branches; if the anomaly's modality is not yet one the state decides
        on, it is added to its ``modalities``.

        Returns:
            The new action's name.

        Raises:
            GraphError: an anomaly that is not of a branch of ``decision``, and what
                :meth:`add_action` raises. The graph is unchanged.
        """
        fields = anomaly_fields(anomaly)
        record = anomaly_record(anomaly)
        branch = fields.get("action")
        if branch is not None and (
            branch not in self._actions or self._actions[branch].source != decision
        ):
            raise GraphError(f"anomaly was sensed in {branch!r}, not in a branch of {decision!r}")
        change = graph_edits.add_branch(
            self._nodes, self._actions, decision, model, modality=fields["modality"], name=name
        )
        return self._commit(change, record)

    def merge(self, action: str, into: str, step: int, *, retries: int | None = None) -> str:
        """Let ``action``, which ends the task, end at step ``step`` of ``into`` instead.

        ``into`` is split there around a new merge node (at step 0 of an action that
        leaves a decision state or merge node, that node is used) and ``action`` is
        retargeted to it, so the task goes on from that state as it always did: the
        rest is shared. If the node comes before ``action``, ``action`` becomes a back
        edge: a loop, restarted at most ``retries`` times per run
        (:data:`~cip_bt.graph_checks.DEFAULT_RETRIES` by default).

        Returns:
            The id of the node ``action`` now ends at.

        Raises:
            GraphError: unknown actions, ``action`` not ending the task, a bad step, a
                retry limit for a merge that makes no loop, or a loop not enclosing its
                back edge. The graph is unchanged.
        """
        change = graph_edits.merge(self._nodes, self._actions, action, into, step, retries=retries)
        return self._commit(change, None)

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
        self._checked = (self._nodes, self._actions)  # check_parts checked them

    def _commit(self, change: graph_edits.Change, anomaly: dict[str, Any] | None) -> str:
        """Check the changed graph, then make it this graph's: a new revision, logged."""
        check_graph(change.nodes, change.actions)
        details = check_record(change.details, "details")
        self._nodes = change.nodes
        self._actions = change.actions
        self._checked = (self._nodes, self._actions)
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
