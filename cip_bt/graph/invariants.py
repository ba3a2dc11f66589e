"""What a valid task graph is: its invariants, checked at the door, by its constructor
and by every edit.

A graph that passes these checks can be saved and loads back equal (a save runs the
loader's checks again before it writes). The checks only read their arguments; on
failure they raise :class:`GraphError` naming the argument or the field, and the graph
being edited is unchanged.

**Fields** (:func:`check_parts`, :func:`check_graph`):

* names of actions and nodes: a letter, then letters, digits, ``_``, ``.`` or ``-``;
* the task's name (:func:`check_task_name`): 1 to :data:`MAX_TASK_NAME_LENGTH`
  printable characters (``str.isprintable()``: no control or format characters, no
  line breaks), not beginning or ending with a space: it is printed and drawn;
* parameters: exactly ``consecutive`` (e, a positive integer) and ``alpha`` (in (0, 1));
* models: :class:`~cip_bt.learning.ActionModel` with finite float64 arrays of their
  layout's state, and one state layout, sample rate and noise floor for the whole
  graph (the graph's layout is its models', :func:`graph_layout`);
* decision states: one or more distinct modalities of the graph's layout (``modality``
  the first), the split
  action and split step, a finite position; merge nodes: the split action and step and
  a position, no modality; start and end nodes carry none of these;
* actions: an origin, a model as above, ``retries`` None or an int >= 1 (a back
  edge; :data:`DEFAULT_RETRIES` when a merge makes one).

**Plain values** (:func:`check_plain`, :func:`check_record`): the edit log and anomaly
records hold None, bool, int, finite float, str, lists and mappings with str keys,
nested at most 32 deep: what YAML (and JSON) write and read back unchanged.

**Structure** (:func:`check_structure`):

* links: the start node has one outgoing and no incoming action; a decision state one
  or more incoming and outgoing actions; a merge node two or more incoming actions and
  one outgoing action; an end node none outgoing; every action's nodes exist;
* forward actions (``retries`` None) form no cycle, every node is reachable from the
  start along them, and every node but an end node leaves by one of them, so every
  path ends at an end node;
* back edges (``retries`` a positive int) close loops and nothing else: each leads to a
  decision state or merge node that every forward path from the start to the back
  edge passes through (it dominates the back edge's source). So every cycle runs
  through a back edge, and a compiled loop restarts a subtree that encloses the back
  edge, at most ``retries`` times per run. A cycle of forward actions alone, which
  nothing bounds, is refused;
* a decision state's or merge node's split step is at least the length of its first
  forward incoming action (the split action up to the node).
"""

from __future__ import annotations

import math
import re
import weakref
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from typing import Any, TypeVar

import numpy as np

from cip_bt.errors import GraphError
from cip_bt.graph.parts import Edit, GraphParts
from cip_bt.learning import DEFAULT_CONSECUTIVE, ActionModel
from cip_bt.records import plain
from cip_bt.state import BASE_LAYOUT, StateLayout
from cip_bt.validation import check_scalar

NODE_KINDS = ("start", "end", "decision", "merge")
"""The kinds of nodes a task graph holds."""

ORIGINS = ("demonstration", "split", "extension", "refinement")
"""How an action came to be: the latest edit that gave it its model."""

EDIT_KINDS = ("create", "split", "add_action", "extend", "refine", "add_branch", "merge")
"""The kinds of entries of the edit log."""

DEFAULT_RETRIES = 3
"""How many times a back edge made by a merge may restart its loop in one run: a part
that is late three times in a row means something else is wrong, and a person should
look. Each back edge's own ``retries`` is what counts."""

DEFAULT_PARAMETERS: dict[str, float] = {"consecutive": DEFAULT_CONSECUTIVE, "alpha": 1.0 / 3.0}
"""Anomaly run length e and decision-state placement alpha (Sect. 4.3)."""

MAX_TASK_NAME_LENGTH = 100
"""The longest task name: one line of a terminal, a picture's title."""

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_.-]*$")


