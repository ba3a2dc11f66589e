"""A kept question against the graph as it is now: replay its run, see if it still stops.

A question was asked at one revision of the graph; answers to other questions may have
edited it since (an extension splits the action, a refinement widens its thresholds).
Before it is answered it is checked against the current graph by running the current
task tree on the question's recorded samples: a :class:`ReplayRobot` measures them one
per tick, from the run's first, and ignores every command. The tree's own decision
states choose their branches on them and its own monitors watch them, exactly as the
robot would have, had it met the same situation with this graph.

The :class:`Replay` then says one of three things:

* the monitor fires again, in the action that is running at the question's moment (its
  last sample): the situation is still unknown, and :meth:`Replay.anomaly` is the
  anomaly as the current graph sees it (its action, steps and D/epsilon, with the
  measurements up to the question's moment, where the robot is held in its snapshot);
  an answer to it edits the current graph as a live answer would;
* the samples run out without an anomaly: the current graph knows the situation now
  (an earlier answer covered it), and the question is refused;
* the monitor fires elsewhere (an earlier action, or one that ends before the
  question's moment): the recorded run no longer leads to where the question was
  asked, and the question is refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from py_trees.common import Status

from cip_bt.behaviours import TrackAction
from cip_bt.errors import InboxError
from cip_bt.graph import TaskGraph
from cip_bt.inbox.question import Question
from cip_bt.records import AnomalyRecord
from cip_bt.task_tree import TaskTree


class ReplayRobot:
    """A robot that measures recorded samples, one per tick, and ignores commands.

    Args:
        samples: the samples, (K, D); sample k is measured between the k-th and the
            (k + 1)-th :meth:`step`.

    Attributes:
        t: the index of the sample measured now.
        commands: how many commands it was given.
    """

    def __init__(self, samples: np.ndarray) -> None:
        self.samples = np.asarray(samples, dtype=np.float64)
        self.t = 0
        self.commands = 0

    def measure(self) -> np.ndarray:
        """The recorded sample of this tick."""
        return self.samples[min(self.t, len(self.samples) - 1)].copy()

    def command(self, target: np.ndarray) -> None:
        """Counted, never followed."""
        self.commands += 1

    def hold(self) -> None:
        """Nothing moves anyway."""

    def step(self) -> None:
        """On to the next sample."""
        self.t += 1


@dataclass(frozen=True)
class Replay:
    """What the current graph makes of a question's run (see the module).

    Attributes:
        question: the question replayed.
        revision: the graph's revision it was replayed against.
        fired: the anomaly the current graph's monitor raised, or None.
        tick: the tick (index into the samples) it fired at.
        start: the tick the anomaly's action started at.
        passes: which start of that action in the run it fired in.
        n_steps: the length of that action now.
    """

    question: Question
    revision: int
    fired: AnomalyRecord | None
    tick: int
    start: int
    passes: int
    n_steps: int

    @property
    def still_unknown(self) -> bool:
        """Whether the question stands against the current graph (see :meth:`refusal`)."""
        return self.refusal() is None

    def refusal(self) -> str | None:
        """Why an answer to the question is refused now, or None if it stands."""
        q = self.question
        moment = len(q.samples) - 1
        if self.fired is None:
            return (
                f"{q.id} is no longer unknown: replayed on revision {self.revision}, the "
                f"monitors do not fire on its {len(q.samples)} samples (an answer since "
                f"revision {q.revision} covers it); dismiss it"
            )
        step = moment - self.start
        if step >= self.n_steps:
            return (
                f"{q.id} no longer matches revision {self.revision}: its run now stops in "
                f"{self.fired.action} at step {self.fired.t_anomaly}, which ends before the "
                f"moment the question was asked; dismiss it and run the situation again"
            )
        return None

    def anomaly(self) -> AnomalyRecord:
        """The question's anomaly in the current graph, measured up to its moment.

        Raises:
            InboxError: the question is refused (see :meth:`refusal`).
        """
        why = self.refusal()
        if why is not None:
            raise InboxError(why)
        assert self.fired is not None
        q = self.question
        return AnomalyRecord(
            action=self.fired.action,
            t_thresh=self.fired.t_thresh,
            t_anomaly=len(q.samples) - 1 - self.start,
            t_alpha=self.fired.t_alpha,
            modality=self.fired.modality,
            ratios=dict(self.fired.ratios),
            measurements=q.samples[self.start :].copy(),
        )


def replay(graph: TaskGraph, question: Question) -> Replay:
    """Run ``graph``'s tree on ``question``'s samples (see the module)."""
    robot = ReplayRobot(question.samples)
    tree = TaskTree(graph, robot, namespace=f"/cip_bt/inbox/replay/{question.id}")
    trackers = [n for n in tree.decorated.iterate() if isinstance(n, TrackAction)]
    try:
        for _ in range(len(question.samples)):
            tree.tick_once()
            if tree.status != Status.RUNNING:
                break
            robot.step()
        fired = tree.anomaly
    finally:
        tree.close()
    if fired is None:
        return Replay(question, graph.revision, None, robot.t, 0, 0, 0)
    own = [t for t in trackers if t.action == fired.action]
    return Replay(
        question, graph.revision, fired, tick=robot.t, start=robot.t - fired.t_anomaly,
        passes=max(1, sum(t.starts for t in own)),
        n_steps=graph.action(fired.action).n_steps,
    )
