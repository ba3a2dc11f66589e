"""The ``graph.yaml`` document of a saved task graph: its fields, and strict reading.

Reading is faithful: a document is read into exactly the fields it holds or raises
:class:`GraphFileError` naming the file and the field; nothing is coerced, defaulted or
ignored. :mod:`cip_bt.graph.files` writes documents and arrays and builds graphs.

Schema 5 (written and read) is schema 4 with ``state`` after ``parameters``: the
layout of the models (:meth:`StateLayout.to_dict <cip_bt.state.StateLayout.to_dict>`),
exactly that of the layout it names and of the arrays; thresholds and decision states
name its modalities. Schemas 1 to 4 (read; migrated) hold the base layout.

Schema 4 (read; migrated) is schema 3 with each action's ``threshold_rule``, the
name of the rule that made its thresholds (one of
:data:`~cip_bt.learning.thresholds.THRESHOLD_RULES`), which must agree with the
arrays. Schema 3 (read; migrated). ``graph.yaml`` holds, in this order: ``schema_version``;
``sha256``, the SHA-256 of the document's canonical content (sorted-key compact JSON of
every other field); the task's ``name``, ``revision`` and ``parameters``
(``consecutive``, ``alpha``); ``models_file`` (``models-<first 16 hex digits of its
SHA-256>.npz``) and ``models_sha256``; the ``nodes`` (``id``, ``kind``; a decision
state also ``modality``, ``split_action``, ``split_step``, ``position``, and
``modalities``, the list of all its modalities beginning with ``modality``, when it
decides on more than one; a merge node ``split_action``, ``split_step`` and
``position``); the ``actions`` (``name``, ``source``, ``target``, ``origin``, a back
edge's ``retries``, and ``n_steps``, ``n_trials``, ``duration_s`` and ``thresholds``,
which must agree with the arrays); and the ``edits`` (``revision``, ``kind``,
``summary``, ``details``, ``anomaly``). Every key is required (``sha256``,
``modalities`` and ``retries`` aside, as said) and no other key is accepted, at any
level. The YAML may not use aliases, merge keys or duplicate keys.

A document whose ``sha256`` does not match its content is refused: it was damaged or
edited by hand. To accept a hand edit, delete the ``sha256`` line: the document then
loads with a :class:`GraphFileWarning`, and the next save writes a new checksum.

Schemas 1 and 2 (read; migrated). Schema 2 is schema 3 without merge nodes,
``modalities`` and ``retries`` (a file of schema 2 holding one is refused): graphs
whose decision states had one modality each, every action leading on. Schema 1 is
schema 2 without ``sha256`` and ``models_file``; its arrays file is always
``models.npz``, and it is read with the same checks (it has no content checksum).
Schemas 1 to 3 read into the graph they describe, unchanged (their actions' rule is
the one their arrays were made with: ``eq4-floor``, or ``eq4`` without the floor), and
the next save writes schema 5; a ``threshold_rule`` in them is refused, as is a
``state`` before schema 5.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import yaml

from cip_bt.errors import GraphError, GraphFileError, GraphFileWarning
from cip_bt.graph.invariants import (
    DEFAULT_PARAMETERS,
    EDIT_KINDS,
    NODE_KINDS,
    ORIGINS,
    check_name,
    check_plain,
    check_task_name,
)
from cip_bt.graph.parts import Edit, Node
from cip_bt.learning.thresholds import THRESHOLD_RULES
from cip_bt.state import BASE_LAYOUT, LAYOUTS, StateLayout

SCHEMA_VERSION = 5
"""The version of the graph.yaml layout this code writes (it reads 1 to 5)."""

MODELS_FILE_V1 = "models.npz"
"""The arrays file of a schema 1 folder."""

MODELS_FILE = re.compile(r"^models-[0-9a-f]{16}\.npz$")
"""Names of schema 2 arrays files."""

_SHA256 = re.compile(r"^[0-9a-f]{64}$")
_TOP = {
    1: ("schema_version", "name", "revision", "parameters", "models_sha256", "nodes")
    + ("actions", "edits"),
    2: ("schema_version", "sha256", "name", "revision", "parameters", "models_file")
    + ("models_sha256", "nodes", "actions", "edits"),
}
_TOP[3] = _TOP[4] = _TOP[2]
_TOP[5] = (*_TOP[2][:5], "state", *_TOP[2][5:])
_STATE = tuple(BASE_LAYOUT.to_dict())
_NODE = ("id", "kind")
_SPLIT = ("split_action", "split_step", "position")
_DECISION = ("modality", *_SPLIT)
_NODE_KEYS = (*_NODE, *_DECISION, "modalities")
_ACTION = ("name", "source", "target", "origin", "n_steps", "n_trials", "duration_s") + (
    "thresholds",
)
_NEW_IN_3 = "modalities, merge nodes and retries are new in schema 3"
_NEW_IN_4 = "threshold_rule is new in schema 4"
_EDIT = ("revision", "kind", "summary", "details", "anomaly")


@dataclass
class Document:
    """A checked graph.yaml: every field read, the arrays not yet."""

    label: str
    version: int
    layout: StateLayout
    models_file: str
    models_sha256: str
    name: str
    revision: int
    parameters: dict[str, float]
    nodes: list[Node]
    actions: list[dict[str, Any]]
    edits: list[Edit]


def document_sha256(document: Mapping[str, Any]) -> str:
    """SHA-256 of a document's canonical content: every field but ``sha256``, as JSON."""
    content = {k: v for k, v in document.items() if k != "sha256"}
    canonical = json.dumps(
        content, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    )
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def parse_document(data: bytes, label: str) -> Document:
    """Decode, parse and check every field of a graph.yaml (schema 1 or 2)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GraphFileError(f"{label}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    try:
        raw = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise GraphFileError(f"{label}: {where}not valid YAML: {exc.problem}") from None
    except yaml.YAMLError as exc:
        raise GraphFileError(f"{label}: not valid YAML: {one_line(exc)}") from None
    except RecursionError:
        raise GraphFileError(f"{label}: not valid YAML: nested too deeply") from None
    return _Reader(label).document(raw)


def one_line(exc: BaseException) -> str:
    """An exception's type and message on one line, for messages that must be one line."""
    return " ".join(f"{type(exc).__name__}: {exc}".split())


