"""The edits of a task graph (Sect. 4.3), Eq. 5, and where a new action belongs.

**Edits.** Each is a function from node and action maps to a :class:`Change`: it checks
its arguments and builds the new maps; the maps it is given are never changed.
:class:`~cip_bt.graph.TaskGraph` runs it, checks the resulting graph and only then
commits the change (a new revision and an edit-log entry), so a failed edit leaves the
graph as it was. Graph extension places its decision state at Eq. 5's
``t_alpha = t_thresh + alpha * e`` (:func:`split_step`).

Two rules decide what an edit does with what the user taught at an anomaly.

**A new branch** (:func:`branch_decision`). An anomaly in an action that leaves a
decision state, first over threshold within e steps (``consecutive``) of the action's
start, was sensed before the branch moved on from the state: the situation differs
already at the decision state, which chose this branch for want of a better one. The
new action then becomes another branch of that decision state
(:meth:`~cip_bt.graph.TaskGraph.add_branch`) instead of splitting the branch a few
steps later, where decision states would pile up in a chain. Later anomalies split
the action as before (Eq. 5).

**A merge** (:func:`merge_match`). A new action ends the task, as every demonstration
does that finishes it. One that ends elsewhere, in a state the task has been in, should
go on from there as the task does: the user backed off to try again, or a recovery
rejoined the nominal motion. The test, with the Mahalanobis distance the monitor uses:

1. ``x`` is the mean of the new action's last :data:`END_SAMPLES` mean samples (its
   quaternion the normalised mean on one hemisphere);
2. the end state is a state too: if ``x`` lies within every threshold of the last step
   of another action that reaches an end node, the new action ends where the task
   ends and nothing is offered;
3. otherwise ``x`` is compared with every step k of every other action: per modality
   the ratio ``D_M(x; mean_k, cov_k) / epsilon``, with that action's own thresholds
   (Eqs. 2-4), so "within every threshold" means what it means to the monitor: a state
   that action has been seen in. Steps qualify when each part of a split there keeps
   at least e steps (``e <= k <= N - 1 - e``), so that each can still sense an anomaly,
   and step 0 of an action leaving a decision state or merge node (the node itself, no
   split). The start state never qualifies: the task does not begin again;
4. the match is the step whose largest ratio is smallest, if that ratio is at most
   :data:`MERGE_THRESHOLD` (1, the monitor's own bound).

A match is only offered: the teacher decides (``Teacher.merge``).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cip_bt.errors import GraphError
from cip_bt.graph.invariants import (
    DEFAULT_RETRIES,
    check_compatible,
    check_model,
    check_name,
    check_record,
    forward_links,
    graph_layout,
    reachable,
)
from cip_bt.graph.parts import Action, Node, Position
from cip_bt.learning import ActionModel
from cip_bt.learning.distance import distances
from cip_bt.state import ORIENTATION, POSITION, quat_align
from cip_bt.validation import check_scalar

Nodes = Mapping[str, Node]
Actions = Mapping[str, Action]

MERGE_THRESHOLD = 1.0
"""The largest D_M / epsilon, in every modality, of a state a new action may merge into."""

END_SAMPLES = 10
"""How many of a new action's last mean samples (0.2 s at 50 Hz) make its end state."""


def split_step(t_thresh: int, *, consecutive: int, alpha: float) -> int:
    """The step where a decision state goes, Eq. 5: ``t_alpha = t_thresh + alpha * e``.

    Rounded to the nearest step; with ``0 < alpha < 1`` it lies in
    ``[t_thresh, t_anomaly]`` where ``t_anomaly = t_thresh + e - 1``.

    Raises:
        TypeError: ``t_thresh`` or ``consecutive`` not an int, ``alpha`` not a number.
        ValueError: ``alpha`` not in (0, 1), ``consecutive`` below 1.
    """
    check_scalar(t_thresh, "t_thresh", int)
    check_scalar(alpha, "alpha", float, min_val=0, max_val=1, include_boundaries="neither")
    check_scalar(consecutive, "consecutive", int, min_val=1)
    return int(t_thresh) + min(int(round(alpha * consecutive)), consecutive - 1)




