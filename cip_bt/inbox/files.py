"""The inbox in a graph's folder: ``inbox.json`` and the arrays file it names.

**Layout.** ``inbox.json`` is the manifest (:data:`INBOX_VERSION`): the graph's name,
the next id, ``arrays_file`` (``inbox-<first 16 hex digits of its SHA-256>.npz``) and
``arrays_sha256``, a ``sha256`` of its own content, and every question's fields (those
of :meth:`Question.fields <cip_bt.inbox.question.Question.fields>`). The arrays file
holds each question's ``<id>/samples``, ``<id>/after`` and ``<id>/ratio_series``.

**Saving is one atomic step**, as a graph's: under an exclusive lock of the folder the
arrays file is written under its own name (temporary file, fsync, rename), then the
manifest the same way, the folder fsynced; only then are arrays files no manifest names
removed. A kill at any instant leaves the old inbox or the new one. Stale temporaries of
a killed save are removed by the next save.

**Reading treats the files as untrusted**, as a graph's are: under a shared lock, the
manifest's size is checked before it is read (:data:`MAX_MANIFEST_BYTES`; only a regular
file is read), its JSON strictly (:mod:`cip_bt.documents`), the number of questions
(:data:`~cip_bt.inbox.box.MAX_QUESTIONS`), every field by type and value, the checksums;
the arrays file within the graph's own limits (:class:`~cip_bt.graph.GraphLimits`: its
size on disk, its members' count and declared sizes before anything is inflated, each
array's header against its size, :func:`cip_bt.graph.archive.read_arrays`), and each
question's shapes. Every error is one :class:`~cip_bt.errors.GraphFileError` line naming
the file and the field; nothing is half-loaded. Printed, the fields go through
:func:`cip_bt.text.printable`.
"""

from __future__ import annotations

import hashlib
import io
import os
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.atomic import folder_lock, write_atomically
from cip_bt.documents import (
    check_sha256,
    document_bytes,
    expect,
    expect_keys,
    parse_json,
    read_bounded,
)
from cip_bt.errors import GraphFileError
from cip_bt.graph import GraphLimits
from cip_bt.graph.archive import read_arrays, write_arrays
from cip_bt.graph.limits import read_limited, resolve
from cip_bt.inbox.box import MAX_QUESTIONS, Inbox
from cip_bt.inbox.question import STATUSES, Question

INBOX_FILE = "inbox.json"
"""The manifest of a folder's inbox."""
INBOX_VERSION = 1
"""The layout of :data:`INBOX_FILE` this code writes and reads."""
MAX_MANIFEST_BYTES = 16 * 1024 * 1024
"""The largest manifest read (some 32 kB a question, snapshot included, for
:data:`~cip_bt.inbox.box.MAX_QUESTIONS`)."""

_ARRAYS = re.compile(r"^inbox-[0-9a-f]{16}\.npz$")
_TEMPORARY = re.compile(r"^\.(inbox\.json|inbox-[0-9a-f]{16}\.npz)\..*\.tmp$")
_TOP: tuple[str, ...] = ("inbox_version", "sha256", "graph", "next_id", "arrays_file")
_TOP += ("arrays_sha256", "questions")
_QUESTION: tuple[str, ...] = ("id", "revision", "action", "t_thresh", "t_anomaly", "t_alpha")
_QUESTION += ("modality", "ratios", "start", "policy", "asked", "snapshot", "context")
_QUESTION += ("status", "answer")
_KINDS = ("samples", "after", "ratio_series")


