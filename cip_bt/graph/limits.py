"""How large a saved graph may be: the limits a load checks before it reads or inflates.

A graph folder may come from someone else, so nothing in it is trusted to be small.
Before anything is read whole, inflated or allocated, loading compares what the files
*declare* with these limits:

=====================  ========================  ====================================
limit (constant)       default                   what it bounds
=====================  ========================  ====================================
MAX_GRAPH_YAML_BYTES   1 MiB                     ``graph.yaml`` on disk (YAML is parsed
                                                 in pure Python: about 5 s per MiB)
MAX_ARCHIVE_BYTES      1 GiB                     the arrays file (``.npz``) on disk
MAX_MEMBERS            4096                      arrays in the archive (12 per action)
MAX_MEMBER_BYTES       512 MiB                   one array, inflated
MAX_TOTAL_BYTES        2 GiB                     all arrays together, inflated
=====================  ========================  ====================================

The shipped graphs are far below them: a graph.yaml of 2.5 kB, an archive of 1.9 MB
holding 36 arrays of 2.9 MB in all, the largest 1.2 MB. A member's declared size
(``ZipInfo.file_size``) and the shape in its ``.npy`` header are checked against the
limits before it is inflated; it is then read into an array of exactly that size, and a
member that inflates to more or less is refused. A save checks the same limits (what
saves, loads), so a graph too large for them is refused before anything is written.

**Raising a limit.** Pass ``limits=GraphLimits(...)`` to
:meth:`TaskGraph.load <cip_bt.graph.TaskGraph.load>` or :meth:`TaskGraph.save
<cip_bt.graph.TaskGraph.save>`, or set the environment variable named beside each field
of :class:`GraphLimits` (a whole number of bytes, or of arrays), which is what the
command line does: ``CIP_BT_MAX_TOTAL_BYTES=8589934592 cip-bt run big ...``. Without
``limits``, the defaults above updated by those variables apply
(:meth:`GraphLimits.from_environment`).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path

from cip_bt.errors import GraphError, GraphFileError

__all__ = [
    "ENVIRONMENT",
    "MAX_ARCHIVE_BYTES",
    "MAX_GRAPH_YAML_BYTES",
    "MAX_MEMBERS",
    "MAX_MEMBER_BYTES",
    "MAX_TOTAL_BYTES",
    "GraphLimits",
]

MAX_GRAPH_YAML_BYTES = 1 << 20
"""The largest ``graph.yaml`` read (1 MiB: some 6000 edits of the log)."""
MAX_ARCHIVE_BYTES = 1 << 30
"""The largest arrays file read (1 GiB on disk)."""
MAX_MEMBERS = 4096
"""The most arrays an arrays file may hold (some 340 actions)."""
MAX_MEMBER_BYTES = 512 << 20
"""The largest array, inflated (512 MiB: covariances of 300 000 steps)."""
MAX_TOTAL_BYTES = 2 << 30
"""All arrays of a graph together, inflated (2 GiB)."""

ENVIRONMENT: Mapping[str, str] = {
    "graph_yaml_bytes": "CIP_BT_MAX_GRAPH_YAML_BYTES",
    "archive_bytes": "CIP_BT_MAX_ARCHIVE_BYTES",
    "members": "CIP_BT_MAX_ARCHIVE_MEMBERS",
    "member_bytes": "CIP_BT_MAX_ARRAY_BYTES",
    "total_bytes": "CIP_BT_MAX_ARRAYS_BYTES",
}
"""The environment variable that sets each field of :class:`GraphLimits`."""


@dataclass(frozen=True)
class GraphLimits:
    """The limits of one load or save; see the module for what each bounds.

    Attributes:
        graph_yaml_bytes: ``graph.yaml`` on disk (``CIP_BT_MAX_GRAPH_YAML_BYTES``).
        archive_bytes: the arrays file on disk (``CIP_BT_MAX_ARCHIVE_BYTES``).
        members: arrays in the arrays file (``CIP_BT_MAX_ARCHIVE_MEMBERS``).
        member_bytes: one array, inflated (``CIP_BT_MAX_ARRAY_BYTES``).
        total_bytes: all arrays, inflated (``CIP_BT_MAX_ARRAYS_BYTES``).

    Raises:
        GraphError: a field that is not a positive int (naming it).
    """

    graph_yaml_bytes: int = MAX_GRAPH_YAML_BYTES
    archive_bytes: int = MAX_ARCHIVE_BYTES
    members: int = MAX_MEMBERS
    member_bytes: int = MAX_MEMBER_BYTES
    total_bytes: int = MAX_TOTAL_BYTES

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise GraphError(f"GraphLimits.{field.name} must be an int >= 1, got {value!r}")

    @classmethod
    def from_environment(cls, environ: Mapping[str, str] | None = None) -> GraphLimits:
        """The defaults, each replaced by its environment variable (:data:`ENVIRONMENT`)
        where that is set.

        Raises:
            GraphError: a variable that is not a whole number >= 1 (naming it).
        """
        environ = os.environ if environ is None else environ
        given: dict[str, int] = {}
        for name, variable in ENVIRONMENT.items():
            text = environ.get(variable)
            if text is None or not text.strip():
                continue
            try:
                given[name] = int(text.strip().replace("_", ""))
            except ValueError:
                raise GraphError(
                    f"environment variable {variable}: expected a whole number >= 1, "
                    f"got {text!r}"
                ) from None
            if given[name] < 1:
                raise GraphError(f"environment variable {variable}: must be >= 1, got {text!r}")
        return cls(**given)

    def exceeded(self, name: str, value: int, what: str) -> str:
        """The message for ``value`` over the field ``name``: the limit and how to raise it."""
        return (
            f"{what} is {value:,}, over the limit of {getattr(self, name):,} "
            f"(GraphLimits.{name}; raise it with limits= or {ENVIRONMENT[name]})"
        )


def resolve(limits: GraphLimits | None) -> GraphLimits:
    """``limits``, or the defaults updated by the environment when None."""
    if limits is None:
        return GraphLimits.from_environment()
    if not isinstance(limits, GraphLimits):
        raise TypeError(f"limits must be a GraphLimits or None, got {type(limits).__name__}")
    return limits


def read_limited(path: Path, *, limit: int, name: str, limits: GraphLimits) -> bytes:
    """The bytes of the regular file ``path``, refused if it holds more than ``limit``.

    The size is taken from the open file (``fstat``) before anything is read, and at
    most ``limit + 1`` bytes are read, so a file that grows meanwhile, a device or a
    FIFO never fills the memory or blocks (FIFOs are opened non-blocking and refused).

    Raises:
        GraphFileError: not a regular file, too large (naming the limit ``name`` of
            ``limits`` and how to raise it), or unreadable.
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise GraphFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise GraphFileError(f"{path}: not a regular file")
        if info.st_size > limit:
            raise GraphFileError(f"{path}: {limits.exceeded(name, info.st_size, 'its size')}")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(limit + 1 - size, 1 << 24))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise GraphFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if size > limit:
        raise GraphFileError(f"{path}: {limits.exceeded(name, size, 'its size')}")
    return b"".join(chunks)