@dataclass(frozen=True)
class Change:
    """What an edit makes: the new maps, its log entry's fields, and what it returns.

    Attributes:
        nodes: the nodes after the edit.
        actions: the actions after the edit.
        kind: the edit's kind for the log ("split", "add_action", "extend", "refine",
            "add_branch", "merge").
        summary: one line for a person.
        details: the edit's arguments and results.
        result: the new decision state's id or action's name ("" for a refinement).
    """

    nodes: dict[str, Node]
    actions: dict[str, Action]
    kind: str
    summary: str
    details: dict[str, Any]
    result: str = ""


def split(nodes: Nodes, actions: Actions, action: str, t: int, *, modality: str) -> Change:
    """Split ``action`` at step ``t`` around a new decision state (Fig. 3g)."""
    new_nodes, new_actions, details = split_action(nodes, actions, action, t, modality=modality)
    summary = (
        f"split {action} at step {details['t']} into {details['head']} and "
        f"{details['tail']} around {details['decision']} ({modality})"
    )
    return Change(new_nodes, new_actions, "split", summary, details, details["decision"])


def add_action(
    nodes: Nodes, actions: Actions, decision: str, model: ActionModel, *, name: str | None
) -> Change:
    """Attach ``model`` as a new action leaving ``decision`` for the end (Fig. 3h)."""
    new_actions, name = attach_action(nodes, actions, decision, model, name=name)
    summary = f"added {name} ({model.n_steps} steps) leaving {decision}"
    details = {"decision": decision, "action": name}
    return Change(dict(nodes), new_actions, "add_action", summary, details, name)


def extend(
    nodes: Nodes,
    actions: Actions,
    action: str,
    fields: Mapping[str, Any],
    model: ActionModel,
    *,
    alpha: float,
    consecutive: int,
    name: str | None,
) -> Change:
    """Graph extension (Eq. 5): split at ``t_alpha = t_thresh + alpha * e`` on the
    anomaly's modality and attach ``model``; ``fields`` are :func:`anomaly_fields`'."""
    if fields.get("action") not in (None, action):
        raise GraphError(f"anomaly was sensed in action {fields['action']!r}, not in {action!r}")
    try:
        t_alpha = split_step(fields["t_thresh"], consecutive=consecutive, alpha=alpha)
    except ValueError as exc:
        raise GraphError(str(exc)) from None
    new_nodes, new_actions, details = split_action(
        nodes, actions, action, t_alpha, modality=fields["modality"]
    )
    decision = details["decision"]
    new_actions, new = attach_action(new_nodes, new_actions, decision, model, name=name)
    details.update({"action": new, "alpha": alpha})
    summary = (
        f"extended at {action} step {t_alpha}: {details['head']} -> {decision} "
        f"({fields['modality']}) -> {details['tail']} | {new}"
    )
    return Change(new_nodes, new_actions, "extend", summary, details, decision)


def refine(nodes: Nodes, actions: Actions, current: Action, trial: np.ndarray) -> Change:
    """Re-encode the action ``current`` with one more trial (action refinement)."""
    model = current.model.refine(trial)
    new_actions = dict(actions)
    new_actions[current.name] = replace(current, model=model, origin="refinement")
    summary = (
        f"refined {current.name} with a trial of {len(trial)} samples "
        f"({len(model.trials)} trials now)"
    )
    details = {"action": current.name, "n_trials": len(model.trials)}
    return Change(dict(nodes), new_actions, "refine", summary, details)


def add_branch(
    nodes: Nodes,
    actions: Actions,
    decision: str,
    model: ActionModel,
    *,
    modality: str,
    name: str | None,
) -> Change:
    """A new branch of ``decision`` for an anomaly of ``modality`` early in one of its
    branches: ``model`` leaves it for the end, and the state decides on ``modality``
    too if it did not yet (see :meth:`~cip_bt.graph.TaskGraph.add_branch`)."""
    try:
        graph_layout(actions.values()).check_modality(modality)
    except ValueError as exc:
        raise GraphError(f"anomaly modality: {exc}") from None
    new_actions, new = attach_action(nodes, actions, decision, model, name=name)
    node = nodes[decision]
    new_nodes = dict(nodes)
    added = modality not in node.modalities
    if added:
        new_nodes[decision] = replace(node, modalities=(*node.modalities, modality))
    modalities = new_nodes[decision].modalities
    branches = [a.name for a in new_actions.values() if a.source == decision]
    summary = (
        f"added {new} ({model.n_steps} steps) as branch {len(branches)} of {decision} "
        f"({'+'.join(modalities)}): {' | '.join(branches)}"
    )
    details = {
        "decision": decision,
        "action": new,
        "modality": modality,
        "modalities": list(modalities),
        "branches": branches,
    }
    return Change(new_nodes, new_actions, "add_branch", summary, details, new)


