"""Save and load task graphs: ``graph.yaml`` for the structure, ``models.npz`` for arrays.

``graph.yaml`` holds the schema version, the task's name, parameters and revision, the
nodes, the actions with their metadata, the edit log and the SHA-256 of
``models.npz``. ``models.npz`` holds every array of every action's model under
``<action>/<key>`` and is loaded with ``allow_pickle=False``.

Each file is written to a temporary file in the same folder and renamed into place,
models first; the checksum in ``graph.yaml`` catches a pair that does not belong
together. Loading validates everything and raises :class:`GraphFileError` naming the
file and the field.
"""

from __future__ import annotations

import hashlib
import io
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cip_bt.graph import NODE_KINDS, Action, Edit, GraphError, Node, TaskGraph
from cip_bt.learning import ActionModel
from cip_bt.records import plain

SCHEMA_VERSION = 1
"""The version of the graph.yaml layout this code writes and reads."""

GRAPH_FILE = "graph.yaml"
MODELS_FILE = "models.npz"


class GraphFileError(ValueError):
    """A saved graph that cannot be loaded; the message names the file and the field."""


def save_graph(graph: TaskGraph, folder: str | Path) -> Path:
    """Write ``graph`` into ``folder`` (created if needed) and return the folder."""
    graph.validate()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    for action in graph.actions.values():
        for key, value in action.model.to_arrays().items():
            arrays[f"{action.name}/{key}"] = np.asarray(value)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    models = buffer.getvalue()
    document = {
        "schema_version": SCHEMA_VERSION,
        "name": graph.name,
        "revision": graph.revision,
        "parameters": {k: float(v) for k, v in graph.parameters.items()},
        "models_sha256": hashlib.sha256(models).hexdigest(),
        "nodes": [n.to_dict() for n in graph.nodes.values()],
        "actions": [_action_dict(a) for a in graph.actions.values()],
        "edits": [_edit_dict(e) for e in graph.edits],
    }
    text = yaml.safe_dump(plain(document), sort_keys=False, allow_unicode=True)
    _atomic_write(folder / MODELS_FILE, models)
    _atomic_write(folder / GRAPH_FILE, text.encode("utf-8"))
    return folder


