"""Files written whole or not at all: a temporary file beside the target, fsynced, renamed.

Every file cip_bt writes for a user to keep goes through here: saved graphs, HDF5
datasets, BehaviorTree.CPP XML, figures and reports. Until the rename, the target is the
previous file, complete (or absent); after it, the new one. A new file gets the mode any
new file gets (``0o666`` less the umask), not the private ``0o600`` of
:func:`tempfile.mkstemp`. Temporary files are named ``.<name>.<random>.tmp``, so that a
folder's owner can tell a killed write's leftovers by name.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable, Iterator
from pathlib import Path

try:
    import fcntl
except ImportError:  # not POSIX: no folder locks
    fcntl = None  # type: ignore[assignment]

__all__ = ["atomic_path", "create_temporary", "folder_lock", "fsync_folder", "write_atomically"]


def write_atomically(
    path: str | Path, data: bytes, *, before_rename: Callable[[], None] | None = None
) -> Path:
    """Write ``data`` to ``path`` through a temporary file, fsynced, then renamed.

    Args:
        path: the file to write; its folder must exist.
        data: the whole content.
        before_rename: called after the temporary file is durable, just before the
            rename (a graph folder fsyncs itself there).

    Returns:
        ``path``.

    Raises:
        OSError: the file cannot be written; ``path`` is unchanged and the temporary
            file is removed.
    """
    path = Path(path)
    fd, tmp = create_temporary(path)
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
    return path


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path for a writer that wants a file name (h5py, matplotlib).

    The body writes the file at the yielded path; when it returns, the file is fsynced
    and renamed to ``path`` (its folder is created first). When the body raises,
    ``path`` is unchanged and the temporary file is removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = create_temporary(path)
    os.close(fd)
    try:
        yield tmp
        with open(tmp, "rb") as written:
            os.fsync(written.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def create_temporary(path: Path) -> tuple[int, Path]:
    """A new, empty file ``.<name>.<random>.tmp`` beside ``path``, open for writing, with
    the usual permissions (``0o666`` less the umask)."""
    while True:
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue


def fsync_folder(folder: str | Path) -> None:
    """Make a folder's entries (creations, renames) durable; nothing off POSIX."""
    if os.name != "posix":
        return
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def folder_lock(folder: str | Path, *, exclusive: bool) -> Iterator[int | None]:
    """Hold ``folder`` locked with ``flock``: exclusively to write, shared to read.

    Yields the folder's descriptor (to fsync it), or None where folders cannot be
    locked (not POSIX, or a folder that cannot be opened for a shared lock).
    """
    if os.name != "posix" or fcntl is None:
        yield None
        return
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        if exclusive:
            raise
        yield None
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        yield fd
    finally:
        os.close(fd)  # releases the lock
