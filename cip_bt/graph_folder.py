"""A saved task graph's folder: ``graph.yaml`` and the arrays file it names.

:meth:`TaskGraph.save <cip_bt.graph.TaskGraph.save>` and :meth:`TaskGraph.load
<cip_bt.graph.TaskGraph.load>` (and :mod:`cip_bt.persistence`'s ``save_graph`` and
``load_graph``) write and read graphs through :func:`write_graph` and
:func:`read_graph`, which speak a graph's parts (:class:`~cip_bt.graph_parts.GraphParts`)
and so sit below the graph.

Layout (schema 4, see :mod:`cip_bt.graph_schema` for the fields): ``graph.yaml`` is the
manifest: the structure, the edit log, the name ``models-<hash>.npz`` of its arrays file
and that file's SHA-256, and a SHA-256 of its own content.

One save is one atomic step. The new arrays file is written under its own versioned
name (through a temporary file, fsynced), then the new ``graph.yaml`` is written to a
temporary file and fsynced, the folder is fsynced, and one rename puts the new
``graph.yaml`` in place; the folder is fsynced again. Until that rename the folder holds
the old graph, complete; after it, the new one. Only then are the arrays files that no
``graph.yaml`` names any more removed. Temporary files a killed save left behind
(``.graph.yaml.*.tmp``, ``.models*.tmp``) are removed by the next save, and by the next
load when no save is running. A save locks the folder (``flock``) against other saves
and against loads that would read a half-removed old version; loads share the lock.

Before it writes anything, a save encodes the graph, loads the bytes back with the
loader's checks and compares: a graph that saves, loads, and loads equal.

Schema 1 to 3 folders (``graph.yaml`` with ``schema_version: 1`` and ``models.npz``,
or ``schema_version: 2`` or ``3``, as written by earlier versions) load unchanged; the migration
is a save: ``TaskGraph.load(folder).save(folder)`` rewrites a folder as schema 4 (and
removes a schema 1 folder's ``models.npz``).

Loading raises :class:`GraphFileError` naming the file and the field for anything that
is not a graph this code would have saved.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

from cip_bt.errors import GraphError, GraphFileError, GraphFileWarning
from cip_bt.graph_checks import check_parts
from cip_bt.graph_codec import Encoded, decode_graph, document_text, encode_graph, graph_arrays
from cip_bt.graph_parts import GraphParts
from cip_bt.graph_schema import MODELS_FILE, MODELS_FILE_V1, SCHEMA_VERSION, parse_document

try:
    import fcntl
except ImportError:  # not POSIX: no folder locks
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "GRAPH_FILE",
    "SCHEMA_VERSION",
    "GraphFileError",
    "GraphFileWarning",
    "read_graph",
    "saved_files",
    "write_graph",
]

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
        _write_atomically(folder / encoded.models_file, encoded.models)
        _write_atomically(folder / GRAPH_FILE, encoded.text, before_rename=lock.sync)
        lock.sync()
        _remove_unnamed_arrays(folder, keep=encoded.models_file)
    return folder


def read_graph(folder: str | Path) -> GraphParts:
    """The checked parts of a graph written by :func:`write_graph` (schema 4, or schemas 1
    to 3 of old folders).

    Raises:
        GraphFileError: a missing folder or file; bytes that are not UTF-8 YAML; an
            unknown schema version, key, node kind, origin or modality; a field of the
            wrong type or out of range; dangling node ids; a content checksum that does
            not match (see :mod:`cip_bt.graph_schema` for accepting a hand edit); an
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
    if os.name == "posix":  # the new folder's own entry, in its parent
        fd = os.open(folder.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_atomically(
    path: Path, data: bytes, *, before_rename: Callable[[], None] | None = None
) -> None:
    """Write ``data`` to a temporary file, fsync it, and rename it to ``path``."""
    fd, tmp = _create_temporary(path)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        if before_rename is not None:
            before_rename()
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _create_temporary(path: Path) -> tuple[int, Path]:
    """A new file ``.<name>.<random>.tmp`` beside ``path``, with the usual permissions
    (0o666 less the umask, as for any new file; mkstemp's would be private)."""
    while True:
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue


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
