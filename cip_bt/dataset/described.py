"""The task graph a demonstration file describes (``data.attrs['graph']``), checked.

The description is JSON from a file, so every field is checked for its type and every
reference for its target before anything walks it: the nodes and actions are lists of
objects, names are text, each action's ``source`` and ``target`` name a node, there is
one start node and an action leaves it, and each action has demos in the file. What
the task graph itself requires beyond that (its invariants) is checked when the graph
is built (:meth:`~cip_bt.dataset.Recording.to_graph`).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from cip_bt.errors import DatasetError


def check_description(described: dict[str, Any], where: str, demo_actions: Iterable[str]) -> None:
    """Refuse a description of the wrong shape, with DatasetError naming the field.

    Args:
        described: the parsed ``graph`` attribute.
        where: the file and attribute, for messages.
        demo_actions: the actions the file's demos are trials of.
    """
    _field(described, "name", str, where)
    revision = _field(described, "revision", int, where)
    if isinstance(revision, bool) or revision < 0:
        raise DatasetError(f"{where}.revision: expected an integer >= 0, got {revision!r}")
    _field(described, "parameters", dict, where)
    nodes = _entries(described, "nodes", where, ("id", "kind"))
    actions = _entries(described, "actions", where, ("name", "source", "target"))
    kinds = {node["id"]: node["kind"] for node in nodes}
    for index, node in enumerate(nodes):
        split = node.get("split_action")
        if split is not None and not isinstance(split, str):
            raise DatasetError(f"{where}.nodes[{index}].split_action: expected text, got {split!r}")
    starts = [node_id for node_id, kind in kinds.items() if kind == "start"]
    if len(starts) != 1:
        raise DatasetError(f"{where}.nodes: expected exactly one start node, found {starts}")
    for index, action in enumerate(actions):
        for role in ("source", "target"):
            if action[role] not in kinds:
                raise DatasetError(
                    f"{where}.actions[{index}].{role}: dangling node id {action[role]!r} "
                    f"(nodes are {sorted(kinds)})"
                )
        demos = action.get("demos", [])
        if not isinstance(demos, list) or not all(isinstance(d, str) for d in demos):
            raise DatasetError(f"{where}.actions[{index}].demos: expected a list of demo names")
    if not any(action["source"] == starts[0] for action in actions):
        raise DatasetError(f"{where}: no action leaves the start node {starts[0]!r}")
    recorded = set(demo_actions)
    for index, action in enumerate(actions):
        if action["name"] not in recorded:
            raise DatasetError(
                f"{where}.actions[{index}]: action {action['name']!r} has no demos in the file"
            )


def check_edits(edits: list[Any], where: str) -> None:
    """Refuse an edit log whose entries are not JSON objects."""
    for index, edit in enumerate(edits):
        if not isinstance(edit, dict):
            raise DatasetError(f"{where}[{index}]: expected an object, got {type(edit).__name__}")


def _field(described: dict[str, Any], key: str, kind: type, where: str) -> Any:
    if key not in described:
        raise DatasetError(f"{where}: missing field {key!r}")
    value = described[key]
    if not isinstance(value, kind):
        raise DatasetError(
            f"{where}.{key}: expected {kind.__name__}, got {type(value).__name__}"
        )
    return value


def _entries(described: dict[str, Any], key: str, where: str, texts: tuple[str, ...]) -> list:
    entries = _field(described, key, list, where)
    seen: set[str] = set()
    for index, entry in enumerate(entries):
        here = f"{where}.{key}[{index}]"
        if not isinstance(entry, dict):
            raise DatasetError(f"{here}: expected an object, got {type(entry).__name__}")
        for text in texts:
            if not isinstance(entry.get(text), str):
                raise DatasetError(f"{here}.{text}: expected text, got {entry.get(text)!r}"[:300])
        if entry[texts[0]] in seen:
            raise DatasetError(f"{here}.{texts[0]}: {entry[texts[0]]!r} appears twice")
        seen.add(entry[texts[0]])
    return entries