def merge(
    nodes: Nodes,
    actions: Actions,
    action: str,
    into: str,
    step: int,
    *,
    retries: int | None,
) -> Change:
    """Let ``action`` end at step ``step`` of ``into`` (see
    :meth:`~cip_bt.graph.TaskGraph.merge`): split ``into`` there around a merge node
    (step 0 of an action leaving a decision state or merge node is that node), and
    retarget ``action`` to the node; a back edge when the node comes before ``action``."""
    for name in (action, into):
        if name not in actions:
            raise GraphError(f"unknown action {name!r}; the graph has {sorted(actions)}")
    if action == into:
        raise GraphError(f"cannot merge {action!r} into itself")
    current = actions[action]
    if nodes[current.target].kind != "end":
        raise GraphError(
            f"only an action that ends the task can be merged; {action!r} leads to "
            f"{current.target!r}"
        )
    check_scalar(step, "step", int)
    step = int(step)
    source = nodes[actions[into].source]
    if step == 0 and source.kind in ("decision", "merge"):
        new_nodes, new_actions = dict(nodes), dict(actions)
        node = source.id
        details: dict[str, Any] = {"node": node}
    else:
        new_nodes, new_actions, details = split_action(nodes, actions, into, step, modality=None)
        node = details["merge"]
        details["node"] = node
    leaving = forward_links(new_nodes, {k: v for k, v in new_actions.items() if k != action})
    loop = current.source in reachable(new_actions, leaving, node)
    if not loop and retries is not None:
        raise GraphError(
            f"{node!r} does not come before {action!r}: merging there makes no loop, so "
            "there is no retry limit to give"
        )
    if loop:
        retries = DEFAULT_RETRIES if retries is None else retries
        check_scalar(retries, "retries", int)  # a bad value: check_graph's GraphError
    new_actions[action] = replace(current, target=node, retries=retries)
    details.update(action=action, into=into, step=step, loop=loop, retries=retries)
    parts = f"{details['head']} -> {node} -> {details['tail']}; " if "head" in details else ""
    ending = f" (back edge, up to {retries} retries)" if loop else ""
    summary = f"merged {action} into {into} at step {step}: {parts}{action} -> {node}{ending}"
    return Change(new_nodes, new_actions, "merge", summary, details, node)


def split_action(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    action: str,
    t: int,
    *,
    modality: str | None,
) -> tuple[dict[str, Node], dict[str, Action], dict[str, Any]]:
    """New node and action maps with ``action`` split at ``t``, and the details (split,
    t, head, tail, decision, modality). With ``modality`` None the new node is a merge
    node (details ``merge`` in place of ``decision`` and ``modality``). A back edge's
    tail keeps its retry limit; its head leads on. TypeError for a ``t`` that is not an
    int; GraphError for an unknown action, ``t`` outside (0, N), a bad modality, taken
    names.
    """
    if action not in actions:
        raise GraphError(f"unknown action {action!r}; the graph has {sorted(actions)}")
    current = actions[action]
    if modality is not None:
        try:
            current.model.layout.check_modality(modality)
        except ValueError as exc:
            raise GraphError(str(exc)) from None
    check_scalar(t, "t", int)
    t = int(t)
    if not 0 < t < current.n_steps:
        raise GraphError(f"t must be in (0, {current.n_steps}) to split {action}, got {t}")
    head_name, tail_name = f"{action}A", f"{action}B"
    for taken in (head_name, tail_name):
        if taken in actions:
            raise GraphError(f"cannot split {action}: an action {taken!r} exists")
    head, tail = current.model.split(t)
    kind = "merge" if modality is None else "decision"
    node = _next_id(nodes, "m" if modality is None else "ds")
    x, y, z = (float(v) for v in current.model.mean[t, POSITION])
    position: Position = (x, y, z)
    new_nodes = dict(nodes)
    new_nodes[node] = Node(
        id=node,
        kind=kind,
        modality=modality,
        split_action=action,
        split_step=t,
        position=position,
    )
    new_actions: dict[str, Action] = {}
    for name, act in actions.items():  # the parts take the split action's place
        if name != action:
            new_actions[name] = act
            continue
        new_actions[head_name] = Action(head_name, act.source, node, head, "split")
        new_actions[tail_name] = Action(
            tail_name, node, act.target, tail, "split", retries=act.retries
        )
    details: dict[str, Any] = {"split": action, "t": t, "head": head_name, "tail": tail_name}
    if modality is None:
        details["merge"] = node
    else:
        details.update(decision=node, modality=modality)
    return new_nodes, new_actions, details


