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
matches, are the rules of :mod:`cip_bt.graph.edits` (:meth:`TaskGraph.branch_decision`,
:meth:`TaskGraph.merge_match`).

Every edit checks its arguments and the resulting graph before changing anything, so a
failed edit leaves the graph exactly as it was; a successful one increments
:attr:`TaskGraph.revision` and appends an :class:`~cip_bt.graph.Edit` to
:attr:`TaskGraph.edits`. :meth:`TaskGraph.save` and :meth:`TaskGraph.load` write and read
a graph's folder (:mod:`cip_bt.graph.files`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from cip_bt.errors import GraphError
from cip_bt.graph import edits as _edits
from cip_bt.graph.edits import MergeMatch, anomaly_fields, anomaly_record
from cip_bt.graph.files import read_graph, write_graph
from cip_bt.graph.invariants import (
    check_graph,
    check_model,
    check_name,
    check_parts,
    check_record,
    graph_layout,
)
from cip_bt.graph.limits import GraphLimits
from cip_bt.graph.parts import Action, Edit, GraphParts, Node
from cip_bt.learning import ActionModel
from cip_bt.state import StateLayout

__all__ = ["TaskGraph"]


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

    Attributes:
        name: the task's name.
        parameters: ``consecutive`` (e) and ``alpha`` of Eq. 5.
        revision: the graph's revision: how many edits made it.
        edits: the edit log, one :class:`~cip_bt.graph.Edit` per revision.

    Raises:
        GraphError: if the nodes, actions, parameters or edits do not form a valid task
            graph (see :mod:`cip_bt.graph.invariants`).
    """

    name: str
    parameters: dict[str, float]
    revision: int
    edits: list[Edit]
    _nodes: dict[str, Node]
    _actions: dict[str, Action]
    _checked: tuple[dict[str, Node], dict[str, Action]] | None = None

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
    def merges(self) -> list[Node]:
        """The merge nodes, in insertion order."""
        return [n for n in self._nodes.values() if n.kind == "merge"]

    @property
    def back_edges(self) -> list[Action]:
        """The actions leading back to an earlier node (each with its retry limit)."""
        return [a for a in self._actions.values() if a.retries is not None]

    @property
    def layout(self) -> StateLayout:
        """The :class:`~cip_bt.state.StateLayout` of the graph's models (all share it):
        the 15-D base layout, or the vision layout of a graph taught with a camera."""
        return graph_layout(self._actions.values())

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

    def incoming(self, node: str) -> list[Action]:
        """The actions reaching ``node``, in the order they were added."""
        self._require_node(node)
        return [a for a in self._actions.values() if a.target == node]

    def paths(self) -> list[list[str]]:
        """Every path from the start to an end node or along a back edge, as lists of
        action names (a path that ends with a back edge goes on in a loop)."""
        out: list[list[str]] = []

        def walk(node: str, prefix: list[str]) -> None:
            leaving = self.outgoing(node)
            if not leaving:
                out.append(prefix)
            for act in leaving:
                if act.retries is None:
                    walk(act.target, prefix + [act.name])
                else:
                    out.append(prefix + [act.name])

        walk(self.start.id, [])
        return out

    def validate(self) -> None:
        """Raise GraphError unless the graph is valid.

        Valid means: one start node; every node reachable from it; every path ends at
        an end node; cycles only through back edges with a retry limit, each enclosed
        by its loop; decision states name their modalities; merge nodes join two or
        more actions into one; every action's model
        is a finite :class:`~cip_bt.learning.ActionModel` of the 15-D state, all at one
        sample rate and noise floor (see :mod:`cip_bt.graph.invariants`).

        The maps of nodes and actions are replaced by every edit, never changed in
        place, and what they hold is immutable; so maps that passed (at the edit, or
        an earlier call) are not checked again.
        """
        checked = self._checked
        if checked is not None and checked[0] is self._nodes and checked[1] is self._actions:
            return
        check_graph(self._nodes, self._actions)
        self._checked = (self._nodes, self._actions)

    def summary(self) -> str:
        """A short text picture: one line per path, plus the decision states, merge
        nodes and back edges."""
        lines = [f"{self.name} (revision {self.revision})"]
        for path in self.paths():
            last = self._actions[path[-1]] if path else None
            ending = f"back to {last.target}" if last and last.back_edge else "end"
            lines.append("  start -> " + " -> ".join(path) + f" -> {ending}")
        for node in self.decisions:
            lines.append(
                f"  {node.id}: decides on {'+'.join(node.modalities)} "
                f"(split of {node.split_action} at step {node.split_step})"
            )
        for node in self.merges:
            joined = ", ".join(a.name for a in self.incoming(node.id))
            lines.append(
                f"  {node.id}: merges {joined} (split of {node.split_action} at step "
                f"{node.split_step})"
            )
        for act in self.back_edges:
            lines.append(f"  {act.name} leads back to {act.target} (up to {act.retries} retries)")
        return "\n".join(lines)

    def branch_decision(self, anomaly: Any) -> str | None:
        """The decision state ``anomaly`` calls for a new branch at, or None when it
        calls for :meth:`extend` (see :mod:`cip_bt.graph.edits`).

        Raises:
            GraphError: an anomaly without ``action``, ``t_thresh`` or ``modality``,
                or of an unknown action.
        """
        fields = anomaly_fields(anomaly)
        if "action" not in fields:
            raise GraphError("anomaly must carry 'action' to find its decision state")
        self.action(fields["action"])
        return _edits.branch_decision(
            self._nodes,
            self._actions,
            fields["action"],
            fields["t_thresh"],
            consecutive=self.consecutive,
        )

    def merge_match(self, action: str) -> MergeMatch | None:
        """The state of another action that ``action``'s end matches, or None (the test
        of :mod:`cip_bt.graph.edits`): where :meth:`merge` could let it end."""
        self.action(action)
        return _edits.merge_match(self._nodes, self._actions, action, consecutive=self.consecutive)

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
        created = _edits.Change(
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
        change = _edits.split(self._nodes, self._actions, action, t, modality=modality)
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
        change = _edits.add_action(self._nodes, self._actions, decision, model, name=name)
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
        change = _edits.extend(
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
        change = _edits.add_branch(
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
        (:data:`~cip_bt.graph.invariants.DEFAULT_RETRIES` by default).

        Returns:
            The id of the node ``action`` now ends at.

        Raises:
            GraphError: unknown actions, ``action`` not ending the task, a bad step, a
                retry limit for a merge that makes no loop, or a loop not enclosing its
                back edge. The graph is unchanged.
        """
        change = _edits.merge(self._nodes, self._actions, action, into, step, retries=retries)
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
        self._commit(_edits.refine(self._nodes, self._actions, current, trial), record)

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

    def save(self, folder: str | Path, *, limits: GraphLimits | None = None) -> None:
        """Save to ``folder`` in one atomic step; see :mod:`cip_bt.graph.files`.

        Args:
            folder: the graph's folder (created if needed).
            limits: the sizes the saved files must load within
                (:mod:`cip_bt.graph.limits`); the defaults and the environment if None.

        Raises:
            GraphError: the graph is invalid, would not load back equal or not within
                ``limits``; nothing is written.
            OSError: the files cannot be written; the folder keeps the previous graph.
        """
        write_graph(self.to_parts(), folder, limits=limits)

    @classmethod
    def load(cls, folder: str | Path, *, limits: GraphLimits | None = None) -> TaskGraph:
        """Load a graph saved by :meth:`save`; see :mod:`cip_bt.graph.files`.

        Args:
            folder: the graph's folder.
            limits: how large its files may be (:mod:`cip_bt.graph.limits`); the
                defaults updated by the environment if None.

        Raises:
            GraphFileError: anything that is not a graph this code would have saved,
                or files over ``limits``; the message names the file and the field.
        """
        return cls._from_checked(read_graph(folder, limits=limits))

    # -- internals ----------------------------------------------------------------------

    @classmethod
    def _from_checked(cls, parts: GraphParts) -> TaskGraph:
        """The graph of parts :func:`~cip_bt.graph.invariants.check_parts` returned, without
        checking them again."""
        graph = cls.__new__(cls)
        graph._adopt(parts)
        return graph

    def _adopt(self, parts: GraphParts) -> None:
        """Take checked parts as this graph's."""
        self.name = parts.name
        self.parameters = dict(parts.parameters or {})
        self.revision = parts.revision
        self.edits = list(parts.edits)
        self._nodes = {node.id: node for node in parts.nodes}
        self._actions = {action.name: action for action in parts.actions}
        self._checked = (self._nodes, self._actions)  # check_parts checked them

    def _commit(self, change: _edits.Change, anomaly: dict[str, Any] | None) -> str:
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


    def _require_node(self, node: str) -> Node:
        try:
            return self._nodes[node]
        except KeyError:
            raise GraphError(
                f"unknown node {node!r}; the graph has {sorted(self._nodes)}"
            ) from None
