"""The structure of a task graph: links, reachability, loops (checked at the door by
:func:`cip_bt.graph_checks.check_graph`, after the fields of every node and action).

* links: the start node has one outgoing and no incoming action; a decision state one
  or more incoming and outgoing actions; a merge node two or more incoming actions and
  one outgoing action; an end node none outgoing; every action's nodes exist;
* forward actions (``retries`` None) form no cycle, every node is reachable from the
  start along them, and every node but an end node leaves by one of them, so every
  path ends at an end node;
* back edges (``retries`` a positive int) close loops and nothing else: each leads to a
  decision state or merge node that every forward path from the start to the back
  edge passes through (it dominates the back edge's source). So every cycle runs
  through a back edge, and a compiled loop restarts a subtree that encloses the back
  edge, at most ``retries`` times per run. A cycle of forward actions alone, which
  nothing bounds, is refused;
* a decision state's or merge node's split step is at least the length of its first
  forward incoming action (the split action up to the node).

The checks only read their arguments and raise :class:`GraphError` naming the node or
action.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from cip_bt.errors import GraphError

__all__ = ["check_structure", "forward_links", "reachable", "what"]


def what(node: Any) -> str:
    """How messages name a node: "decision state 'ds1'", "merge node 'm1'"."""
    return (
        f"decision state {node.id!r}"
        if node.kind == "decision"
        else f"{node.kind} node {node.id!r}"
    )


def check_structure(nodes: Mapping[str, Any], actions: Mapping[str, Any], start: str) -> None:
    """Raise GraphError unless the nodes and actions, their fields checked, link up as a
    task graph from the start node ``start`` (see the module)."""
    leaving: dict[str, list[str]] = {n: [] for n in nodes}
    entering: dict[str, list[str]] = {n: [] for n in nodes}
    for act in actions.values():
        for end, role in ((act.source, "source"), (act.target, "target")):
            if end not in nodes:
                raise GraphError(f"action {act.name!r} has unknown {role} node {end!r}")
        leaving[act.source].append(act.name)
        entering[act.target].append(act.name)
    for node in nodes.values():
        _check_links(node, leaving[node.id], entering[node.id], actions)
        forward = [a for a in entering[node.id] if actions[a].retries is None]
        if node.kind in ("decision", "merge") and node.split_step is not None and forward:
            incoming = actions[forward[0]]
            if node.split_step < incoming.n_steps:
                raise GraphError(
                    f"{what(node)} has split_step {node.split_step}, fewer "
                    f"than the {incoming.n_steps} steps of its incoming action "
                    f"{incoming.name!r} (the split action up to the node)"
                )
    forward_leaving = forward_links(nodes, actions)
    _check_acyclic_and_reachable(nodes, actions, forward_leaving, start)
    for act in actions.values():
        if act.retries is not None:
            _check_back_edge(act, nodes, actions, forward_leaving, start)


def forward_links(nodes: Mapping[str, Any], actions: Mapping[str, Any]) -> dict[str, list[str]]:
    """For each node, the names of the forward actions (not back edges) leaving it."""
    out: dict[str, list[str]] = {n: [] for n in nodes}
    for act in actions.values():
        if act.retries is None and act.source in out:
            out[act.source].append(act.name)
    return out


def reachable(
    actions: Mapping[str, Any],
    leaving: Mapping[str, list[str]],
    start: str,
    *,
    avoid: str | None = None,
) -> set[str]:
    """The nodes reachable from ``start`` along the actions ``leaving`` lists per node,
    never entering ``avoid`` (``start`` included unless it is ``avoid``)."""
    if start == avoid:
        return set()
    seen = {start}
    todo = [start]
    while todo:
        for name in leaving[todo.pop()]:
            target = actions[name].target
            if target not in seen and target != avoid:
                seen.add(target)
                todo.append(target)
    return seen


def _check_back_edge(
    act: Any,
    nodes: Mapping[str, Any],
    actions: Mapping[str, Any],
    leaving: Mapping[str, list[str]],
    start: str,
) -> None:
    target = nodes[act.target]
    where = f"back edge {act.name!r} (retries {act.retries})"
    if target.kind not in ("decision", "merge"):
        raise GraphError(
            f"{where} leads to the {target.kind} node {target.id!r}; a back edge leads "
            "to a decision state or merge node"
        )
    if act.source not in reachable(actions, leaving, target.id):
        raise GraphError(
            f"{where} leads from {act.source!r} to {target.id!r}, which does not come "
            f"before it: a back edge leads back to an earlier node (make it a forward "
            f"action: retries None)"
        )
    if act.source in reachable(actions, leaving, start, avoid=target.id):
        raise GraphError(
            f"{where} leads to {target.id!r}, but a path from the start reaches "
            f"{act.source!r} without passing {target.id!r}; a loop must enclose its "
            "back edge"
        )


def _check_links(
    node: Any, leaving: list[str], entering: list[str], actions: Mapping[str, Any]
) -> None:
    if node.kind == "end" and leaving:
        raise GraphError(f"end node {node.id!r} has outgoing actions {leaving}")
    if node.kind != "end" and not any(actions[a].retries is None for a in leaving):
        lack = "no outgoing action" if not leaving else f"only back edges leaving it {leaving}"
        raise GraphError(
            f"{what(node)} has {lack}; every node but an end node leaves by a forward "
            "action, so every path can end"
        )
    if node.kind == "start" and entering:
        raise GraphError(f"start node {node.id!r} has incoming actions {entering}")
    if node.kind == "start" and len(leaving) != 1:
        raise GraphError(
            f"start node {node.id!r} must have exactly one outgoing action, has {leaving}"
        )
    if node.kind == "decision" and not entering:
        raise GraphError(f"decision state {node.id!r} has no incoming action")
    if node.kind == "merge" and (len(entering) < 2 or len(leaving) != 1):
        raise GraphError(
            f"merge node {node.id!r} must have two or more incoming actions and exactly "
            f"one outgoing action, has incoming {entering} and outgoing {leaving}"
        )


def _check_acyclic_and_reachable(
    nodes: Mapping[str, Any],
    actions: Mapping[str, Any],
    leaving: Mapping[str, list[str]],
    start: str,
) -> None:
    # Depth-first search along the forward actions finds cycles and unreachable nodes.
    seen: set[str] = set()
    on_path: set[str] = set()
    targets = {name: act.target for name, act in actions.items()}

    def visit(node: str) -> None:
        if node in on_path:
            raise GraphError(
                f"the task graph has a cycle through node {node!r} with no back edge "
                "(an action with a retry limit) to bound it"
            )
        if node in seen:
            return
        seen.add(node)
        on_path.add(node)
        for name in leaving[node]:
            visit(targets[name])
        on_path.discard(node)

    visit(start)
    unreachable = sorted(set(nodes) - seen)
    if unreachable:
        raise GraphError(f"nodes not reachable from the start: {unreachable}")