class _StrictLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing aliases, merge keys and duplicate keys."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            raise yaml.composer.ComposerError(
                None, None, "aliases (*name) are not allowed", self.peek_event().start_mark
            )
        return super().compose_node(parent, index)

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen: list[Any] = []
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise yaml.constructor.ConstructorError(
                    None, None, "merge keys (<<) are not allowed", key_node.start_mark
                )
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.append(key)
        return super().construct_mapping(node, deep=deep)


class _Reader:
    """Reads a parsed graph.yaml field by field; errors name the file and the field."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.layout = BASE_LAYOUT

    def fail(self, where: str, message: str) -> GraphFileError:
        return GraphFileError(f"{self.label}: {where}: {message}" if where else message)

    def document(self, raw: Any) -> Document:
        if type(raw) is not dict:
            raise GraphFileError(f"{self.label}: expected a mapping at the top level")
        if "schema_version" not in raw:
            raise self.fail("schema_version", "missing")
        version = self.integer(raw["schema_version"], "schema_version", low=0)
        if version not in _TOP:
            raise self.fail(
                "schema_version",
                f"schema_version {version} is not known (this cip_bt reads "
                f"{' and '.join(map(str, _TOP))})",
            )
        self.mapping(raw, "", _TOP[version], optional=("sha256",))
        models_sha256 = self.sha(raw["models_sha256"], "models_sha256")
        models_file = MODELS_FILE_V1
        if version >= 2:
            models_file = self.text(raw["models_file"], "models_file")
            if models_file != f"models-{models_sha256[:16]}.npz":
                raise self.fail(
                    "models_file",
                    f"{models_file!r} is not models-<first 16 digits of models_sha256>.npz",
                )
        parameters = self.mapping(raw["parameters"], "parameters", tuple(DEFAULT_PARAMETERS))
        self.layout = self.state(raw["state"]) if version >= 5 else BASE_LAYOUT
        nodes = [
            self.node(x, f"nodes[{i}]", version) for i, x in enumerate(self.items(raw, "nodes"))
        ]
        known = {node.id for node in nodes}
        actions = [
            self.action(item, f"actions[{i}]", known, version)
            for i, item in enumerate(self.items(raw, "actions"))
        ]
        edits = [self.edit(x, f"edits[{i}]") for i, x in enumerate(self.items(raw, "edits"))]
        document = Document(
            label=self.label,
            version=version,
            layout=self.layout,
            models_file=models_file,
            models_sha256=models_sha256,
            name=self.task_name(raw["name"]),
            revision=self.integer(raw["revision"], "revision", low=0),
            parameters={k: self.number(v, f"parameters.{k}") for k, v in parameters.items()},
            nodes=nodes,
            actions=actions,
            edits=edits,
        )
        if version >= 2:
            self.checksum(raw)
        return document

    def checksum(self, raw: dict[str, Any]) -> None:
        if "sha256" not in raw:
            warnings.warn(
                f"{self.label}: no sha256 line; loaded as edited by hand "
                "(the next save writes a new checksum)",
                GraphFileWarning,
                stacklevel=5,
            )
            return
        expected = self.sha(raw["sha256"], "sha256")
        if document_sha256(raw) != expected:
            raise self.fail(
                "sha256",
                "the content differs from the checksum written when it was saved "
                "(damaged, or edited by hand); to accept a hand edit, delete the sha256 "
                "line: the next save writes a new one",
            )

    def state(self, item: Any) -> StateLayout:
        self.mapping(item, "state", _STATE)
        name = self.choice(item["layout"], "state.layout", tuple(LAYOUTS), "state layout")
        layout = LAYOUTS[name]
        for key, expected in layout.to_dict().items():
            if item[key] != expected:
                raise self.fail(
                    f"state.{key}",
                    f"{_kind(item[key])} is not the {name} layout's {expected} (the layout "
                    "this cip_bt knows by that name)",
                )
        return layout

    def node(self, item: Any, where: str, version: int) -> Node:
        self.mapping(item, where, _NODE_KEYS, optional=(*_DECISION, "modalities"))
        node_id = self.name(item["id"], f"{where}.id")
        kind = self.choice(item["kind"], f"{where}.kind", NODE_KINDS, "node kind")
        if kind == "merge" and version < 3:
            raise self.fail(f"{where}.kind", f"a merge node in schema {version} ({_NEW_IN_3})")
        own = {"decision": (*_DECISION, "modalities"), "merge": _SPLIT}.get(kind, ())
        for key in _NODE_KEYS[2:]:
            if key in item and key not in own:
                raise self.fail(f"{where}.{key}", f"a {kind} node has none")
        checked: dict[str, Any] = {"id": node_id, "kind": kind}
        if kind == "start" or kind == "end":
            return Node.from_dict(checked)
        required = _DECISION if kind == "decision" else _SPLIT
        self.mapping(item, where, _NODE_KEYS, optional=tuple(set(_NODE_KEYS) - {*_NODE, *required}))
        checked.update(self.split_fields(item, where))
        if kind == "decision":
            checked["modality"] = self.choice(
                item["modality"], f"{where}.modality", tuple(self.layout.modalities)
            )
            if "modalities" in item:
                checked["modalities"] = self.modalities(item, where, version)
        return Node.from_dict(checked)

    def split_fields(self, item: dict, where: str) -> dict[str, Any]:
        split_action, step, position = item["split_action"], item["split_step"], item["position"]
        if position is not None:
            if type(position) is not list or len(position) != 3:
                raise self.fail(f"{where}.position", "expected a list of 3 numbers or null")
            position = tuple(
                self.number(v, f"{where}.position[{i}]") for i, v in enumerate(position)
            )
        if split_action is not None:
            split_action = self.name(split_action, f"{where}.split_action")
        if step is not None:
            step = self.integer(step, f"{where}.split_step", low=1)
        return {"split_action": split_action, "split_step": step, "position": position}

    def modalities(self, item: dict, where: str, version: int) -> tuple[str, ...]:
        here = f"{where}.modalities"
        if version < 3:
            raise self.fail(here, f"in schema {version} ({_NEW_IN_3})")
        value = item["modalities"]
        if type(value) is not list or len(value) < 2:
            raise self.fail(here, f"expected a list of two or more modalities, got {_kind(value)}")
        names = tuple(
            self.choice(v, f"{here}[{i}]", tuple(self.layout.modalities), "modality")
            for i, v in enumerate(value)
        )
        if names[0] != item["modality"] or len(set(names)) != len(names):
            raise self.fail(
                here, f"{list(names)} must be distinct and begin with modality {item['modality']!r}"
            )
        return names

    def action(self, item: Any, where: str, known: set[str], version: int) -> dict[str, Any]:
        rule = ("threshold_rule",) if version >= 4 else ()
        if type(item) is not dict:
            self.mapping(item, where, _ACTION)  # refuses it, naming the field
        if "threshold_rule" in item and version < 4:
            raise self.fail(f"{where}.threshold_rule", f"in schema {version} ({_NEW_IN_4})")
        self.mapping(item, where, (*_ACTION, *rule, "retries"), optional=("retries",))
        entry: dict[str, Any] = {"where": where, "name": self.name(item["name"], f"{where}.name")}
        if rule:
            entry["threshold_rule"] = self.choice(
                item["threshold_rule"], f"{where}.threshold_rule", THRESHOLD_RULES, "rule"
            )
        if "retries" in item:
            if version < 3:
                raise self.fail(f"{where}.retries", f"in schema {version} ({_NEW_IN_3})")
            entry["retries"] = self.integer(item["retries"], f"{where}.retries", low=1)
        for role in ("source", "target"):
            ref = self.text(item[role], f"{where}.{role}")
            if ref not in known:
                raise self.fail(
                    f"{where}.{role}", f"dangling node id {ref!r} (nodes are {sorted(known)})"
                )
            entry[role] = ref
        entry["origin"] = self.choice(item["origin"], f"{where}.origin", ORIGINS)
        entry["n_steps"] = self.integer(item["n_steps"], f"{where}.n_steps", low=1)
        entry["n_trials"] = self.integer(item["n_trials"], f"{where}.n_trials", low=1)
        entry["duration_s"] = self.number(item["duration_s"], f"{where}.duration_s")
        thresholds = self.mapping(
            item["thresholds"], f"{where}.thresholds", tuple(self.layout.modalities)
        )
        entry["thresholds"] = {
            k: self.number(v, f"{where}.thresholds.{k}") for k, v in thresholds.items()
        }
        return entry

    def edit(self, item: Any, where: str) -> Edit:
        self.mapping(item, where, _EDIT)
        details, anomaly = item["details"], item["anomaly"]
        if type(details) is not dict:
            raise self.fail(f"{where}.details", f"expected a mapping, got {_kind(details)}")
        if anomaly is not None and type(anomaly) is not dict:
            raise self.fail(f"{where}.anomaly", f"expected a mapping or null, got {_kind(anomaly)}")
        for key, value in (("details", details), ("anomaly", anomaly)):
            try:
                check_plain(value, f"{where}.{key}")
            except GraphError as exc:
                raise GraphFileError(f"{self.label}: {exc}") from None
        checked = {
            "revision": self.integer(item["revision"], f"{where}.revision", low=1),
            "kind": self.choice(item["kind"], f"{where}.kind", EDIT_KINDS, "edit kind"),
            "summary": self.text(item["summary"], f"{where}.summary"),
            "details": details,
            "anomaly": anomaly,
        }
        return Edit.from_dict(checked)

    # -- typed fields --------------------------------------------------------------

    def mapping(self, value: Any, where: str, keys: tuple[str, ...], optional=()) -> dict:
        if type(value) is not dict:
            raise self.fail(where or "top level", f"expected a mapping, got {_kind(value)}")
        for key in value:
            if key not in keys:
                raise self.fail(_join(where, key), f"unknown key (expected {', '.join(keys)})")
        for key in keys:
            if key not in value and key not in optional:
                raise self.fail(_join(where, key), "missing")
        return value

    def items(self, raw: dict, key: str) -> list:
        if type(raw[key]) is not list:
            raise self.fail(key, f"expected a list, got {_kind(raw[key])}")
        return raw[key]

    def text(self, value: Any, where: str) -> str:
        if type(value) is not str:
            raise self.fail(where, f"expected a string, got {_kind(value)}")
        return value

    def name(self, value: Any, where: str) -> str:
        try:
            return check_name(self.text(value, where), "a name")
        except GraphError as exc:
            raise self.fail(where, str(exc)) from None

    def task_name(self, value: Any) -> str:
        try:
            return check_task_name(self.text(value, "name"))
        except GraphError as exc:
            raise self.fail("name", str(exc).removeprefix("name ")) from None

    def choice(self, value: Any, where: str, choices: tuple[str, ...], what: str = "") -> str:
        if type(value) is not str or value not in choices:
            what = what or where.rsplit(".", 1)[-1]
            raise self.fail(
                where, f"unknown {what} {value!r} (expected one of {', '.join(choices)})"
            )
        return value

    def integer(self, value: Any, where: str, *, low: int) -> int:
        if type(value) is not int:
            raise self.fail(where, f"expected an integer, got {_kind(value)}")
        if value < low:
            raise self.fail(where, f"expected an integer >= {low}, got {value}")
        return value

    def number(self, value: Any, where: str) -> float:
        if type(value) not in (int, float) or not math.isfinite(value):
            raise self.fail(where, f"expected a finite number, got {_kind(value)}")
        return float(value)

    def sha(self, value: Any, where: str) -> str:
        if type(value) is not str or not _SHA256.match(value):
            raise self.fail(where, f"expected 64 lowercase hex digits, got {_kind(value)}")
        return value


def _join(where: str, key: Any) -> str:
    return f"{where}.{key}" if where else str(key)


def _kind(value: Any) -> str:
    shown = repr(value)
    shown = shown if len(shown) <= 40 else shown[:37] + "..."
    return f"{type(value).__name__} {shown}"