def attach_action(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    decision: str,
    model: ActionModel,
    *,
    name: str | None,
) -> tuple[dict[str, Action], str]:
    """A new action map with ``model`` leaving ``decision`` for the end state, and the
    new action's name (``s<k>``, the next free number, by default). GraphError for an
    unknown or non-decision node, a bad model (not the graph's sample rate or noise
    floor), or a taken or bad name.
    """
    if decision not in nodes:
        raise GraphError(f"unknown node {decision!r}; the graph has {sorted(nodes)}")
    node = nodes[decision]
    if node.kind != "decision":
        raise GraphError(f"{decision!r} is a {node.kind} node, not a decision state")
    check_model(model, "model")
    first = next(iter(actions.values()))
    check_compatible(model, first.model, "model", f"the graph's action {first.name!r}")
    if name is None:
        name = _next_action_name(actions)
    check_name(name, "name")
    if name in actions:
        raise GraphError(f"an action called {name!r} exists already")
    end = next(n.id for n in nodes.values() if n.kind == "end")
    new_actions = dict(actions)
    new_actions[name] = Action(name, decision, end, model, "extension")
    return new_actions, name


def anomaly_fields(anomaly: Any) -> dict[str, Any]:
    """``action`` (if known), ``t_thresh`` and ``modality`` of an anomaly or its mapping.

    Raises:
        GraphError: no anomaly, a field missing, or a ``t_thresh`` that is not an int.
    """
    if anomaly is None:
        raise GraphError("anomaly must be given to extend the graph")
    if isinstance(anomaly, Mapping):
        fields = dict(anomaly)
    else:
        fields = {
            k: getattr(anomaly, k)
            for k in ("action", "t_thresh", "modality")
            if hasattr(anomaly, k)
        }
    for key in ("t_thresh", "modality"):
        if key not in fields:
            raise GraphError(f"anomaly must carry {key!r}, got {sorted(fields)}")
    try:
        check_scalar(fields["t_thresh"], "anomaly t_thresh", int)
    except TypeError as exc:
        raise GraphError(str(exc)) from None
    return fields


def anomaly_record(anomaly: Any) -> dict[str, Any] | None:
    """The plain mapping the edit log keeps of ``anomaly``; GraphError if it cannot be saved."""
    if anomaly is None:
        return None
    if isinstance(anomaly, Mapping):
        record = dict(anomaly)
    elif hasattr(anomaly, "to_dict"):
        record = anomaly.to_dict()
    else:
        record = anomaly_fields(anomaly)
    return check_record(record, "anomaly")


def _next_id(nodes: Mapping[str, Node], prefix: str) -> str:
    k = 1
    while f"{prefix}{k}" in nodes:
        k += 1
    return f"{prefix}{k}"


def _next_action_name(actions: Mapping[str, Action]) -> str:
    numbers = [int(m.group(1)) for m in (re.match(r"^s(\d+)", n) for n in actions) if m]
    return f"s{max(numbers, default=0) + 1}"


# -- where a new action belongs -------------------------------------------------



