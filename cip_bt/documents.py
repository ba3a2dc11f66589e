"""Small JSON documents kept beside a saved graph, read as untrusted input.

A graph's folder may hold documents of its own besides ``graph.yaml``: its policies at
an anomaly, its inbox of questions. They are written whole or not at all
(:mod:`cip_bt.atomic`) and read strictly: the file's size is checked before it is read
(and no more than the limit is ever read), the bytes must be UTF-8 JSON without
duplicate keys, NaN or infinities, nested no deeper than a limit, and every error is
one :class:`~cip_bt.errors.GraphFileError` line naming the file (and, from the
callers, the field).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from cip_bt.atomic import fsync_folder, write_atomically
from cip_bt.errors import GraphFileError

MAX_DEPTH = 16
"""How deeply a document's containers may nest."""


def read_bounded(path: Path, *, limit: int,
                 too_large: Callable[[int], str] | None = None) -> bytes:
    """The bytes of the regular file ``path``, refused if it holds more than ``limit``.

    The size is taken from the open file (``fstat``) before anything is read, and at
    most ``limit + 1`` bytes are read, so a file that grows meanwhile, a device or a
    FIFO never fills the memory or blocks (FIFOs are opened non-blocking and refused).

    Args:
        too_large: the message for a size over the limit (the limit and how to raise
            it); by default the size and the limit.

    Raises:
        GraphFileError: not a regular file, too large, or unreadable, naming the file.
    """
    def refuse(size: int) -> GraphFileError:
        text = too_large(size) if too_large else f"{size} bytes, more than the {limit} allowed"
        return GraphFileError(f"{path}: {text}")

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
            raise refuse(info.st_size)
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
    if size > limit:  # it grew while being read
        raise refuse(size)
    return b"".join(chunks)


def parse_json(data: bytes, label: str) -> Any:
    """The JSON value of ``data``: UTF-8, no duplicate keys, no NaN or infinity, nested
    at most :data:`MAX_DEPTH` deep.

    Raises:
        GraphFileError: naming ``label`` and what is wrong.
    """
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GraphFileError(f"{label}: not UTF-8 text (byte {exc.start})") from None
    try:
        value = json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise GraphFileError(
            f"{label}: line {exc.lineno}, column {exc.colno}: not valid JSON: {exc.msg}"
        ) from None
    except (ValueError, RecursionError) as exc:
        raise GraphFileError(f"{label}: not valid JSON: {exc}") from None
    if _depth(value) > MAX_DEPTH:
        raise GraphFileError(f"{label}: nested more than {MAX_DEPTH} deep")
    return value


def content_sha256(document: Mapping[str, Any]) -> str:
    """SHA-256 of a document's content: every field but ``sha256``, as sorted-key JSON."""
    content = {k: v for k, v in document.items() if k != "sha256"}
    canonical = json.dumps(content, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def document_bytes(document: Mapping[str, Any]) -> bytes:
    """The bytes a document is written as: indented JSON with its ``sha256`` filled in."""
    body = {**document, "sha256": ""}
    body["sha256"] = content_sha256(body)
    return (json.dumps(body, indent=1, allow_nan=False) + "\n").encode("utf-8")


def write_document(path: Path, document: Mapping[str, Any]) -> Path:
    """Write ``document`` to ``path`` whole or not at all; the folder is made durable."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, document_bytes(document))
    fsync_folder(path.parent)
    return path


def check_sha256(document: Mapping[str, Any], label: str) -> None:
    """Refuse a document whose ``sha256`` does not match its content.

    Raises:
        GraphFileError: no ``sha256``, or one that does not match.
    """
    given = document.get("sha256")
    if not isinstance(given, str):
        raise GraphFileError(f"{label}: sha256: missing")
    if given != content_sha256(document):
        raise GraphFileError(
            f"{label}: sha256: does not match the content (damaged, or edited by hand)"
        )


def expect_keys(value: Any, keys: tuple[str, ...], where: str, *, optional=()) -> dict:
    """``value`` as a mapping with exactly ``keys`` (and any of ``optional``).

    Raises:
        GraphFileError: naming ``where`` and the first key missing or unknown.
    """
    if not isinstance(value, dict):
        raise GraphFileError(f"{where}: expected a mapping, got {type(value).__name__}")
    missing = [k for k in keys if k not in value]
    if missing:
        raise GraphFileError(f"{where}.{missing[0]}: missing")
    unknown = sorted(set(value) - set(keys) - set(optional))
    if unknown:
        raise GraphFileError(f"{where}.{unknown[0]}: unknown key")
    return value


def expect(value: Any, kind: type | tuple[type, ...], where: str) -> Any:
    """``value`` if of ``kind`` (a bool is never a number, a number always finite)."""
    numeric = kind in (int, float, (int, float))
    if (numeric and isinstance(value, bool)) or not isinstance(value, kind):
        name = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
        raise GraphFileError(f"{where}: expected {name}, got {type(value).__name__}")
    if isinstance(value, float) and not math.isfinite(value):
        raise GraphFileError(f"{where}: not a finite number")
    return value


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def _depth(value: Any, level: int = 0) -> int:
    if level > MAX_DEPTH:
        return level
    if isinstance(value, dict):
        return max((_depth(v, level + 1) for v in value.values()), default=level + 1)
    if isinstance(value, list):
        return max((_depth(v, level + 1) for v in value), default=level + 1)
    return level
