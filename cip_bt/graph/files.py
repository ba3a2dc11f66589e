"""A saved task graph's folder: ``graph.yaml`` and the arrays file it names.

:meth:`TaskGraph.save <cip_bt.graph.TaskGraph.save>` and :meth:`TaskGraph.load
<cip_bt.graph.TaskGraph.load>` write and read graphs through :func:`write_graph` and
:func:`read_graph`, which speak a graph's parts (:class:`~cip_bt.graph.GraphParts`) and
so sit below the graph.

**Layout** (schema 5; :mod:`cip_bt.graph.schema` has the fields). ``graph.yaml`` is the
manifest: the structure, its models' state layout, the edit log, the name
``models-<hash>.npz`` of its arrays file
and that file's SHA-256, and a SHA-256 of its own content. The arrays file is an
``.npz`` archive with one ``<action>/<key>.npy`` member per array of
:meth:`ActionModel.to_arrays <cip_bt.learning.ActionModel.to_arrays>`. Writing is
deterministic: the same graph gives the same bytes (the archive has fixed member
timestamps), so the arrays file can be named by its own checksum.

**One save is one atomic step.** The new arrays file is written under its own versioned
name (through a temporary file, fsynced, :mod:`cip_bt.atomic`), then the new
``graph.yaml`` is written to a temporary file and fsynced, the folder is fsynced, and
one rename puts the new ``graph.yaml`` in place; the folder is fsynced again. Until that
rename the folder holds the old graph, complete; after it, the new one. Only then are
the arrays files that no ``graph.yaml`` names any more removed. Temporary files a killed
save left behind (``.graph.yaml.*.tmp``, ``.models*.tmp``) are removed by the next save,
and by the next load when no save is running. A save locks the folder (``flock``)
against other saves and against loads that would read a half-removed old version; loads
share the lock. Before it writes anything, a save encodes the graph, loads the bytes
back with the loader's checks and compares: a graph that saves, loads, and loads equal.

**Reading** never unpickles and never trusts a header: a member's size must match its
header before an array is made, only float64 and integer arrays are accepted, and every
model's arrays must be exactly what it saves again. Loading raises
:class:`~cip_bt.errors.GraphFileError` naming the file and the field for anything that
is not a graph this code would have saved.

**Migration.** Schema 1 to 3 folders (``graph.yaml`` with ``schema_version: 1`` and
``models.npz``, or ``schema_version: 2`` or ``3``, as written by earlier versions) load
unchanged; the migration is a save: ``TaskGraph.load(folder).save(folder)`` rewrites a
folder as schema 5 (and removes a schema 1 folder's ``models.npz``).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import lzma
import math
import os
import re
import struct
import warnings
import zipfile
import zlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cip_bt.atomic import fsync_folder, write_atomically
from cip_bt.errors import GraphError, GraphFileError, GraphFileWarning
from cip_bt.graph.invariants import check_parts, graph_layout
from cip_bt.graph.parts import Action, GraphParts, model_summary
from cip_bt.graph.schema import (
    MODELS_FILE,
    MODELS_FILE_V1,
    SCHEMA_VERSION,
    Document,
    document_sha256,
    one_line,
    parse_document,
)
from cip_bt.learning import ActionModel
from cip_bt.records import plain

try:
    import fcntl
except ImportError:  # not POSIX: no folder locks
    fcntl = None  # type: ignore[assignment]

__all__ = ["GRAPH_FILE", "SCHEMA_VERSION", "read_graph", "saved_files", "write_graph"]

GRAPH_FILE = "graph.yaml"
"""The manifest of a saved graph; it names the arrays file."""

_TEMPORARY = re.compile(r"^\.(graph\.yaml|models[-0-9a-f]*\.npz)\..*\.tmp$")


def write_graph(graph: GraphParts, folder: str | Path) -> Path:
    """Write the graph of ``graph``'s parts into ``folder`` (created if needed) in one
    atomic step.

    Returns:
        The folder.

    Raises:
        GraphError: the parts do not make a valid graph, or would not load back equal;
            nothing is written.
        OSError: the files cannot be written; the folder keeps the previous graph.
    """
    # The door's checks again, in case fields were changed in place.
    checked = check_parts(graph)
    encoded = encode_graph(checked)
    _verify(checked, encoded)
    folder = Path(folder)
    _make_folder(folder)
    with _locked(folder, exclusive=True) as lock:
        _remove_temporaries(folder)
        write_atomically(folder / encoded.models_file, encoded.models)
        write_atomically(folder / GRAPH_FILE, encoded.text, before_rename=lock.sync)
        lock.sync()
        _remove_unnamed_arrays(folder, keep=encoded.models_file)
    return folder


def read_graph(folder: str | Path) -> GraphParts:
    """The checked parts of a graph written by :func:`write_graph` (schema 5, or schemas 1
    to 4 of old folders).

    Raises:
        GraphFileError: a missing folder or file; bytes that are not UTF-8 YAML; an
            unknown schema version, key, node kind, origin or modality; a field of the
            wrong type or out of range; dangling node ids; a content checksum that does
            not match (see :mod:`cip_bt.graph.schema` for accepting a hand edit); an
            arrays file that is missing, does not match its checksum, cannot be read or
            holds wrong, missing or extra arrays; or a graph that does not validate.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise GraphFileError(f"{folder}: no such graph folder")
    graph_path = folder / GRAPH_FILE
    with _locked(folder, exclusive=False):
        if not graph_path.is_file():
            raise GraphFileError(
                f"{graph_path}: missing (a saved graph has {GRAPH_FILE} and the arrays "
                "file it names)"
            )
        document = parse_document(_read(graph_path), str(graph_path))
        models_path = folder / document.models_file
        if not models_path.is_file():
            raise GraphFileError(
                f"{models_path}: missing ({GRAPH_FILE} names it as its arrays file)"
            )
        models = _read(models_path)
    return decode_graph(document, models, str(models_path))


