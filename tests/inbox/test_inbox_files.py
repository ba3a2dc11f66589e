"""The inbox in a graph's folder: saved in one atomic step, read as untrusted input
(sizes and counts before anything is allocated), every refusal naming file and field;
graph and inbox saves leave each other's files alone."""

from __future__ import annotations

import json
import os
import zipfile

import numpy as np
import pytest
from helpers import ask, pushed

from cip_bt.documents import document_bytes
from cip_bt.errors import GraphFileError, InboxError
from cip_bt.graph import GraphLimits, TaskGraph, saved_files
from cip_bt.inbox import INBOX_FILE, Inbox, load_inbox, save_inbox
from cip_bt.inbox import files as inbox_files
from cip_bt.policies import TaskPolicies, read_policies, write_policies
from cip_bt.testing import grasp_robot


@pytest.fixture()
def saved(tmp_path, s1_model):
    graph = TaskGraph.from_action(s1_model, task_name="grasp")
    inbox = Inbox("grasp")
    ask(inbox, graph, pushed(s1_model), part=1)
    small = ask(inbox, graph, grasp_robot(s1_model, "small"), part=2)
    inbox.replace(small.closed("dismissed", reason="a test"))
    graph.save(tmp_path)
    save_inbox(inbox, tmp_path)
    return tmp_path, graph, inbox


def test_it_loads_back_equal(saved):
    folder, _, inbox = saved
    loaded = load_inbox(folder, graph="grasp")
    assert loaded.next_id == 3 and loaded.counts() == {"open": 1, "answered": 0, "dismissed": 1}
    for mine, theirs in zip(inbox, loaded, strict=True):
        assert mine.fields() == theirs.fields()
        for kind in ("samples", "after", "ratio_series"):
            np.testing.assert_array_equal(getattr(mine, kind), getattr(theirs, kind))
    assert loaded.get("q2").answer == {"reason": "a test"}
    assert load_inbox(folder / "elsewhere", graph="grasp").counts()["open"] == 0


def test_saves_leave_the_other_files_of_the_folder_alone(saved):
    folder, graph, inbox = saved
    write_policies(folder, TaskPolicies())
    graph.save(folder)                    # the graph's save keeps the inbox and policies
    assert load_inbox(folder, graph="grasp").counts()["open"] == 1
    assert read_policies(folder) == TaskPolicies()
    inbox.replace(inbox.get("q1").closed("dismissed", reason="covered"))
    save_inbox(inbox, folder)             # the inbox's save keeps the graph
    assert TaskGraph.load(folder).revision == graph.revision
    arrays = sorted(p.name for p in folder.glob("inbox-*.npz"))
    assert len(arrays) == 1 and json.loads((folder / INBOX_FILE).read_text())[
        "arrays_file"] == arrays[0]
    assert not [p for p in folder.iterdir() if p.name.endswith(".tmp")]
    assert all(p.exists() for p in saved_files(folder))


def _rewrite(folder, change):
    document = json.loads((folder / INBOX_FILE).read_text())
    change(document)
    (folder / INBOX_FILE).write_bytes(document_bytes(document))


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.update(inbox_version=9), "inbox_version: 9; this cip_bt reads 1"),
        (lambda d: d.update(graph="other"), "graph: the inbox of 'other', not 'grasp'"),
        (lambda d: d["questions"][0].update(t_anomaly="79"),
         r"questions\[0\].t_anomaly: expected int, got str"),
        (lambda d: d["questions"][0].update(status="lost"),
         r"questions\[0\].status: 'lost' is not one of"),
        (lambda d: d["questions"][0].pop("policy"), r"questions\[0\].policy: missing"),
        (lambda d: d["questions"][0].update(extra=1), r"questions\[0\].extra: unknown key"),
        (lambda d: d["questions"][0].update(t_anomaly=500),
         r"questions\[0\]: t_thresh 50, t_anomaly 500 and 80 samples do not fit"),
        (lambda d: d["questions"][0].update(id="q7"), r"questions\[0\]: no array q7/samples"),
        (lambda d: d.update(next_id=1), "next_id 1 is not past the largest id q2"),
        (lambda d: d.update(arrays_file="../models.npz"), "is not an inbox arrays file name"),
        (lambda d: d.update(questions=[d["questions"][0]] * 501), "501, more than 500"),
    ],
)
def test_a_bad_field_is_named_and_nothing_is_loaded(saved, change, message):
    folder = saved[0]
    _rewrite(folder, change)
    with pytest.raises(GraphFileError, match=message) as caught:
        load_inbox(folder, graph="grasp")
    assert str(folder / INBOX_FILE) in str(caught.value)


def test_damaged_files_are_refused(saved):
    folder = saved[0]
    manifest = folder / INBOX_FILE
    document = json.loads(manifest.read_text())
    arrays = folder / document["arrays_file"]
    arrays.write_bytes(arrays.read_bytes()[:-10])
    with pytest.raises(GraphFileError, match="checksum differs from arrays_sha256"):
        load_inbox(folder, graph="grasp")
    document["questions"][0]["asked"] = 99.0
    manifest.write_text(json.dumps(document))  # a hand edit: the checksum no longer fits
    with pytest.raises(GraphFileError, match="sha256: does not match"):
        load_inbox(folder, graph="grasp")


def test_sizes_are_checked_before_anything_is_read_or_decompressed(saved, monkeypatch):
    folder = saved[0]
    monkeypatch.setattr(inbox_files, "MAX_MANIFEST_BYTES", 100)
    with pytest.raises(GraphFileError, match="more than the 100 allowed"):
        load_inbox(folder, graph="grasp")
    monkeypatch.undo()
    # an archive whose members declare more than the limit in all
    document = json.loads((folder / INBOX_FILE).read_text())
    with zipfile.ZipFile(folder / document["arrays_file"]) as archive:
        declared = sum(i.file_size for i in archive.infolist())
    assert declared > 35_000 > (folder / document["arrays_file"]).stat().st_size
    with pytest.raises(GraphFileError, match="over the limit of 35,000 .GraphLimits.total_bytes"):
        load_inbox(folder, graph="grasp", limits=GraphLimits(total_bytes=35_000))
    monkeypatch.setenv("CIP_BT_MAX_ARCHIVE_BYTES", "1000")  # as the command line sets it
    with pytest.raises(GraphFileError, match="its size is .* over the limit of 1,000"):
        load_inbox(folder, graph="grasp")


def test_only_regular_files_are_read(saved, tmp_path):
    folder = saved[0]
    manifest = folder / INBOX_FILE
    manifest.rename(tmp_path / "moved.json")
    os.mkfifo(manifest)  # a reader that opened it blocking would wait for ever
    with pytest.raises(GraphFileError, match="inbox.json: not a regular file"):
        load_inbox(folder, graph="grasp")


def test_ids_are_never_reused_and_the_inbox_has_a_limit(s1_model, monkeypatch):
    graph = TaskGraph.from_action(s1_model, task_name="grasp")
    inbox = Inbox("grasp")
    first = ask(inbox, graph, pushed(s1_model))
    with pytest.raises(InboxError, match="no question 'q9' in the inbox of 'grasp'; open: q1"):
        inbox.get("q9")
    monkeypatch.setattr("cip_bt.inbox.box.MAX_QUESTIONS", 1)
    with pytest.raises(InboxError, match="full"):
        ask(inbox, graph, pushed(s1_model))
    assert [q.id for q in inbox] == [first.id] and inbox.next_id == 2
