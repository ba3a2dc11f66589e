"""The bytes of a saved graph: its parts as ``graph.yaml`` text and an arrays file, and back.

:mod:`cip_bt.graph.files` puts these bytes into a folder and reads them from it. Encoding
is deterministic (sorted content for the checksum, fixed archive timestamps), so the
same graph gives the same bytes. Decoding checks everything against the document and
the arrays: the arrays file's checksum, each model's arrays (exactly what it saves
again; derived values what its data give, :mod:`cip_bt.learning.derived`), the summary
fields of each action in ``graph.yaml`` against its model, and the graph's invariants.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from cip_bt.errors import GraphError, GraphFileError
from cip_bt.graph.archive import read_arrays, write_arrays
from cip_bt.graph.invariants import check_parts, graph_layout
from cip_bt.graph.limits import GraphLimits
from cip_bt.graph.parts import Action, GraphParts, model_summary
from cip_bt.graph.schema import SCHEMA_VERSION, Document, document_sha256
from cip_bt.learning import ActionModel
from cip_bt.learning.derived import derived_disagreement
from cip_bt.records import plain

__all__ = ["Encoded", "decode_graph", "document_text", "encode_graph", "graph_arrays"]


@dataclass(frozen=True)
class Encoded:
    """A graph as the bytes of its two files."""

    text: bytes
    models_file: str
    models: bytes


def encode_graph(graph: GraphParts) -> Encoded:
    """The schema 5 files of ``graph`` (assumed checked: see ``check_parts``)."""
    models = write_arrays(graph_arrays(graph))
    digest = hashlib.sha256(models).hexdigest()
    return Encoded(document_text(graph, models), f"models-{digest[:16]}.npz", models)


def graph_arrays(graph: GraphParts) -> dict[str, np.ndarray]:
    """Every array of every action's model, keyed ``<action>/<key>``."""
    return {
        f"{action.name}/{key}": np.asarray(value)
        for action in graph.actions
        for key, value in action.model.to_arrays().items()
    }


def document_text(graph: GraphParts, models: bytes) -> bytes:
    """The graph.yaml of ``graph`` whose arrays file holds ``models``."""
    digest = hashlib.sha256(models).hexdigest()
    body = plain(
        {
            "name": graph.name,
            "revision": graph.revision,
            "parameters": {k: float(v) for k, v in (graph.parameters or {}).items()},
            "state": graph_layout(graph.actions).to_dict(),
            "models_file": f"models-{digest[:16]}.npz",
            "models_sha256": digest,
            "nodes": [n.to_dict() for n in graph.nodes],
            "actions": [{**a.to_dict(), **model_summary(a.model)} for a in graph.actions],
            "edits": [e.to_dict() for e in graph.edits],
        }
    )
    document = {"schema_version": SCHEMA_VERSION, "sha256": "", **body}
    document["sha256"] = document_sha256(document)
    # No line folding: every scalar stays on one line and reads back unchanged.
    text = yaml.safe_dump(document, sort_keys=False, allow_unicode=True, width=2**16)
    return text.encode("utf-8")


def decode_graph(
    document: Document, models: bytes, label: str, *, limits: GraphLimits
) -> GraphParts:
    """The checked parts (``check_parts``) of a checked document and the bytes of its
    arrays file ``label``, read within ``limits``."""
    if hashlib.sha256(models).hexdigest() != document.models_sha256:
        raise GraphFileError(
            f"{label}: checksum differs from models_sha256 in {document.label}; "
            "the two files do not belong together"
        )
    grouped: dict[str, dict[str, np.ndarray]] = {}
    for key, value in read_arrays(models, label, limits=limits).items():
        action, _, part = key.partition("/")
        grouped.setdefault(action, {})[part] = value
    actions = []
    for entry in document.actions:
        name = entry["name"]
        own = grouped.pop(name, None)
        if not own:
            raise GraphFileError(f"{label}: no arrays for action {name!r} (keys {name}/*)")
        model = _model(own, name, label)
        if model.layout != document.layout:
            raise GraphFileError(
                f"{label}: action {name!r}: its arrays hold the {model.layout.describe()} "
                f"state; {document.label} says {document.layout.describe()}"
            )
        _agree(entry, model, document.label)
        actions.append(Action.from_dict(entry, model))
    if grouped:
        extra = sorted(grouped)[0]
        raise GraphFileError(f"{label}: arrays {extra}/*: no action {extra!r} in {document.label}")
    parts = GraphParts(
        document.nodes,
        actions,
        name=document.name,
        parameters=document.parameters,
        revision=document.revision,
        edits=document.edits,
    )
    try:
        return check_parts(parts)
    except GraphError as exc:
        raise GraphFileError(f"{document.label}: {exc}") from None


def _model(own: dict[str, np.ndarray], name: str, label: str) -> ActionModel:
    """The model of one action; its arrays must be exactly what it saves again."""
    try:
        model = ActionModel.from_arrays(own)
    except ValueError as exc:
        raise GraphFileError(f"{label}: action {name!r}: {exc}") from None
    again = model.to_arrays()
    for key, value in own.items():
        if key not in again:
            raise GraphFileError(
                f"{label}: array {name}/{key}: unknown (a model has {', '.join(again)})"
            )
        expected = again[key]
        if value.dtype != expected.dtype or value.shape != expected.shape:
            raise GraphFileError(
                f"{label}: array {name}/{key}: {value.dtype} {value.shape}, expected "
                f"{expected.dtype} {expected.shape}"
            )
        if value.tobytes() != expected.tobytes():
            raise GraphFileError(f"{label}: array {name}/{key}: does not load as saved")
    disagreement = derived_disagreement(model)
    if disagreement is not None:
        raise GraphFileError(
            f"{label}: action {name!r}: {disagreement} (derived on load; the file was "
            "changed after it was saved, or damaged)"
        )
    return model


def _agree(entry: Mapping[str, Any], model: ActionModel, label: str) -> None:
    """The action's summary fields in graph.yaml must be those of its model."""
    where = entry["where"]
    for key, value in model_summary(model).items():
        if key not in entry:
            # schemas before 4 do not name the rule: it is the one the arrays were made
            # with, and the next save writes it
            continue
        if entry[key] != value:
            raise GraphFileError(
                f"{label}: {where}.{key}: {entry[key]} disagrees with the model's {value} "
                "(learned values; change them by editing the graph, not the file)"
            )
