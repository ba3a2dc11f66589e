"""A saved task graph's folder: ``graph.yaml`` and the arrays file it names.

:meth:`TaskGraph.save <cip_bt.graph.TaskGraph.save>` and :meth:`TaskGraph.load
<cip_bt.graph.TaskGraph.load>` write and read graphs through :func:`write_graph` and
:func:`read_graph`, which speak a graph's parts (:class:`~cip_bt.graph.GraphParts`) and
so sit below the graph.

**Layout** (schema 5; :mod:`cip_bt.graph.schema` has the fields, :mod:`cip_bt.graph.codec`
makes and reads the bytes). ``graph.yaml`` is the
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

**Reading** never unpickles and never trusts a size. Each file is read only if it is a
regular file within the :class:`~cip_bt.graph.limits.GraphLimits` (its size taken
before it is read, at most the limit read); the arrays file's members are checked by
their declared sizes and ``.npy`` headers before anything is inflated
(:mod:`cip_bt.graph.archive`); only float64 and integer arrays are accepted, every
model's arrays must be exactly what it saves again, and its thresholds and raw
thresholds what its trials and encoding give by its rule
(:mod:`cip_bt.learning.derived`: a disagreement is refused, naming the action and the
field, not derived again silently). Loading raises
:class:`~cip_bt.errors.GraphFileError` naming the file and the field for anything that
is not a graph this code would have saved. Leftovers named like temporary files that
are not regular files (a folder, a link) are left alone.

**Migration.** Schema 1 to 3 folders (``graph.yaml`` with ``schema_version: 1`` and
``models.npz``, or ``schema_version: 2`` or ``3``, as written by earlier versions) load
unchanged; the migration is a save: ``TaskGraph.load(folder).save(folder)`` rewrites a
folder as schema 5 (and removes a schema 1 folder's ``models.npz``).
"""

from __future__ import annotations

import contextlib
import os
import re
import stat
import warnings
from collections.abc import Iterator
from pathlib import Path

from cip_bt.atomic import fsync_folder, write_atomically
from cip_bt.errors import GraphError, GraphFileError, GraphFileWarning
from cip_bt.graph.codec import Encoded, decode_graph, document_text, encode_graph, graph_arrays
from cip_bt.graph.invariants import check_parts
from cip_bt.graph.limits import GraphLimits, read_limited, resolve
from cip_bt.graph.parts import GraphParts
from cip_bt.graph.schema import (
    MODELS_FILE,
    MODELS_FILE_V1,
    SCHEMA_VERSION,
    Document,
    parse_document,
)

try:
    import fcntl
except ImportError:  # not POSIX: no folder locks
    fcntl = None  # type: ignore[assignment]

__all__ = ["GRAPH_FILE", "SCHEMA_VERSION", "read_graph", "saved_files", "write_graph"]

GRAPH_FILE = "graph.yaml"
"""The manifest of a saved graph; it names the arrays file."""

_TEMPORARY = re.compile(r"^\.(graph\.yaml|models[-0-9a-f]*\.npz)\..*\.tmp$")


def write_graph(
    graph: GraphParts, folder: str | Path, *, limits: GraphLimits | None = None
) -> Path:
    """Write the graph of ``graph``'s parts into ``folder`` (created if needed) in one
    atomic step.

    Args:
        graph: the parts.
        folder: where it goes.
        limits: the sizes it must load within (:mod:`cip_bt.graph.limits`); the defaults
            updated by the environment when None.

    Returns:
        The folder.

    Raises:
        GraphError: the parts do not make a valid graph, would not load back equal or
            not within ``limits``; ``folder`` or its graph.yaml is not what a graph
            folder holds (a file, a directory); nothing is written.
        OSError: the files cannot be written; the folder keeps the previous graph.
    """
    limits = resolve(limits)
    # The door's checks again, in case fields were changed in place.
    checked = check_parts(graph)
    encoded = encode_graph(checked)
    _verify(checked, encoded, limits)
    folder = Path(folder)
    _make_folder(folder)
    with _locked(folder, exclusive=True) as lock:
        _remove_temporaries(folder)
        target = folder / GRAPH_FILE
        if target.exists() and not _regular(target):
            raise GraphError(f"{target}: not a regular file; cannot save a graph over it")
        write_atomically(folder / encoded.models_file, encoded.models)
        write_atomically(target, encoded.text, before_rename=lock.sync)
        lock.sync()
        _remove_unnamed_arrays(folder, keep=encoded.models_file)
    return folder