def check_parts(parts: GraphParts) -> GraphParts:
    """The parts as a task graph holds them, or GraphError: what the graph's constructor
    checks, also run on a saved graph's parts before it is written.

    The result has unique node ids and action names, the default parameters filled
    in, an int revision and the edit log with plain details and anomalies.
    """
    nodes, actions = list(parts.nodes), list(parts.actions)
    node_map = _unique(nodes, "node id", lambda n: n.id)
    action_map = _unique(actions, "action name", lambda a: a.name)
    params = check_parameters(parts.parameters)
    revision = check_revision(parts.revision)
    edits = check_edits(list(parts.edits), revision)
    check_graph(node_map, action_map)
    return GraphParts(
        nodes=nodes,
        actions=actions,
        name=check_task_name(parts.name),
        parameters=params,
        revision=revision,
        edits=edits,
    )


def check_name(name: Any, what: str) -> str:
    """Return ``name`` if it is a valid action or node name, else raise GraphError."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise GraphError(
            f"{what} must start with a letter and hold only letters, digits, '_', '.' "
            f"or '-', got {name!r}"
        )
    return name


def check_task_name(name: Any, what: str = "name") -> str:
    """Return ``name`` if it is a valid task name (see the module), else raise GraphError
    naming ``what``."""
    if not isinstance(name, str):
        raise GraphError(f"{what} must be a str, got {type(name).__name__}")
    if not 1 <= len(name) <= MAX_TASK_NAME_LENGTH:
        raise GraphError(
            f"{what} must have 1 to {MAX_TASK_NAME_LENGTH} characters, got {len(name)}"
        )
    if not name.isprintable():
        bad = next(c for c in name if not c.isprintable())
        raise GraphError(
            f"{what} {name!r} holds the character {bad!r} (U+{ord(bad):04X}); a task "
            "name holds printable characters only: no control or format characters, no "
            "line breaks"
        )
    if name != name.strip():
        raise GraphError(f"{what} {name!r} begins or ends with a space")
    return name


def check_parameters(parameters: Mapping[str, Any] | None) -> dict[str, float]:
    """The defaults updated by ``parameters``; unknown keys and bad values raise."""
    if parameters is not None and not isinstance(parameters, Mapping):
        raise GraphError(f"parameters must be a mapping, got {type(parameters).__name__}")
    unknown = sorted(str(k) for k in (parameters or {}) if k not in DEFAULT_PARAMETERS)
    if unknown:
        raise GraphError(
            f"parameters: unknown key {unknown[0]!r} (known: {', '.join(DEFAULT_PARAMETERS)})"
        )
    params = dict(DEFAULT_PARAMETERS)
    params.update(parameters or {})
    for key, value in params.items():
        _scalar(value, f"parameters.{key}", float)
    consecutive = params["consecutive"]
    if int(consecutive) != consecutive or consecutive < 1:
        raise GraphError(f"parameters.consecutive must be a positive integer, got {consecutive}")
    _scalar(params["alpha"], "parameters.alpha", float, min_val=0, max_val=1, open=True)
    return params


def check_revision(revision: Any) -> int:
    """Return ``revision`` as an int if it is a non-negative integer (TypeError if it is
    not an int)."""
    return int(_scalar(revision, "revision", int, min_val=0))


# Models are immutable (read-only arrays, attributes that cannot be set), so a model found
# valid stays valid: remembered by identity while it lives, with its sample rate and
# noise floor for check_compatible. Every edit checks the whole graph; this makes that
# check cost the new models' arrays only.
_VALID: dict[int, tuple[weakref.ref, tuple[float, bytes]]] = {}


def _forget(key: int) -> Callable[[weakref.ref], None]:
    def forget(_: weakref.ref) -> None:
        _VALID.pop(key, None)

    return forget


def _valid_signature(model: ActionModel) -> tuple[float, bytes] | None:
    known = _VALID.get(id(model))
    if known is not None and known[0]() is model:
        return known[1]
    return None


def check_model(model: Any, what: str) -> ActionModel:
    """Raise GraphError unless ``model`` is a complete, finite model of its layout's state.

    A model that passed once is not checked again (models are immutable).
    """
    if not isinstance(model, ActionModel):
        raise GraphError(f"{what} must be an ActionModel, got {type(model).__name__}")
    if _valid_signature(model) is None:
        _check_model_fields(model, what)
        key = id(model)
        signature = (float(model.rate_hz), model.noise_floor.tobytes())
        _VALID[key] = (weakref.ref(model, _forget(key)), signature)
    return model


def _check_model_fields(model: ActionModel, what: str) -> None:
    mean = model.mean
    layout = model.layout
    dim = layout.dim
    if not isinstance(mean, np.ndarray) or mean.ndim != 2 or mean.shape[1] != dim:
        raise GraphError(
            f"{what} has a mean of shape {np.shape(mean)}; expected (N, {dim}) "
            f"(the {dim}-D state)"
        )
    n = len(mean)
    if n < 1 or model.n_steps != n:
        raise GraphError(f"{what} has n_steps {model.n_steps} and {n} mean samples")
    shapes = {"mean": (n, dim), "cov": (n, dim, dim)}
    shapes.update(whitening=shapes["cov"], noise_floor=(dim,))
    for key, shape in shapes.items():
        _check_array(getattr(model, key), shape, f"{what} {key}")
    if not (model.noise_floor > 0).all():
        raise GraphError(f"{what} noise_floor must be > 0 in every dimension")
    trials = model.trials
    if not isinstance(trials, (list, tuple)) or not trials:
        raise GraphError(f"{what} must hold a non-empty sequence of trials")
    for i, trial in enumerate(trials):
        _check_array(trial, (n, dim), f"{what} trials[{i}]")
    thresholds = model.thresholds
    names = list(layout.modalities)
    if not isinstance(thresholds, Mapping) or list(thresholds) != names:
        keys = list(thresholds) if isinstance(thresholds, Mapping) else thresholds
        raise GraphError(f"{what} thresholds must name {names} in order, got {keys}")
    for name, value in thresholds.items():
        if not (_is_real(value) and math.isfinite(value) and value > 0):
            raise GraphError(f"{what} threshold {name} must be finite and > 0, got {value!r}")
    for key in ("rate_hz", "components_per_second"):
        value = getattr(model, key)
        if not (_is_real(value) and math.isfinite(value) and value > 0):
            raise GraphError(f"{what} {key} must be finite and > 0, got {value!r}")
    if isinstance(model.seed, bool) or not isinstance(model.seed, (int, np.integer)):
        raise GraphError(f"{what} seed must be an int, got {model.seed!r}")


def check_compatible(model: ActionModel, reference: ActionModel, what: str, of: str) -> None:
    """Raise GraphError unless ``model`` has the state layout, sample rate and noise floor
    of ``reference``."""
    mine, theirs = _valid_signature(model), _valid_signature(reference)
    if mine is not None and mine == theirs:
        return
    if model.layout != reference.layout:
        raise GraphError(
            f"{what} has the {model.layout.describe()} state layout; {of} the "
            f"{reference.layout.describe()} one (a graph's models share one layout)"
        )
    if float(model.rate_hz) != float(reference.rate_hz):
        raise GraphError(f"{what} is sampled at {model.rate_hz} Hz; {of} at {reference.rate_hz} Hz")
    if not np.array_equal(model.noise_floor, reference.noise_floor):
        dims = np.flatnonzero(model.noise_floor != reference.noise_floor).tolist()
        raise GraphError(f"{what} has another noise floor than {of} (dimensions {dims} differ)")


def check_edits(edits: Sequence[Any], revision: int) -> list[Edit]:
    """The edit log with plain details and anomalies; revisions increase up to ``revision``."""
    out = []
    last = 0
    for i, edit in enumerate(edits):
        where = f"edits[{i}]"
        if not isinstance(edit, Edit):
            raise GraphError(f"{where} must be an Edit, got {type(edit).__name__}")
        number = edit.revision
        if isinstance(number, bool) or not isinstance(number, (int, np.integer)):
            raise GraphError(f"{where}.revision must be an int, got {number!r}")
        if not last < number <= revision:
            raise GraphError(
                f"{where}.revision must be in ({last}, {revision}] (revisions increase "
                f"up to the graph's revision), got {number}"
            )
        last = int(number)
        if edit.kind not in EDIT_KINDS:
            raise GraphError(f"{where}.kind must be one of {EDIT_KINDS}, got {edit.kind!r}")
        if not isinstance(edit.summary, str):
            raise GraphError(f"{where}.summary must be a str, got {type(edit.summary).__name__}")
        details = check_record(edit.details, f"{where}.details")
        anomaly = None if edit.anomaly is None else check_record(edit.anomaly, f"{where}.anomaly")
        out.append(replace(edit, revision=last, details=details, anomaly=anomaly))
    return out


def check_graph(nodes: Mapping[str, Any], actions: Mapping[str, Any]) -> None:
    """Raise GraphError unless the nodes and actions form a valid task graph: the
    fields of every node and action here, the structure in
    :func:`~cip_bt.graph.invariants.check_structure`."""
    starts = [n.id for n in nodes.values() if n.kind == "start"]
    if len(starts) != 1:
        raise GraphError(f"a task graph needs exactly one start node, found {starts}")
    layout = graph_layout(actions.values())
    for node in nodes.values():
        _check_node(node, layout)
    reference = None
    for act in actions.values():
        _check_action(act, reference)
        reference = reference or act
    check_structure(nodes, actions, starts[0])


def _scalar(value: Any, name: str, kind: type, *, open: bool = False, **bounds: Any) -> Any:
    """:func:`~cip_bt.validation.check_scalar`, a bad value being a GraphError."""
    try:
        return check_scalar(
            value, name, kind, include_boundaries="neither" if open else "both", **bounds
        )
    except ValueError as exc:
        raise GraphError(str(exc)) from None


_Item = TypeVar("_Item")


def _unique(items: Sequence[_Item], what: str, key: Callable[[_Item], str]) -> dict[str, _Item]:
    mapping = {key(item): item for item in items}
    keys = [key(item) for item in items]
    if len(keys) != len(mapping):
        dupes = sorted({k for k in keys if keys.count(k) > 1})
        raise GraphError(f"duplicate {what}s: {dupes}")
    return mapping


def graph_layout(actions: Iterable[Any]) -> StateLayout:
    """A graph's state layout: that of its first action's model (every model of a valid
    graph has it), the base layout for a graph without models."""
    for act in actions:
        model = getattr(act, "model", None)
        if isinstance(model, ActionModel):
            return model.layout
        break
    return BASE_LAYOUT


def _check_node(node: Any, layout: StateLayout) -> None:
    check_name(node.id, "node id")
    if node.kind not in NODE_KINDS:
        raise GraphError(
            f"node {node.id!r} has unknown kind {node.kind!r}; expected one of {NODE_KINDS}"
        )
    fields = {
        "modality": node.modality,
        "modalities": node.modalities or None,
        "split_action": node.split_action,
        "split_step": node.split_step,
        "position": node.position,
    }
    allowed = {"decision": set(fields), "merge": {"split_action", "split_step", "position"}}
    given = [k for k, v in fields.items() if v is not None and k not in allowed.get(node.kind, ())]
    if given:
        only = "decision states" if given[0].startswith("modalit") else "decision and merge nodes"
        raise GraphError(f"{node.kind} node {node.id!r} has {given[0]}; only {only} have one")
    if node.kind not in allowed:
        return
    where = what(node)
    if node.kind == "decision":
        _check_modalities(node, where, layout)
    if node.split_action is not None:
        check_name(node.split_action, f"{where} split_action")
    step = node.split_step
    if step is not None and (
        isinstance(step, bool) or not isinstance(step, (int, np.integer)) or step < 1
    ):
        raise GraphError(f"{where} split_step must be an int >= 1, got {step!r}")
    position = node.position
    if position is not None and not (
        isinstance(position, (tuple, list))
        and len(position) == 3
        and all(_is_real(v) and math.isfinite(v) for v in position)
    ):
        raise GraphError(f"{where} position must be three finite numbers, got {position!r}")


def _check_modalities(node: Any, where: str, layout: StateLayout) -> None:
    if node.modality is None:
        raise GraphError(f"{where} has no modality")
    modalities = node.modalities
    if not isinstance(modalities, tuple) or not modalities:
        raise GraphError(f"{where} modalities must be a non-empty tuple, got {modalities!r}")
    for modality in (node.modality, *modalities):
        if not isinstance(modality, str) or modality not in layout.modalities:
            raise GraphError(
                f"{where} modality must be one of {sorted(layout.modalities)} (the graph's "
                f"{layout.name} layout), got {modality!r}"
            )
    if modalities[0] != node.modality:
        raise GraphError(
            f"{where} modality {node.modality!r} must be the first of its modalities "
            f"{list(modalities)}"
        )
    if len(set(modalities)) != len(modalities):
        raise GraphError(f"{where} names a modality twice: {list(modalities)}")


def _check_action(act: Any, reference: Any) -> None:
    check_name(act.name, "action name")
    if act.origin not in ORIGINS:
        raise GraphError(f"action {act.name!r} origin must be one of {ORIGINS}, got {act.origin!r}")
    retries = act.retries
    if retries is not None and (
        isinstance(retries, bool) or not isinstance(retries, (int, np.integer)) or retries < 1
    ):
        raise GraphError(
            f"action {act.name!r} retries must be None or an int >= 1, got {retries!r}"
        )
    check_model(act.model, f"action {act.name!r} model")
    if reference is not None:
        check_compatible(
            act.model, reference.model, f"action {act.name!r} model", f"action {reference.name!r}"
        )


def _check_array(value: Any, shape: tuple[int, ...], what: str) -> None:
    if not isinstance(value, np.ndarray) or value.shape != shape:
        raise GraphError(f"{what} must have shape {shape}, got {np.shape(value)}")
    if value.dtype != np.float64:
        raise GraphError(f"{what} must be float64, got {value.dtype}")
    if not np.isfinite(value).all():
        raise GraphError(f"{what} holds NaN or inf")


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


# -- plain values ----------------------------------------------------------------

_PLAIN_DEPTH = 32


def check_record(value: Any, what: str) -> dict[str, Any]:
    """The plain form (:func:`cip_bt.records.plain`) of a mapping that YAML can save.

    Raises:
        GraphError: ``value`` is not a mapping, or holds something other than None,
            bool, int, finite float, str, lists and mappings with str keys.
    """
    if not isinstance(value, Mapping):
        raise GraphError(f"{what} must be a mapping, got {type(value).__name__}")
    out = plain(dict(value))
    check_plain(out, what)
    return out


def check_plain(value: Any, what: str) -> None:
    """Raise GraphError unless ``value`` is made of None, bool, int, finite float, str,
    lists and dicts with str keys only (what YAML and JSON write and read unchanged)."""
    _check_plain(value, what, 0)


def _check_plain(value: Any, where: str, depth: int) -> None:
    if depth > _PLAIN_DEPTH:
        raise GraphError(f"{where}: nested deeper than {_PLAIN_DEPTH} levels")
    kind = type(value)
    if value is None or kind in (bool, int):
        return
    if kind is float:
        if not math.isfinite(value):
            raise GraphError(f"{where}: {value} is not finite and cannot be saved")
        return
    if kind is str:
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise GraphError(f"{where}: {value!r} is not valid Unicode text") from None
        return
    if kind is list:
        for i, item in enumerate(value):
            _check_plain(item, f"{where}[{i}]", depth + 1)
        return
    if kind is dict:
        for key, item in value.items():
            if type(key) is not str:
                raise GraphError(f"{where}: key {key!r} is not a str")
            _check_plain(key, f"{where} key {key!r}", depth + 1)
            _check_plain(item, f"{where}[{key!r}]", depth + 1)
        return
    raise GraphError(
        f"{where}: a {kind.__name__} cannot be saved (use None, bool, int, float, str, "
        f"lists and mappings)"
    )


# -- structure -------------------------------------------------------------------

def what(node: Any) -> str:
    """How messages name a node: "decision state 'ds1'", "merge node 'm1'"."""
    return (
        f"decision state {node.id!r}"
        if node.kind == "decision"
        else f"{node.kind} node {node.id!r}"
    )


def check_structure(nodes: Mapping[str, Any], actions: Mapping[str, Any], start: str) -> None:
    """Raise GraphError unless the nodes and actions, their fields checked, link up as a
    task graph from the start node ``start`` (see the module)."""
    leaving: dict[str, list[str]] = {n: [] for n in nodes}
    entering: dict[str, list[str]] = {n: [] for n in nodes}
    for act in actions.values():
        for end, role in ((act.source, "source"), (act.target, "target")):
            if end not in nodes:
                raise GraphError(f"action {act.name!r} has unknown {role} node {end!r}")
        leaving[act.source].append(act.name)
        entering[act.target].append(act.name)
    for node in nodes.values():
        _check_links(node, leaving[node.id], entering[node.id], actions)
        forward = [a for a in entering[node.id] if actions[a].retries is None]
        if node.kind in ("decision", "merge") and node.split_step is not None and forward:
            incoming = actions[forward[0]]
            if node.split_step < incoming.n_steps:
                raise GraphError(
                    f"{what(node)} has split_step {node.split_step}, fewer "
                    f"than the {incoming.n_steps} steps of its incoming action "
                    f"{incoming.name!r} (the split action up to the node)"
                )
    forward_leaving = forward_links(nodes, actions)
    _check_acyclic_and_reachable(nodes, actions, forward_leaving, start)
    for act in actions.values():
        if act.retries is not None:
            _check_back_edge(act, nodes, actions, forward_leaving, start)


def forward_links(nodes: Mapping[str, Any], actions: Mapping[str, Any]) -> dict[str, list[str]]:
    """For each node, the names of the forward actions (not back edges) leaving it."""
    out: dict[str, list[str]] = {n: [] for n in nodes}
    for act in actions.values():
        if act.retries is None and act.source in out:
            out[act.source].append(act.name)
    return out


def reachable(
    actions: Mapping[str, Any],
    leaving: Mapping[str, list[str]],
    start: str,
    *,
    avoid: str | None = None,
) -> set[str]:
    """The nodes reachable from ``start`` along the actions ``leaving`` lists per node,
    never entering ``avoid`` (``start`` included unless it is ``avoid``)."""
    if start == avoid:
        return set()
    seen = {start}
    todo = [start]
    while todo:
        for name in leaving[todo.pop()]:
            target = actions[name].target
            if target not in seen and target != avoid:
                seen.add(target)
                todo.append(target)
    return seen


def _check_back_edge(
    act: Any,
    nodes: Mapping[str, Any],
    actions: Mapping[str, Any],
    leaving: Mapping[str, list[str]],
    start: str,
) -> None:
    target = nodes[act.target]
    where = f"back edge {act.name!r} (retries {act.retries})"
    if target.kind not in ("decision", "merge"):
        raise GraphError(
            f"{where} leads to the {target.kind} node {target.id!r}; a back edge leads "
            "to a decision state or merge node"
        )
    if act.source not in reachable(actions, leaving, target.id):
        raise GraphError(
            f"{where} leads from {act.source!r} to {target.id!r}, which does not come "
            f"before it: a back edge leads back to an earlier node (make it a forward "
            f"action: retries None)"
        )
    if act.source in reachable(actions, leaving, start, avoid=target.id):
        raise GraphError(
            f"{where} leads to {target.id!r}, but a path from the start reaches "
            f"{act.source!r} without passing {target.id!r}; a loop must enclose its "
            "back edge"
        )


def _check_links(
    node: Any, leaving: list[str], entering: list[str], actions: Mapping[str, Any]
) -> None:
    if node.kind == "end" and leaving:
        raise GraphError(f"end node {node.id!r} has outgoing actions {leaving}")
    if node.kind != "end" and not any(actions[a].retries is None for a in leaving):
        lack = "no outgoing action" if not leaving else f"only back edges leaving it {leaving}"
        raise GraphError(
            f"{what(node)} has {lack}; every node but an end node leaves by a forward "
            "action, so every path can end"
        )
    if node.kind == "start" and entering:
        raise GraphError(f"start node {node.id!r} has incoming actions {entering}")
    if node.kind == "start" and len(leaving) != 1:
        raise GraphError(
            f"start node {node.id!r} must have exactly one outgoing action, has {leaving}"
        )
    if node.kind == "decision" and not entering:
        raise GraphError(f"decision state {node.id!r} has no incoming action")
    if node.kind == "merge" and (len(entering) < 2 or len(leaving) != 1):
        raise GraphError(
            f"merge node {node.id!r} must have two or more incoming actions and exactly "
            f"one outgoing action, has incoming {entering} and outgoing {leaving}"
        )


def _check_acyclic_and_reachable(
    nodes: Mapping[str, Any],
    actions: Mapping[str, Any],
    leaving: Mapping[str, list[str]],
    start: str,
) -> None:
    # Depth-first search along the forward actions finds cycles and unreachable nodes.
    seen: set[str] = set()
    on_path: set[str] = set()
    targets = {name: act.target for name, act in actions.items()}

    def visit(node: str) -> None:
        if node in on_path:
            raise GraphError(
                f"the task graph has a cycle through node {node!r} with no back edge "
                "(an action with a retry limit) to bound it"
            )
        if node in seen:
            return
        seen.add(node)
        on_path.add(node)
        for name in leaving[node]:
            visit(targets[name])
        on_path.discard(node)

    visit(start)
    unreachable = sorted(set(nodes) - seen)
    if unreachable:
        raise GraphError(f"nodes not reachable from the start: {unreachable}")
