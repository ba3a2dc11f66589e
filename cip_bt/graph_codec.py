"""The bytes of a saved task graph: writing graph.yaml and the arrays file, and reading
a graph's parts back from them (see :mod:`cip_bt.graph_schema` for the fields).

Writing is deterministic: the same graph gives the same bytes (the arrays archive has
fixed member timestamps), so the arrays file can be named by its own checksum. The
arrays file is an ``.npz`` archive with one ``<action>/<key>.npy`` member per array of
:meth:`ActionModel.to_arrays`. Reading it never unpickles and never trusts a header: a
member's size must match its header before an array is made, only float64 and integer
arrays are accepted, and every model's arrays must be exactly what it saves again.
"""

from __future__ import annotations

import hashlib
import io
import lzma
import math
import struct
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from cip_bt.errors import GraphError, GraphFileError
from cip_bt.graph_checks import check_parts
from cip_bt.graph_parts import Action, GraphParts, model_summary
from cip_bt.graph_schema import SCHEMA_VERSION, Document, document_sha256, one_line
from cip_bt.learning import ActionModel
from cip_bt.records import plain

_EPOCH = (1980, 1, 1, 0, 0, 0)
_DTYPES = (np.dtype(np.float64), np.dtype(np.int64), np.dtype(np.int32))
# What reading a damaged archive can raise, from zipfile, zlib, lzma, bz2 and numpy.
_ARCHIVE_ERRORS = (
    zipfile.BadZipFile,
    zlib.error,
    lzma.LZMAError,
    struct.error,
    EOFError,
    ValueError,
    OSError,
    KeyError,
    TypeError,
    IndexError,
    NotImplementedError,
    RuntimeError,
    OverflowError,
)


@dataclass(frozen=True)
class Encoded:
    """A graph as the bytes of its two files."""

    text: bytes
    models_file: str
    models: bytes


def encode_graph(graph: GraphParts) -> Encoded:
    """The schema 4 files of ``graph`` (assumed checked: see ``check_parts``)."""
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


def write_arrays(arrays: Mapping[str, np.ndarray]) -> bytes:
    """An ``.npz`` archive of ``arrays``, compressed, with fixed member timestamps."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for key, value in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            with archive.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asarray(value), allow_pickle=False)
    return buffer.getvalue()


def read_arrays(data: bytes, label: str) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` archive; GraphFileError naming the file and the array."""
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        infos = archive.infolist()
    except _ARCHIVE_ERRORS as exc:
        raise GraphFileError(f"{label}: not a readable .npz archive ({one_line(exc)})") from None
    arrays: dict[str, np.ndarray] = {}
    with archive:
        for info in infos:
            key = info.filename.removesuffix(".npy")
            if key == info.filename or key in arrays:
                reason = "not an .npy member" if key == info.filename else "a second copy"
                raise GraphFileError(f"{label}: member {info.filename!r}: {reason}")
            try:
                arrays[key] = _read_npy(archive.read(info))
            except _ARCHIVE_ERRORS as exc:
                raise GraphFileError(
                    f"{label}: array {key!r}: cannot be read ({one_line(exc)})"
                ) from None
    return arrays


def decode_graph(document: Document, models: bytes, label: str) -> GraphParts:
    """The checked parts (``check_parts``) of a checked document and the bytes of its
    arrays file ``label``."""
    if hashlib.sha256(models).hexdigest() != document.models_sha256:
        raise GraphFileError(
            f"{label}: checksum differs from models_sha256 in {document.label}; "
            "the two files do not belong together"
        )
    grouped: dict[str, dict[str, np.ndarray]] = {}
    for key, value in read_arrays(models, label).items():
        action, _, part = key.partition("/")
        grouped.setdefault(action, {})[part] = value
    actions = []
    for entry in document.actions:
        name = entry["name"]
        own = grouped.pop(name, None)
        if not own:
            raise GraphFileError(f"{label}: no arrays for action {name!r} (keys {name}/*)")
        model = _model(own, name, label)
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


def _read_npy(raw: bytes) -> np.ndarray:
    """One ``.npy`` member, its header checked against its size before anything is made."""
    stream = io.BytesIO(raw)
    version = np.lib.format.read_magic(stream)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(stream)
    elif version == (2, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(stream)
    else:
        raise ValueError(f".npy format version {version} is not supported")
    if dtype not in _DTYPES:
        raise ValueError(f"dtype {dtype} (expected float64 or an integer)")
    if any(n < 0 for n in shape):
        raise ValueError(f"shape {shape} has a negative size")
    count, offset = math.prod(shape), stream.tell()
    if count * dtype.itemsize != len(raw) - offset:
        raise ValueError(f"{len(raw) - offset} bytes of data for shape {shape} of {dtype}")
    flat = np.frombuffer(raw, dtype=dtype, count=count, offset=offset)
    return flat.reshape(shape, order="F" if fortran else "C").copy(order="C")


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
