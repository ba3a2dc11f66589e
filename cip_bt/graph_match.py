"""Where a new action belongs in a task graph: a new branch, or a state to merge into.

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

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cip_bt.graph_parts import Action, Node
from cip_bt.graph_structure import forward_links, reachable
from cip_bt.learning.distance import distances
from cip_bt.state import MODALITIES, ORIENTATION

MERGE_THRESHOLD = 1.0
"""The largest D_M / epsilon, in every modality, of a state a new action may merge into."""

END_SAMPLES = 10
"""How many of a new action's last mean samples (0.2 s at 50 Hz) make its end state."""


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
    """The mean of the action's last :data:`END_SAMPLES` mean samples, shape (15,)."""
    tail = np.array(action.model.mean[-END_SAMPLES:], dtype=np.float64)
    quaternions = tail[:, ORIENTATION]
    signs = np.where(quaternions @ quaternions[-1] < 0.0, -1.0, 1.0)
    state = tail.mean(axis=0)
    q = (quaternions * signs[:, None]).mean(axis=0)
    state[ORIENTATION] = q / np.linalg.norm(q)
    return state


def step_ratios(action: Action, x: np.ndarray) -> np.ndarray:
    """D_M / epsilon of ``x`` at every step of ``action``, shape (N, 3), in
    :data:`~cip_bt.state.MODALITIES` order."""
    model = action.model
    d = distances(model.mean, model.whitening, np.broadcast_to(x, model.mean.shape))
    return d / np.array([model.thresholds[m] for m in MODALITIES])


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
        ratios={m: float(r) for m, r in zip(MODALITIES, ratios, strict=True)},
        node=node,
        loop=loop,
    )