def read_graph(folder: str | Path, *, limits: GraphLimits | None = None) -> GraphParts:
    """The checked parts of a graph written by :func:`write_graph` (schema 5, or schemas 1
    to 4 of old folders).

    Args:
        folder: the graph's folder.
        limits: how large its files may be (:mod:`cip_bt.graph.limits`); the defaults
            updated by the environment when None.

    Raises:
        GraphFileError: a missing folder or file, or one that is not a regular file or
            larger than ``limits``; bytes that are not UTF-8 YAML; an
            unknown schema version, key, node kind, origin or modality; a field of the
            wrong type or out of range; dangling node ids; a content checksum that does
            not match (see :mod:`cip_bt.graph.schema` for accepting a hand edit); an
            arrays file that is missing, does not match its checksum, cannot be read,
            declares arrays beyond ``limits`` or holds wrong, missing or extra arrays;
            learned values that are not what the trials give
            (:func:`~cip_bt.learning.derived.derived_disagreement`);
            or a graph that does not validate.
    """
    limits = resolve(limits)
    folder = Path(folder)
    if not folder.is_dir():
        raise GraphFileError(f"{folder}: no such graph folder")
    graph_path = folder / GRAPH_FILE
    with _locked(folder, exclusive=False):
        document = _read_document(graph_path, limits)
        models_path = folder / document.models_file
        if not models_path.exists():
            raise GraphFileError(
                f"{models_path}: missing ({GRAPH_FILE} names it as its arrays file)"
            )
        models = read_limited(
            models_path, limit=limits.archive_bytes, name="archive_bytes", limits=limits
        )
    return decode_graph(document, models, str(models_path), limits=limits)


def saved_files(folder: str | Path, *, limits: GraphLimits | None = None) -> list[Path]:
    """The files of the graph saved in ``folder``: graph.yaml and the arrays file it names.

    Raises:
        GraphFileError: no graph.yaml, or one that does not pass the loader's checks.
    """
    graph_path = Path(folder) / GRAPH_FILE
    document = _read_document(graph_path, resolve(limits))
    return [graph_path, graph_path.parent / document.models_file]


def _read_document(graph_path: Path, limits: GraphLimits) -> Document:
    if not graph_path.exists():
        raise GraphFileError(
            f"{graph_path}: missing (a saved graph has {GRAPH_FILE} and the arrays "
            "file it names)"
        )
    data = read_limited(
        graph_path, limit=limits.graph_yaml_bytes, name="graph_yaml_bytes", limits=limits
    )
    return parse_document(data, str(graph_path))


def _verify(graph: GraphParts, encoded: Encoded, limits: GraphLimits) -> None:
    """Load the encoded bytes back and compare, before anything is written."""
    label = f"{graph.name!r} as {GRAPH_FILE}"
    for data, name, what in (
        (encoded.text, "graph_yaml_bytes", GRAPH_FILE),
        (encoded.models, "archive_bytes", encoded.models_file),
    ):
        if len(data) > getattr(limits, name):
            raise GraphError(f"cannot save: {limits.exceeded(name, len(data), f'its {what}')}")
    try:
        document = parse_document(encoded.text, label)
        arrays_label = f"{graph.name!r} as {encoded.models_file}"
        loaded = decode_graph(document, encoded.models, arrays_label, limits=limits)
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
    if folder.exists() or folder.is_symlink():
        raise GraphError(f"{folder}: not a folder; cannot save a graph into it")
    folder.mkdir(parents=True, exist_ok=True)
    fsync_folder(folder.parent)  # the new folder's own entry, in its parent


def _regular(path: Path) -> bool:
    """Whether ``path`` itself (not what a link points to) is a regular file."""
    try:
        return stat.S_ISREG(path.lstat().st_mode)
    except FileNotFoundError:
        return False


def _remove_temporaries(folder: Path) -> None:
    """Remove a killed save's temporary files; anything else of such a name (a folder, a
    link) was not made by a save and is left alone."""
    for path in folder.iterdir():
        if _TEMPORARY.match(path.name) and _regular(path):
            with contextlib.suppress(FileNotFoundError):
                path.unlink()


def _remove_unnamed_arrays(folder: Path, *, keep: str) -> None:
    """Remove the arrays files of earlier saves; the save has succeeded already."""
    for path in folder.iterdir():
        name = path.name
        if name == keep or not (name == MODELS_FILE_V1 or MODELS_FILE.match(name)):
            continue
        if not _regular(path):
            continue  # not an arrays file a save wrote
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