def save_inbox(inbox: Inbox, folder: str | Path) -> Path:
    """Write ``inbox`` into ``folder`` (a graph's) in one atomic step; returns the manifest.

    Raises:
        OSError: the files cannot be written; the folder keeps the previous inbox.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    arrays = write_arrays({
        f"{q.id}/{kind}": np.asarray(getattr(q, kind), dtype=np.float64)
        for q in inbox for kind in _KINDS
    })
    digest = hashlib.sha256(arrays).hexdigest()
    name = f"inbox-{digest[:16]}.npz"
    manifest = document_bytes({
        "inbox_version": INBOX_VERSION, "graph": inbox.graph, "next_id": inbox.next_id,
        "arrays_file": name, "arrays_sha256": digest,
        "questions": [q.fields() for q in inbox],
    })
    with folder_lock(folder, exclusive=True) as fd:
        for path in folder.iterdir():
            if _TEMPORARY.match(path.name) and _regular(path):
                path.unlink(missing_ok=True)
        write_atomically(folder / name, arrays)
        write_atomically(folder / INBOX_FILE, manifest, before_rename=lambda: _sync(fd))
        _sync(fd)
        for path in folder.iterdir():
            if _ARRAYS.match(path.name) and path.name != name and _regular(path):
                path.unlink(missing_ok=True)
    return folder / INBOX_FILE


def load_inbox(folder: str | Path, *, graph: str, limits: GraphLimits | None = None) -> Inbox:
    """The inbox saved in ``folder``; an empty one for ``graph`` if it has none.

    Args:
        limits: how large its arrays file may be (a graph's limits; by default those of
            :meth:`GraphLimits.from_environment <cip_bt.graph.GraphLimits.from_environment>`).

    Raises:
        GraphFileError: anything the module's reading refuses, naming file and field;
            an inbox of another graph than ``graph``.
    """
    folder = Path(folder)
    path = folder / INBOX_FILE
    if not path.exists() and not path.is_symlink():
        return Inbox(graph)
    limits = resolve(limits)
    label = str(path)
    with folder_lock(folder, exclusive=False):
        raw = parse_json(read_bounded(path, limit=MAX_MANIFEST_BYTES), label)
        document = expect_keys(raw, _TOP, label)
        if document["inbox_version"] != INBOX_VERSION:
            raise GraphFileError(
                f"{label}: inbox_version: {document['inbox_version']!r}; this cip_bt reads "
                f"{INBOX_VERSION}"
            )
        check_sha256(document, label)
        arrays = _arrays(folder, document, label, limits)
    if document["graph"] != graph:
        raise GraphFileError(f"{label}: graph: the inbox of {document['graph']!r}, not {graph!r}")
    entries = expect(document["questions"], list, f"{label}: questions")
    if len(entries) > MAX_QUESTIONS:
        raise GraphFileError(f"{label}: questions: {len(entries)}, more than {MAX_QUESTIONS}")
    questions = [_question(e, arrays, f"{label}: questions[{k}]") for k, e in enumerate(entries)]
    next_id = expect(document["next_id"], int, f"{label}: next_id")
    try:
        return Inbox(graph, questions, next_id=next_id)
    except ValueError as exc:
        raise GraphFileError(f"{label}: {exc}") from None


def _arrays(folder: Path, document: dict[str, Any], label: str,
            limits: GraphLimits) -> dict[str, np.ndarray]:
    name = expect(document["arrays_file"], str, f"{label}: arrays_file")
    if not _ARRAYS.match(name):
        raise GraphFileError(f"{label}: arrays_file: {name!r} is not an inbox arrays file name")
    path = folder / name
    data = read_limited(path, limit=limits.archive_bytes, name="archive_bytes", limits=limits)
    if hashlib.sha256(data).hexdigest() != document["arrays_sha256"]:
        raise GraphFileError(f"{path}: checksum differs from arrays_sha256 in {label}")
    try:
        infos = zipfile.ZipFile(io.BytesIO(data)).infolist()
    except (zipfile.BadZipFile, ValueError, OSError) as exc:
        raise GraphFileError(f"{path}: not a readable .npz archive ({exc})") from None
    if len(infos) > len(_KINDS) * MAX_QUESTIONS:
        raise GraphFileError(f"{path}: {len(infos)} arrays, more than an inbox holds")
    return read_arrays(data, str(path), limits=limits)


def _question(entry: Any, arrays: dict[str, np.ndarray], where: str) -> Question:
    entry = expect_keys(entry, _QUESTION, where)
    ints = {k: expect(entry[k], int, f"{where}.{k}") for k in
            ("revision", "t_thresh", "t_anomaly", "t_alpha", "start")}
    texts = {k: expect(entry[k], str, f"{where}.{k}") for k in
             ("id", "action", "modality", "policy", "status")}
    if texts["status"] not in STATUSES:
        raise GraphFileError(f"{where}.status: {texts['status']!r} is not one of {STATUSES}")
    ratios = expect(entry["ratios"], dict, f"{where}.ratios")
    for key, value in ratios.items():
        expect(value, (int, float), f"{where}.ratios.{key}")
    for key in ("snapshot", "answer"):
        if entry[key] is not None:
            expect(entry[key], dict, f"{where}.{key}")
    question_arrays = {}
    for kind in _KINDS:
        value = arrays.get(f"{texts['id']}/{kind}")
        if value is None:
            raise GraphFileError(f"{where}: no array {texts['id']}/{kind}")
        if value.ndim != 2 or value.dtype != np.float64 or not np.isfinite(value).all():
            raise GraphFileError(f"{where}: {texts['id']}/{kind}: not finite float64 rows")
        question_arrays[kind] = value
    _check_shapes(question_arrays, ints, len(ratios), where)
    return Question(
        id=texts["id"], revision=ints["revision"], action=texts["action"],
        t_thresh=ints["t_thresh"], t_anomaly=ints["t_anomaly"], t_alpha=ints["t_alpha"],
        modality=texts["modality"], ratios={k: float(v) for k, v in ratios.items()},
        start=ints["start"], samples=question_arrays["samples"],
        after=question_arrays["after"], ratio_series=question_arrays["ratio_series"],
        policy=texts["policy"],
        asked=float(expect(entry["asked"], (int, float), f"{where}.asked")),
        snapshot=entry["snapshot"], context=expect(entry["context"], dict, f"{where}.context"),
        status=texts["status"], answer=entry["answer"],
    )


def _check_shapes(arrays: dict[str, np.ndarray], ints: dict[str, int], modalities: int,
                  where: str) -> None:
    samples, after, series = arrays["samples"], arrays["after"], arrays["ratio_series"]
    own = ints["t_anomaly"] + 1
    if not 0 <= ints["t_thresh"] <= ints["t_anomaly"] or len(samples) < own:
        raise GraphFileError(
            f"{where}: t_thresh {ints['t_thresh']}, t_anomaly {ints['t_anomaly']} and "
            f"{len(samples)} samples do not fit together"
        )
    if after.shape[1] != samples.shape[1] and len(after):
        raise GraphFileError(
            f"{where}: after: {after.shape[1]} columns, the samples {samples.shape[1]}"
        )
    if series.shape != (own, modalities):
        raise GraphFileError(
            f"{where}: ratio_series: shape {series.shape}, expected {(own, modalities)}"
        )


def _regular(path: Path) -> bool:
    """A regular file, not a link: what a save wrote (anything else is left alone)."""
    return path.is_file() and not path.is_symlink()


def _sync(fd: int | None) -> None:
    if fd is not None:
        os.fsync(fd)
