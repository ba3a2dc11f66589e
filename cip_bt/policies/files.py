"""``policies.json``: a graph folder's policies at an anomaly, saved beside ``graph.yaml``.

The file is its own versioned document (:data:`POLICIES_VERSION`), so that the
graph's schema does not change for it, and a folder without one holds the default:
hold at every anomaly, as CIP does. It is written whole or not at all and read as
untrusted input (:mod:`cip_bt.documents`): at most :data:`MAX_BYTES`, at most
:data:`MAX_ENTRIES` overrides and poses each, every field checked, every error one
:class:`~cip_bt.errors.GraphFileError` line naming the file and the field.

Layout::

    {"policies_version": 1, "sha256": "...", "default": "reject",
     "actions": {"s2": "hold"},
     "poses": {"reject": {"position": [0.25, -0.05, 0.14], "orientation": null}},
     "retreat_to": "safe", "reject_to": "reject",
     "clearance": 0.25, "speed": 0.15, "turn_speed": 0.8}

A hand edit must keep ``sha256`` right; ``cip-bt policy`` writes the file for you.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cip_bt.behaviours import PathLimits
from cip_bt.documents import (
    check_sha256,
    expect,
    expect_keys,
    parse_json,
    read_bounded,
    write_document,
)
from cip_bt.errors import GraphFileError
from cip_bt.policies.spec import NamedPose, TaskPolicies

POLICIES_FILE = "policies.json"
"""The file in a graph folder that holds the task's policies."""
POLICIES_VERSION = 1
"""The layout of :data:`POLICIES_FILE` this code writes and reads."""
MAX_BYTES = 64 * 1024
"""The largest policies file read."""
MAX_ENTRIES = 256
"""The most overrides, and the most poses, a policies file may hold."""

_KEYS: tuple[str, ...] = ("policies_version", "sha256", "default", "actions", "poses")
_KEYS += ("retreat_to",)
_KEYS += ("reject_to", "clearance", "speed", "turn_speed")


def policies_document(policies: TaskPolicies) -> dict[str, Any]:
    """The plain document of ``policies`` (without its checksum)."""
    return {
        "policies_version": POLICIES_VERSION,
        "default": policies.default,
        "actions": dict(policies.actions),
        "poses": {
            name: {
                "position": list(pose.position),
                "orientation": None if pose.orientation is None else list(pose.orientation),
            }
            for name, pose in policies.poses.items()
        },
        "retreat_to": policies.retreat_to,
        "reject_to": policies.reject_to,
        "clearance": policies.limits.clearance,
        "speed": policies.limits.speed,
        "turn_speed": policies.limits.turn_speed,
    }


def write_policies(folder: str | Path, policies: TaskPolicies) -> Path:
    """Write ``policies`` into ``folder`` (whole or not at all); returns the file."""
    return write_document(Path(folder) / POLICIES_FILE, policies_document(policies))


def read_policies(folder: str | Path) -> TaskPolicies:
    """The policies saved in ``folder``; the default (hold everywhere) if it has none.

    Raises:
        GraphFileError: a file that is too large, not JSON, of another version, with a
            wrong checksum, a missing, unknown or wrong field; it names the file and
            the field.
    """
    path = Path(folder) / POLICIES_FILE
    if not path.exists():
        return TaskPolicies()
    label = str(path)
    raw = parse_json(read_bounded(path, limit=MAX_BYTES), label)
    document = expect_keys(raw, _KEYS, label)
    version = document["policies_version"]
    if version != POLICIES_VERSION:
        raise GraphFileError(
            f"{label}: policies_version: {version!r}; this cip_bt reads {POLICIES_VERSION}"
        )
    check_sha256(document, label)
    return _policies(document, label)


def _policies(document: dict[str, Any], label: str) -> TaskPolicies:
    actions = _mapping(document["actions"], f"{label}: actions")
    poses = _mapping(document["poses"], f"{label}: poses")
    limits = {key: expect(document[key], (int, float), f"{label}: {key}") for key in
              ("clearance", "speed", "turn_speed")}
    try:
        return TaskPolicies(
            default=expect(document["default"], str, f"{label}: default"),
            actions={
                name: expect(value, str, f"{label}: actions.{name}")
                for name, value in actions.items()
            },
            poses={name: _pose(value, f"{label}: poses.{name}") for name, value in poses.items()},
            retreat_to=expect(document["retreat_to"], str, f"{label}: retreat_to"),
            reject_to=expect(document["reject_to"], str, f"{label}: reject_to"),
            limits=PathLimits(**{k: float(v) for k, v in limits.items()}),
        )
    except (TypeError, ValueError) as exc:
        if isinstance(exc, GraphFileError):
            raise
        raise GraphFileError(f"{label}: {exc}") from None


def _mapping(value: Any, where: str) -> dict[str, Any]:
    value = expect(value, dict, where)
    if len(value) > MAX_ENTRIES:
        raise GraphFileError(f"{where}: {len(value)} entries, more than {MAX_ENTRIES}")
    return value


def _pose(value: Any, where: str) -> NamedPose:
    entry = expect_keys(value, ("position", "orientation"), where)
    position = expect(entry["position"], list, f"{where}.position")
    orientation = entry["orientation"]
    if orientation is not None:
        orientation = expect(orientation, list, f"{where}.orientation")
    for name, values in (("position", position), ("orientation", orientation or [])):
        for k, v in enumerate(values[:8]):
            expect(v, (int, float), f"{where}.{name}[{k}]")
    try:
        return NamedPose(tuple(position), None if orientation is None else tuple(orientation))
    except ValueError as exc:
        raise GraphFileError(f"{where}: {exc}") from None
