"""The graph edits' steps, as functions that return new node and action maps.

:class:`~cip_bt.graph.TaskGraph` composes them into its edits (split, add an action,
extend, refine) and commits the result only once every check has passed; the maps
given here are never changed, so a failed edit leaves the graph as it was.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from cip_bt.errors import GraphError
from cip_bt.graph_checks import check_compatible, check_model, check_name, check_record
from cip_bt.graph_parts import Action, Node, Position
from cip_bt.learning import ActionModel
from cip_bt.state import POSITION, check_modality
from cip_bt.validation import check_scalar


def split_action(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    action: str,
    t: int,
    *,
    modality: str,
) -> tuple[dict[str, Node], dict[str, Action], dict[str, Any]]:
    """New node and action maps with ``action`` split at ``t``; the inputs stay as they are.

    Returns:
        The nodes, the actions and the edit's details (``split``, ``t``, ``head``,
        ``tail``, ``decision``, ``modality``).

    Raises:
        TypeError: ``t`` is not an int.
        GraphError: unknown action, ``t`` outside (0, N), a bad modality, or the
            names of the parts taken.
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


def attach_action(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    decision: str,
    model: ActionModel,
    *,
    name: str | None,
) -> tuple[dict[str, Action], str]:
    """A new action map with ``model`` leaving ``decision`` for the end state.

    Returns:
        The actions and the new action's name (``s<k>``, the next free number, by
        default).

    Raises:
        GraphError: an unknown or non-decision node, a bad model (not the graph's
            sample rate or noise floor) or a taken or bad name.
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
