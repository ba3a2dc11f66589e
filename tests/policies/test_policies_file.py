"""policies.json: what a task's policies are, saved beside graph.yaml, read strictly."""

from __future__ import annotations

import json

import pytest

from cip_bt.behaviours import PathLimits
from cip_bt.documents import document_bytes
from cip_bt.errors import GraphFileError
from cip_bt.policies import (
    POLICIES_FILE,
    NamedPose,
    TaskPolicies,
    read_policies,
    write_policies,
)
from cip_bt.policies.files import MAX_BYTES, policies_document

CHOSEN = TaskPolicies(
    default="reject",
    actions={"s2": "hold", "s1": "retreat"},
    poses={"reject": NamedPose((0.25, -0.02, 0.11)),
           "safe": NamedPose((0.3, 0.0, 0.35), (0.0, 1.0, 0.0, 0.0))},
    retreat_to="safe",
    limits=PathLimits(clearance=0.3, speed=0.2, turn_speed=0.6),
)


def test_a_folder_without_the_file_holds_everywhere(tmp_path):
    assert read_policies(tmp_path) == TaskPolicies()
    assert TaskPolicies().used() == {"hold"}


def test_what_is_written_reads_back_equal_and_the_bytes_are_the_same_again(tmp_path):
    path = write_policies(tmp_path, CHOSEN)
    assert path == tmp_path / POLICIES_FILE
    assert read_policies(tmp_path) == CHOSEN
    first = path.read_bytes()
    write_policies(tmp_path, read_policies(tmp_path))
    assert path.read_bytes() == first
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def _write(tmp_path, document) -> None:
    (tmp_path / POLICIES_FILE).write_bytes(document_bytes(document))


@pytest.mark.parametrize(
    "change, message",
    [
        ({"policies_version": 2}, "policies_version: 2; this cip_bt reads 1"),
        ({"default": "wait"}, "default: 'wait' is not a policy"),
        ({"actions": {"s1": 3}}, "actions.s1: expected str, got int"),
        ({"speed": True}, "speed: expected int or float, got bool"),
        ({"speed": 9.0}, "speed"),
        ({"poses": {"reject": {"position": [0, 0]}}}, "poses.reject.orientation: missing"),
        ({"poses": {"reject": {"position": [0, 0], "orientation": None}}},
         "poses.reject: position must be 3 finite numbers"),
        ({"poses": {"start": {"position": [0, 0, 0], "orientation": None}}},
         "'start' is taught, not configured"),
        ({"reject_to": "bin"}, "reject_to: no pose 'bin'"),
        ({"extra": 1}, "extra: unknown key"),
    ],
)
def test_a_bad_field_is_named_and_nothing_is_loaded(tmp_path, change, message):
    _write(tmp_path, {**policies_document(CHOSEN), **change})
    with pytest.raises(GraphFileError, match=message) as caught:
        read_policies(tmp_path)
    assert str(tmp_path / POLICIES_FILE) in str(caught.value)


def test_a_hand_edit_without_the_checksum_and_a_damaged_file_are_refused(tmp_path):
    path = write_policies(tmp_path, CHOSEN)
    document = json.loads(path.read_text())
    document["default"] = "hold"
    path.write_text(json.dumps(document))
    with pytest.raises(GraphFileError, match="sha256: does not match"):
        read_policies(tmp_path)
    path.write_bytes(b'{"policies_version": 1, "policies_version": 1}')
    with pytest.raises(GraphFileError, match="duplicate key"):
        read_policies(tmp_path)
    path.write_bytes(b"\xff\xfe")
    with pytest.raises(GraphFileError, match="not UTF-8"):
        read_policies(tmp_path)


def test_a_file_too_large_is_refused_before_it_is_read(tmp_path):
    (tmp_path / POLICIES_FILE).write_bytes(b" " * (MAX_BYTES + 1))
    with pytest.raises(GraphFileError, match=f"more than the {MAX_BYTES} allowed"):
        read_policies(tmp_path)


def test_a_policy_that_needs_a_pose_says_which():
    with pytest.raises(ValueError, match="reject_to: no pose 'reject'"):
        TaskPolicies(default="reject")
    with pytest.raises(ValueError, match="retreat_to: no pose 'safe'"):
        TaskPolicies(actions={"s1": "retreat"})
    assert TaskPolicies(default="retreat", retreat_to="start").used() == {"retreat"}
    with pytest.raises(ValueError, match="unit quaternion"):
        NamedPose((0, 0, 0), (1.0, 1.0, 0.0, 0.0))