@dataclass(frozen=True)
class MergeMatch:
    """A state of an existing action that a new action's end matches.

    Attributes:
        action: the new action.
        into: the action whose state matched.
        step: the step of ``into`` that matched.
        ratios: D_M / epsilon per modality there, with ``into``'s thresholds.
        node: the existing node merged into when ``step`` is 0 (``into``'s source);
            None when ``into`` would be split at ``step``.
        loop: whether the state comes before the new action, so that merging makes a
            back edge (a loop with a retry limit).
    """

    action: str
    into: str
    step: int
    ratios: dict[str, float]
    node: str | None
    loop: bool

    @property
    def distance(self) -> float:
        """The largest of the ratios: at most :data:`MERGE_THRESHOLD` for a match."""
        return max(self.ratios.values())

    def describe(self) -> str:
        """One line: which state matched, how closely, what a merge would make."""
        ratios = ", ".join(f"{k} {v:.2f}" for k, v in self.ratios.items())
        where = (
            f"{self.node} (step 0 of {self.into})" if self.node else f"{self.into} step {self.step}"
        )
        made = "a loop back to it" if self.loop else "a shared rest of the task"
        return f"{self.action} ends where {where} is (D/epsilon {ratios}); merging makes {made}"

    def to_dict(self) -> dict[str, Any]:
        """Plain values for logs."""
        return {
            "action": self.action,
            "into": self.into,
            "step": int(self.step),
            "ratios": {k: round(float(v), 4) for k, v in self.ratios.items()},
            "node": self.node,
            "loop": bool(self.loop),
        }


def branch_decision(
    nodes: Mapping[str, Node],
    actions: Mapping[str, Action],
    action: str,
    t_thresh: int,
    *,
    consecutive: int,
) -> str | None:
    """The decision state an anomaly in ``action`` first over threshold at ``t_thresh``
    should get a new branch at, or None when the action is split (see the module)."""
    source = nodes[actions[action].source]
    if source.kind == "decision" and 0 <= int(t_thresh) < int(consecutive):
        return source.id
    return None


def end_state(action: Action) -> np.ndarray:
    """The mean of the action's last :data:`END_SAMPLES` mean samples, shape (D,)."""
    tail = np.array(action.model.mean[-END_SAMPLES:], dtype=np.float64)
    state = tail.mean(axis=0)
    q = quat_align(tail[:, ORIENTATION], tail[-1, ORIENTATION]).mean(axis=0)
    state[ORIENTATION] = q / np.linalg.norm(q)
    return state


def step_ratios(action: Action, x: np.ndarray) -> np.ndarray:
    """D_M / epsilon of ``x`` at every step of ``action``, shape (N, M), in the order
    of its layout's modalities."""
    model = action.model
    d = distances(model.mean, model.whitening, np.broadcast_to(x, model.mean.shape))
    return d / np.array([model.thresholds[m] for m in model.layout.modalities])


def merge_match(
    nodes: Mapping[str, Node], actions: Mapping[str, Action], action: str, *, consecutive: int
) -> MergeMatch | None:
    """The state of another action that the end of ``action`` matches, or None (see
    the module for the test). ``action`` must end at an end node to be merged."""
    new = actions[action]
    if nodes[new.target].kind != "end":
        return None
    x = end_state(new)
    others = [a for a in actions.values() if a.name != action]
    for other in others:
        if nodes[other.target].kind == "end" and step_ratios(other, x)[-1].max() <= MERGE_THRESHOLD:
            return None  # it ends where the task ends
    best: tuple[float, Action, int] | None = None
    e = int(consecutive)
    for other in others:
        ratios = step_ratios(other, x)
        worst = ratios.max(axis=1)
        steps = list(range(e, other.n_steps - e))
        if nodes[other.source].kind in ("decision", "merge"):
            steps.insert(0, 0)
        if not steps:
            continue
        k = steps[int(np.argmin(worst[steps]))]
        if best is None or worst[k] < best[0]:
            best = (float(worst[k]), other, k)
    if best is None or best[0] > MERGE_THRESHOLD:
        return None
    _, into, step = best
    node = into.source if step == 0 else None
    after = into.source if step == 0 else into.target
    leaving = forward_links(nodes, actions)
    loop = new.source in reachable(actions, leaving, after)
    ratios = step_ratios(into, x)[step]
    return MergeMatch(
        action=action,
        into=into.name,
        step=step,
        ratios={m: float(r) for m, r in zip(into.model.layout.modalities, ratios, strict=True)},
        node=node,
        loop=loop,
    )
