"""The edits of a task graph (Sect. 4.3), as functions from node and action maps to a
:class:`Change`.

Each function checks its arguments and builds the new maps; the maps it is given are
never changed. :class:`~cip_bt.graph.TaskGraph` runs them, checks the resulting graph
and only then commits the change (a new revision and an edit-log entry), so a failed
edit leaves the graph as it was.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cip_bt.errors import GraphError
from cip_bt.graph_checks import check_compatible, check_model, check_name, check_record
from cip_bt.graph_parts import Action, Node, Position
from cip_bt.learning import ActionModel
from cip_bt.records import split_step
from cip_bt.state import POSITION, check_modality
from cip_bt.validation import check_scalar

Nodes = Mapping[str, Node]
Actions = Mapping[str, Action]


@dataclass(frozen=True)
class Change:
    """What an edit makes: the new maps, its log entry's fields, and what it returns.

    Attributes:
        nodes: the nodes after the edit.
        actions: the actions after the edit.
        kind: the edit's kind for the log ("split", "add_action", "extend", "refine").
        summary: one line for a person.
        details: the edit's arguments and results.
        result: the new decision state's id or action's name ("" for a refinement).
    """

    nodes: dict[str, Node]
    actions: dict[str, Action]
    kind: str
    summary: str
    details: dict[str, Any]
    result: str = ""


def split(nodes: Nodes, actions: Actions, action: str, t: int, *, modality: str) -> Change:
    """Split ``action`` at step ``t`` around a new decision state (Fig. 3g)."""
    new_nodes, new_actions, details = split_action(nodes, actions, action, t, modality=modality)
    summary = (
        f"split {action} at step {details['t']} into {details['head']} and "
        f"{details['tail']} around {details['decision']} ({modality})"
    )
    return Change(new_nodes, new_actions, "split", summary, details, details["decision"])


def add_action(
    nodes: Nodes, actions: Actions, decision: str, model: ActionModel, *, name: str | None
) -> Change:
    """Attach ``model`` as a new action leaving ``decision`` for the end (Fig. 3h)."""
    new_actions, name = attach_action(nodes, actions, decision, model, name=name)
    summary = f"added {name} ({model.n_steps} steps) leaving {decision}"
    details = {"decision": decision, "action": name}
    return Change(dict(nodes), new_actions, "add_action", summary, details, name)


def extend(
    nodes: Nodes,
    actions: Actions,
    action: str,
    fields: Mapping[str, Any],
    model: ActionModel,
    *,
    alpha: float,
    consecutive: int,
    name: str | None,
) -> Change:
    """Graph extension (Eq. 5): split at ``t_alpha = t_thresh + alpha * e`` on the
    anomaly's modality and attach ``model``; ``fields`` are :func:`anomaly_fields`'."""
    if fields.get("action") not in (None, action):
        raise GraphError(f"anomaly was sensed in action {fields['action']!r}, not in {action!r}")
    try:
        t_alpha = split_step(fields["t_thresh"], consecutive=consecutive, alpha=alpha)
    except ValueError as exc:
        raise GraphError(str(exc)) from None
    new_nodes, new_actions, details = split_action(
        nodes, actions, action, t_alpha, modality=fields["modality"]
    )
    decision = details["decision"]
    new_actions, new = attach_action(new_nodes, new_actions, decision, model, name=name)
    details.update({"action": new, "alpha": alpha})
    summary = (
        f"extended at {action} step {t_alpha}: {details['head']} -> {decision} "
        f"({fields['modality']}) -> {details['tail']} | {new}"
    )
    return Change(new_nodes, new_actions, "extend", summary, details, decision)


def refine(nodes: Nodes, actions: Actions, current: Action, trial: np.ndarray) -> Change:
    """Re-encode the action ``current`` with one more trial (action refinement)."""
    model = current.model.refine(trial)
    new_actions = dict(actions)
    new_actions[current.name] = replace(current, model=model, origin="refinement")
    summary = (
        f"refined {current.name} with a trial of {len(trial)} samples "
        f"({len(model.trials)} trials now)"
    )
    details = {"action": current.name, "n_trials": len(model.trials)}
    return Change(dict(nodes), new_actions, "refine", summary, details)


def split_action(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    action: str,
    t: int,
    *,
    modality: str,
) -> tuple[dict[str, Node], dict[str, Action], dict[str, Any]]:
    """New node and action maps with ``action`` split at ``t``, and the details (split,
    t, head, tail, decision, modality). TypeError for a ``t`` that is not an int;
    GraphError for an unknown action, ``t`` outside (0, N), a bad modality, taken names.
    """
    if action not in actions:
        raise GraphError(f"unknown action {action!r}; the graph has {sorted(actions)}")
    current = actions[action]
    try:
        check_modality(modality)
    except ValueError as exc:
        raise GraphError(str(exc)) from None
    check_scalar(t, "t", int)
    t = int(t)
    if not 0 < t < current.n_steps:
        raise GraphError(f"t must be in (0, {current.n_steps}) to split {action}, got {t}")
    head_name, tail_name = f"{action}A", f"{action}B"
    for taken in (head_name, tail_name):
        if taken in actions:
            raise GraphError(f"cannot split {action}: an action {taken!r} exists")
    head, tail = current.model.split(t)
    decision = _next_id(nodes, "ds")
    x, y, z = (float(v) for v in current.model.mean[t, POSITION])
    position: Position = (x, y, z)
    new_nodes = dict(nodes)
    new_nodes[decision] = Node(
        id=decision,
        kind="decision",
        modality=modality,
        split_action=action,
        split_step=t,
        position=position,
    )
    new_actions: dict[str, Action] = {}
    for name, act in actions.items():  # the parts take the split action's place
        if name != action:
            new_actions[name] = act
            continue
        new_actions[head_name] = Action(head_name, act.source, decision, head, "split")
        new_actions[tail_name] = Action(tail_name, decision, act.target, tail, "split")
    details: dict[str, Any] = {
        "split": action,
        "t": t,
        "head": head_name,
        "tail": tail_name,
        "decision": decision,
        "modality": modality,
    }
    return new_nodes, new_actions, details


def attach_action(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    decision: str,
    model: ActionModel,
    *,
    name: str | None,
) -> tuple[dict[str, Action], str]:
    """A new action map with ``model`` leaving ``decision`` for the end state, and the
    new action's name (``s<k>``, the next free number, by default). GraphError for an
    unknown or non-decision node, a bad model (not the graph's sample rate or noise
    floor), or a taken or bad name.
    """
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


def anomaly_fields(anomaly: Any) -> dict[str, Any]:
    """``action`` (if known), ``t_thresh`` and ``modality`` of an anomaly or its mapping.

    Raises:
        GraphError: no anomaly, a field missing, or a ``t_thresh`` that is not an int.
    """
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
    try:
        check_scalar(fields["t_thresh"], "anomaly t_thresh", int)
    except TypeError as exc:
        raise GraphError(str(exc)) from None
    return fields


def anomaly_record(anomaly: Any) -> dict[str, Any] | None:
    """The plain mapping the edit log keeps of ``anomaly``; GraphError if it cannot be saved."""
    if anomaly is None:
        return None
    if isinstance(anomaly, Mapping):
        record = dict(anomaly)
    elif hasattr(anomaly, "to_dict"):
        record = anomaly.to_dict()
    else:
        record = anomaly_fields(anomaly)
    return check_record(record, "anomaly")


def _next_id(nodes: Mapping[str, Node], prefix: str) -> str:
    k = 1
    while f"{prefix}{k}" in nodes:
        k += 1
    return f"{prefix}{k}"


def _next_action_name(actions: Mapping[str, Action]) -> str:
    numbers = [int(m.group(1)) for m in (re.match(r"^s(\d+)", n) for n in actions) if m]
    return f"s{max(numbers, default=0) + 1}"
