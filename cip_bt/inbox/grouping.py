"""Questions about the same unknown situation, grouped so that one answer closes them all.

Two open questions are about the same situation when, replayed on the current graph
(:mod:`cip_bt.inbox.replay`), both still stand and

* the same action's monitor fired on the same modality,
* their t_thresh lie within e steps of each other (the graph's ``consecutive``), and
* they are mutually within thresholds: over the e steps from each one's t_thresh, each
  one's samples, taken as if they were the other's mean, lie within the action's
  thresholds in every modality (the Mahalanobis distance of Eq. 2 with the action's
  covariance at those steps, divided by epsilon, at most 1), both ways round.

So two heavy boxes whose lift the wrist felt alike are one situation; a heavy box and a
small one, or two boxes whose weight differs by more than the action's band, are not. A
group's first question (the oldest) is its leader: the one answered; the others are
checked again after the answer and closed with it if the graph now knows them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cip_bt.graph import TaskGraph
from cip_bt.inbox.question import Question
from cip_bt.inbox.replay import Replay, replay
from cip_bt.learning.distance import distances


@dataclass(frozen=True)
class Group:
    """Questions about one unknown situation.

    Attributes:
        replays: the members' replays on the current graph, the leader first.
    """

    replays: tuple[Replay, ...]

    @property
    def leader(self) -> Replay:
        """The oldest question's replay: the one to answer."""
        return self.replays[0]

    @property
    def ids(self) -> list[str]:
        """The members' ids, the leader first."""
        return [r.question.id for r in self.replays]


@dataclass(frozen=True)
class Grouping:
    """The open questions against the current graph.

    Attributes:
        groups: the questions that stand, grouped by situation, oldest group first.
        refused: the questions that no longer stand (each with its reason).
    """

    groups: tuple[Group, ...]
    refused: tuple[Replay, ...]


def group_questions(graph: TaskGraph, questions: list[Question]) -> Grouping:
    """Replay ``questions`` on ``graph`` and group those that stand (see the module)."""
    groups: list[list[Replay]] = []
    refused: list[Replay] = []
    for question in questions:
        result = replay(graph, question)
        if not result.still_unknown:
            refused.append(result)
            continue
        home = next((g for g in groups if same_situation(graph, g[0], result)), None)
        if home is None:
            groups.append([result])
        else:
            home.append(result)
    return Grouping(tuple(Group(tuple(g)) for g in groups), tuple(refused))


def same_situation(graph: TaskGraph, a: Replay, b: Replay) -> bool:
    """Whether two standing questions are about the same situation (see the module)."""
    first, second = a.anomaly(), b.anomaly()
    if (first.action, first.modality) != (second.action, second.modality):
        return False
    e = graph.consecutive
    if abs(first.t_thresh - second.t_thresh) > e:
        return False
    model = graph.action(first.action).model
    return _within(model, first, second, e) and _within(model, second, first, e)


def _within(model, x, y, e: int) -> bool:
    """``x``'s samples from its t_thresh, against ``y``'s as the mean, with ``model``'s
    whitening at ``x``'s steps: within every threshold."""
    steps = min(e, len(x.measurements) - x.t_thresh, len(y.measurements) - y.t_thresh)
    if steps <= 0:
        return False
    rows = slice(x.t_thresh, x.t_thresh + steps)
    mine = x.measurements[rows]
    theirs = y.measurements[y.t_thresh : y.t_thresh + steps]
    d = distances(theirs, model.whitening[rows], mine)
    eps = np.array([model.thresholds[name] for name in model.thresholds])
    return bool((d / eps).max() <= 1.0)