def load_graph(folder: str | Path) -> TaskGraph:
    """Read a graph written by :func:`save_graph`.

    Raises:
        GraphFileError: a missing folder or file, YAML that does not parse, an unknown
            schema version or node kind, dangling node ids, missing arrays or arrays of
            the wrong shape, a checksum mismatch, or a graph that does not validate.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise GraphFileError(f"{folder}: no such graph folder")
    graph_path, models_path = folder / GRAPH_FILE, folder / MODELS_FILE
    for path in (graph_path, models_path):
        if not path.is_file():
            raise GraphFileError(
                f"{path}: missing (a saved graph has {GRAPH_FILE} and {MODELS_FILE})"
            )
    try:
        document = yaml.safe_load(graph_path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise GraphFileError(f"{graph_path}: not valid YAML ({exc})") from None
    reader = _Reader(graph_path, document)
    version = reader.field(document, "schema_version", int)
    if version != SCHEMA_VERSION:
        raise GraphFileError(
            f"{graph_path}: schema_version {version} is not known "
            f"(this cip_bt reads {SCHEMA_VERSION})"
        )
    models = models_path.read_bytes()
    expected = reader.field(document, "models_sha256", str)
    if hashlib.sha256(models).hexdigest() != expected:
        raise GraphFileError(
            f"{models_path}: checksum differs from models_sha256 in {GRAPH_FILE}; "
            "the two files do not belong together"
        )
    try:
        with np.load(io.BytesIO(models), allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
    except (ValueError, OSError) as exc:
        raise GraphFileError(f"{models_path}: cannot be read ({exc})") from None
    nodes = [reader.node(i, item) for i, item in enumerate(reader.field(document, "nodes", list))]
    known = {n.id for n in nodes}
    actions = [
        reader.action(i, item, known, arrays, models_path)
        for i, item in enumerate(reader.field(document, "actions", list))
    ]
    edits = [reader.edit(i, item) for i, item in enumerate(document.get("edits") or [])]
    try:
        return TaskGraph(
            nodes,
            actions,
            name=reader.field(document, "name", str),
            parameters=reader.field(document, "parameters", dict),
            revision=reader.field(document, "revision", int),
            edits=edits,
        )
    except GraphError as exc:
        raise GraphFileError(f"{graph_path}: {exc}") from None


class _Reader:
    """Field access with errors that name the file and the field."""

    def __init__(self, path: Path, document: Any) -> None:
        self.path = path
        if not isinstance(document, dict):
            raise GraphFileError(f"{path}: expected a mapping at the top level")

    def fail(self, where: str, message: str) -> GraphFileError:
        return GraphFileError(f"{self.path}: {where}: {message}")

    def field(self, mapping: Mapping, key: str, kind: type, where: str = "") -> Any:
        label = f"{where}.{key}" if where else key
        if key not in mapping:
            raise self.fail(label, "missing")
        value = mapping[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise self.fail(label, f"expected {kind.__name__}, got {type(value).__name__}")
        return value

    def node(self, index: int, item: Any) -> Node:
        where = f"nodes[{index}]"
        if not isinstance(item, dict):
            raise self.fail(where, "expected a mapping")
        kind = self.field(item, "kind", str, where)
        if kind not in NODE_KINDS:
            raise self.fail(
                f"{where}.kind",
                f"unknown node kind {kind!r} (expected one of {', '.join(NODE_KINDS)})",
            )
        position = item.get("position")
        if position is not None:
            if not (isinstance(position, list) and len(position) == 3):
                raise self.fail(f"{where}.position", "expected a list of 3 numbers")
            position = tuple(float(v) for v in position)
        return Node(
            id=self.field(item, "id", str, where),
            kind=kind,
            modality=item.get("modality"),
            split_action=item.get("split_action"),
            split_step=item.get("split_step"),
            position=position,
        )

    def action(
        self,
        index: int,
        item: Any,
        known: set[str],
        arrays: Mapping[str, np.ndarray],
        models_path: Path,
    ) -> Action:
        where = f"actions[{index}]"
        if not isinstance(item, dict):
            raise self.fail(where, "expected a mapping")
        name = self.field(item, "name", str, where)
        for role in ("source", "target"):
            ref = self.field(item, role, str, where)
            if ref not in known:
                raise self.fail(
                    f"{where}.{role}", f"dangling node id {ref!r} (nodes are {sorted(known)})"
                )
        prefix = f"{name}/"
        own = {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
        if not own:
            raise GraphFileError(
                f"{models_path}: no arrays for action {name!r} (expected keys {prefix}*)"
            )
        try:
            model = ActionModel.from_arrays(own)
        except ValueError as exc:
            raise GraphFileError(f"{models_path}: action {name!r}: {exc}") from None
        steps = item.get("n_steps")
        if steps is not None and steps != model.n_steps:
            raise self.fail(
                f"{where}.n_steps", f"{steps} disagrees with the model's {model.n_steps} steps"
            )
        return Action(
            name=name,
            source=item["source"],
            target=item["target"],
            model=model,
            origin=str(item.get("origin", "demonstration")),
        )

    def edit(self, index: int, item: Any) -> Edit:
        where = f"edits[{index}]"
        if not isinstance(item, dict):
            raise self.fail(where, "expected a mapping")
        return Edit(
            revision=self.field(item, "revision", int, where),
            kind=self.field(item, "kind", str, where),
            summary=str(item.get("summary", "")),
            details=dict(item.get("details") or {}),
            anomaly=item.get("anomaly"),
        )


def _action_dict(action: Action) -> dict[str, Any]:
    model = action.model
    return {
        "name": action.name,
        "source": action.source,
        "target": action.target,
        "origin": action.origin,
        "n_steps": int(model.n_steps),
        "n_trials": len(model.trials),
        "duration_s": round(action.duration, 3),
        "thresholds": {k: float(v) for k, v in model.thresholds.items()},
    }


def _edit_dict(edit: Edit) -> dict[str, Any]:
    return {
        "revision": edit.revision,
        "kind": edit.kind,
        "summary": edit.summary,
        "details": edit.details,
        "anomaly": edit.anomaly,
    }


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        # mkstemp makes the file private; a saved graph gets the usual permissions.
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
