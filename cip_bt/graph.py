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
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from cip_bt.graph_checks import (
    DEFAULT_PARAMETERS,
    EDIT_KINDS,
    NODE_KINDS,
    ORIGINS,
    GraphError,
    check_compatible,
    check_edits,
    check_graph,
    check_model,
    check_name,
    check_parameters,
    check_record,
    check_revision,
)
from cip_bt.learning import ActionModel
from cip_bt.records import split_step
from cip_bt.state import POSITION, check_modality

__all__ = [
    "DEFAULT_PARAMETERS",
    "EDIT_KINDS",
    "NODE_KINDS",
    "ORIGINS",
    "Action",
    "Edit",
    "GraphError",
    "Node",
    "TaskGraph",
]


@dataclass(frozen=True)
class Node:
    """A node of the task graph.

    Attributes:
        id: unique id, such as "start", "end" or "ds1".
        kind: "start", "end" or "decision".
        modality: for a decision state, the modality its choice compares (Eq. 6).
        split_action: for a decision state, the action that was split to make it.
        split_step: for a decision state, the step of that action where it was split.
        position: for a decision state, the mean end-effector position there [m].
    """

    id: str
    kind: str
    modality: str | None = None
    split_action: str | None = None
    split_step: int | None = None
    position: tuple[float, float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain values for YAML and JSON: id and kind, and a decision state's fields."""
        out: dict[str, Any] = {"id": self.id, "kind": self.kind}
        if self.kind == "decision":
            out.update(
                modality=self.modality,
                split_action=self.split_action,
                split_step=self.split_step,
                position=list(self.position) if self.position is not None else None,
            )
        return out


@dataclass(frozen=True)
class Action:
    """A link of the task graph: an encoded action leading from one node to another.

    Attributes:
        name: unique name, such as "s1", "s1A" or "s2".
        source: id of the node it leaves.
        target: id of the node it reaches.
        model: the probabilistic encoding the robot tracks and is monitored against.
        origin: how it came to be: "demonstration", "split", "extension" or
            "refinement" (the latest edit that gave it its model).
    """

    name: str
    source: str
    target: str
    model: ActionModel = field(repr=False)
    origin: str = "demonstration"

    @property
    def n_steps(self) -> int:
        """Number of 50 Hz steps of the action."""
        return int(self.model.n_steps)

    @property
    def duration(self) -> float:
        """Duration of the action in seconds."""
        return self.model.n_steps / float(self.model.rate_hz)


@dataclass(frozen=True)
class Edit:
    """One entry of the edit log.

    Attributes:
        revision: the graph revision this edit produced.
        kind: "create", "split", "add_action", "extend" or "refine".
        summary: one line for a person.
        details: the edit's arguments and results, as plain values.
        anomaly: the anomaly that caused the edit, as plain values, or None.
    """

    revision: int
    kind: str
    summary: str
    details: dict[str, Any] = field(default_factory=dict)
    anomaly: dict[str, Any] | None = None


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
        nodes, actions = list(nodes), list(actions)
        node_map = _unique({n.id: n for n in nodes}, nodes, "node id", lambda n: n.id)
        action_map = _unique({a.name: a for a in actions}, actions, "action name", lambda a: a.name)
        params = check_parameters(parameters)
        revision = check_revision(revision)
        edit_log = check_edits(list(edits), revision)
        check_graph(node_map, action_map)
        self.name = str(name)
        self.parameters = params
        self.revision = revision
        self.edits: list[Edit] = edit_log
        self._nodes = node_map
        self._actions = action_map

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
        graph._commit(
            graph._nodes,
            graph._actions,
            kind="create",
            summary=f"created {name} ({model.n_steps} steps) from a demonstration",
            details={"action": name},
        )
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
        record = _anomaly_record(anomaly)
        nodes, actions, details = _split_action(
            self._nodes, self._actions, action, t, modality=modality
        )
        self._commit(
            nodes,
            actions,
            kind="split",
            summary=(
                f"split {action} at step {details['t']} into {details['head']} and "
                f"{details['tail']} around {details['decision']} ({modality})"
            ),
            details=details,
            anomaly=record,
        )
        return details["decision"]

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
        record = _anomaly_record(anomaly)
        actions, name = _attach_action(self._nodes, self._actions, decision, model, name=name)
        self._commit(
            dict(self._nodes),
            actions,
            kind="add_action",
            summary=f"added {name} ({model.n_steps} steps) leaving {decision}",
            details={"decision": decision, "action": name},
            anomaly=record,
        )
        return name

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
        fields = _anomaly_fields(anomaly)
        record = _anomaly_record(anomaly)
        if fields.get("action") not in (None, action):
            raise GraphError(
                f"anomaly was sensed in action {fields['action']!r}, not in {action!r}"
            )
        alpha = self.alpha if alpha is None else float(alpha)
        try:
            t_alpha = split_step(fields["t_thresh"], consecutive=self.consecutive, alpha=alpha)
        except ValueError as exc:
            raise GraphError(str(exc)) from None
        nodes, actions, details = _split_action(
            self._nodes, self._actions, action, t_alpha, modality=fields["modality"]
        )
        decision = details["decision"]
        actions, new = _attach_action(nodes, actions, decision, model, name=name)
        details.update({"action": new, "alpha": alpha})
        self._commit(
            nodes,
            actions,
            kind="extend",
            summary=(
                f"extended at {action} step {t_alpha}: {details['head']} -> {decision} "
                f"({fields['modality']}) -> {details['tail']} | {new}"
            ),
            details=details,
            anomaly=record,
        )
        return decision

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
        record = _anomaly_record(anomaly)
        model = current.model.refine(trial)
        actions = dict(self._actions)
        actions[action] = replace(current, model=model, origin="refinement")
        self._commit(
            dict(self._nodes),
            actions,
            kind="refine",
            summary=(
                f"refined {action} with a trial of {len(trial)} samples "
                f"({len(model.trials)} trials now)"
            ),
            details={"action": action, "n_trials": len(model.trials)},
            anomaly=record,
        )

    # -- persistence ------------------------------------------------------------------

    def save(self, folder: str | Path) -> None:
        """Save to ``folder`` in one atomic step; see :mod:`cip_bt.persistence`."""
        from cip_bt.persistence import save_graph

        save_graph(self, folder)

    @classmethod
    def load(cls, folder: str | Path) -> TaskGraph:
        """Load a graph saved by :meth:`save`; see :mod:`cip_bt.persistence`."""
        from cip_bt.persistence import load_graph

        return load_graph(folder)

    # -- internals ----------------------------------------------------------------------

    def _require_node(self, node: str) -> Node:
        try:
            return self._nodes[node]
        except KeyError:
            raise GraphError(
                f"unknown node {node!r}; the graph has {sorted(self._nodes)}"
            ) from None

    def _commit(
        self,
        nodes: dict[str, Node],
        actions: dict[str, Action],
        *,
        kind: str,
        summary: str,
        details: dict[str, Any],
        anomaly: dict[str, Any] | None = None,
    ) -> None:
        check_graph(nodes, actions)
        details = check_record(details, "details", optional=False)
        self._nodes = nodes
        self._actions = actions
        self.revision += 1
        self.edits.append(
            Edit(
                revision=self.revision,
                kind=kind,
                summary=summary,
                details=details,
                anomaly=anomaly,
            )
        )


def _split_action(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    action: str,
    t: int,
    *,
    modality: str,
) -> tuple[dict[str, Node], dict[str, Action], dict[str, Any]]:
    """New node and action maps with ``action`` split at ``t``; the inputs stay as they are."""
    if action not in actions:
        raise GraphError(f"unknown action {action!r}; the graph has {sorted(actions)}")
    current = actions[action]
    try:
        check_modality(modality)
    except ValueError as exc:
        raise GraphError(str(exc)) from None
    if isinstance(t, bool) or not isinstance(t, (int, np.integer)):
        raise GraphError(f"t must be an integer step, got {t!r}")
    t = int(t)
    if not 0 < t < current.n_steps:
        raise GraphError(f"t must be in (0, {current.n_steps}) to split {action}, got {t}")
    head_name, tail_name = f"{action}A", f"{action}B"
    for taken in (head_name, tail_name):
        if taken in actions:
            raise GraphError(f"cannot split {action}: an action {taken!r} exists")
    head, tail = current.model.split(t)
    decision = _next_id(nodes, "ds")
    position = tuple(float(v) for v in current.model.mean[t, POSITION])
    new_nodes = dict(nodes)
    new_nodes[decision] = Node(
        id=decision,
        kind="decision",
        modality=modality,
        split_action=action,
        split_step=t,
        position=position,  # type: ignore[arg-type]
    )
    new_actions: dict[str, Action] = {}
    for name, act in actions.items():
        if name == action:
            new_actions[head_name] = Action(head_name, act.source, decision, head, "split")
            new_actions[tail_name] = Action(tail_name, decision, act.target, tail, "split")
        else:
            new_actions[name] = act
    details = {
        "split": action,
        "t": t,
        "head": head_name,
        "tail": tail_name,
        "decision": decision,
        "modality": modality,
    }
    return new_nodes, new_actions, details


def _attach_action(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    decision: str,
    model: ActionModel,
    *,
    name: str | None,
) -> tuple[dict[str, Action], str]:
    """A new action map with ``model`` leaving ``decision`` for the end state."""
    if decision not in nodes:
        raise GraphError(f"unknown node {decision!r}; the graph has {sorted(nodes)}")
    node = nodes[decision]
    if node.kind != "decision":
        raise GraphError(f"{decision!r} is a {node.kind} node, not a decision state")
    check_model(model, "model")
    first = next(iter(actions.values()))
    check_compatible(model, first.model, "model", f"the graph's action {first.name!r}")
    if name is None:
        name = _next_action_name(actions)
    check_name(name, "name")
    if name in actions:
        raise GraphError(f"an action called {name!r} exists already")
    end = next(n.id for n in nodes.values() if n.kind == "end")
    new_actions = dict(actions)
    new_actions[name] = Action(name, decision, end, model, "extension")
    return new_actions, name


def _unique(mapping: dict, items: Iterable, what: str, key) -> dict:
    keys = [key(item) for item in items]
    if len(keys) != len(mapping):
        dupes = sorted({k for k in keys if keys.count(k) > 1})
        raise GraphError(f"duplicate {what}s: {dupes}")
    return mapping


def _next_id(nodes: Mapping[str, Node], prefix: str) -> str:
    k = 1
    while f"{prefix}{k}" in nodes:
        k += 1
    return f"{prefix}{k}"


def _next_action_name(actions: Mapping[str, Action]) -> str:
    numbers = [int(m.group(1)) for m in (re.match(r"^s(\d+)", n) for n in actions) if m]
    return f"s{max(numbers, default=0) + 1}"


def _anomaly_fields(anomaly: Any) -> dict[str, Any]:
    if anomaly is None:
        raise GraphError("anomaly must be given to extend the graph")
    if isinstance(anomaly, Mapping):
        fields = dict(anomaly)
    else:
        fields = {
            k: getattr(anomaly, k)
            for k in ("action", "t_thresh", "modality")
            if hasattr(anomaly, k)
        }
    for key in ("t_thresh", "modality"):
        if key not in fields:
            raise GraphError(f"anomaly must carry {key!r}, got {sorted(fields)}")
    t_thresh = fields["t_thresh"]
    if isinstance(t_thresh, bool) or not isinstance(t_thresh, (int, np.integer)):
        raise GraphError(f"anomaly t_thresh must be an int step, got {t_thresh!r}")
    return fields


def _anomaly_record(anomaly: Any) -> dict[str, Any] | None:
    """The plain mapping the edit log keeps of ``anomaly``; GraphError if it cannot be saved."""
    if anomaly is None:
        return None
    if isinstance(anomaly, Mapping):
        record = dict(anomaly)
    elif hasattr(anomaly, "to_dict"):
        record = anomaly.to_dict()
    else:
        record = _anomaly_fields(anomaly)
    return check_record(record, "anomaly")