def saved_files(folder: str | Path) -> list[Path]:
    """The files of the graph saved in ``folder``: graph.yaml and the arrays file it names.

    Raises:
        GraphFileError: no graph.yaml, or one that does not pass the loader's checks.
    """
    graph_path = Path(folder) / GRAPH_FILE
    if not graph_path.is_file():
        raise GraphFileError(f"{graph_path}: missing")
    document = parse_document(_read(graph_path), str(graph_path))
    return [graph_path, graph_path.parent / document.models_file]


def _verify(graph: GraphParts, encoded: Encoded) -> None:
    """Load the encoded bytes back and compare, before anything is written."""
    label = f"{graph.name!r} as {GRAPH_FILE}"
    try:
        document = parse_document(encoded.text, label)
        loaded = decode_graph(document, encoded.models, f"{graph.name!r} as {encoded.models_file}")
    except GraphFileError as exc:
        raise GraphError(f"cannot save: {exc}") from None
    if document_text(loaded, encoded.models) != encoded.text:
        raise GraphError(f"cannot save {graph.name!r}: {GRAPH_FILE} would not load back equal")
    again = graph_arrays(loaded)
    for key, value in graph_arrays(graph).items():
        other = again[key]
        if (other.dtype, other.shape, other.tobytes()) != (
            value.dtype,
            value.shape,
            value.tobytes(),
        ):
            raise GraphError(f"cannot save {graph.name!r}: array {key} would not load back equal")


class _Lock:
    """A folder's file descriptor, locked with ``flock``, and fsync of the folder."""

    def __init__(self, fd: int | None) -> None:
        self.fd = fd

    def sync(self) -> None:
        """Make the folder's entries (creations, renames) durable."""
        if self.fd is not None:
            os.fsync(self.fd)


@contextlib.contextmanager
def _locked(folder: Path, *, exclusive: bool) -> Iterator[_Lock]:
    """Hold ``folder`` locked: exclusively for a save, shared for a load.

    A load that finds no save running removes stale temporaries first. Without POSIX
    folder descriptors (or without read access to the folder) nothing is locked.
    """
    if os.name != "posix":
        yield _Lock(None)
        return
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        if exclusive:
            raise
        yield _Lock(None)
        return
    try:
        if fcntl is not None:
            if exclusive:
                fcntl.flock(fd, fcntl.LOCK_EX)
            else:
                _lock_shared(fd, folder)
        yield _Lock(fd)
    finally:
        os.close(fd)  # releases the lock


def _lock_shared(fd: int, folder: Path) -> None:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:  # a save is running: its temporaries are not stale
        pass
    else:
        if os.access(folder, os.W_OK):
            _remove_temporaries(folder)
    fcntl.flock(fd, fcntl.LOCK_SH)


def _make_folder(folder: Path) -> None:
    if folder.is_dir():
        return
    folder.mkdir(parents=True, exist_ok=True)
    fsync_folder(folder.parent)  # the new folder's own entry, in its parent


def _remove_temporaries(folder: Path) -> None:
    for path in folder.iterdir():
        if _TEMPORARY.match(path.name):
            with contextlib.suppress(FileNotFoundError):
                path.unlink()


def _remove_unnamed_arrays(folder: Path, *, keep: str) -> None:
    """Remove the arrays files of earlier saves; the save has succeeded already."""
    for path in folder.iterdir():
        name = path.name
        if name != keep and (name == MODELS_FILE_V1 or MODELS_FILE.match(name)):
            try:
                path.unlink()
            except FileNotFoundError:
                pass
            except OSError as exc:
                warnings.warn(
                    f"{path}: saved, but the old arrays file could not be removed ({exc})",
                    GraphFileWarning,
                    stacklevel=3,
                )


def _read(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise GraphFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None


# -- the bytes of the two files ---------------------------------------------------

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
