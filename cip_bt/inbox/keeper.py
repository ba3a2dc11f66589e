"""``QuestionKeeper``: records a run of a task, and keeps its anomaly as a question.

A host that runs a task with nobody standing by calls :meth:`QuestionKeeper.begin`
when a run starts, :meth:`QuestionKeeper.after_tick` after every tick, and
:meth:`QuestionKeeper.finish` when the run has ended (after any policy is done). It
records the sample the task measured at each tick up to the anomaly (the one its
running tracker measured), takes a snapshot of the world at the anomaly's tick (when
the host gives a way to: in simulation :func:`~cip_bt.sim.snapshot.take_snapshot`),
and at the end puts the question into the inbox with the policy's samples after the
anomaly.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from cip_bt.behaviours import TrackAction
from cip_bt.inbox.box import Inbox
from cip_bt.inbox.question import Question
from cip_bt.records import AnomalyRecord
from cip_bt.task_tree import TaskTree


class QuestionKeeper:
    """Keeps the questions of one task's runs in ``inbox`` (see the module).

    Args:
        inbox: where the questions go.
        tree: the task.
        snapshot: a snapshot of the world now, as plain values; None keeps none.

    The question's policy is what the run's :attr:`~cip_bt.task_tree.TaskTree.policy`
    says was done, ``hold`` if nothing moved the robot.
    """

    def __init__(
        self,
        inbox: Inbox,
        tree: TaskTree,
        *,
        snapshot: Callable[[], dict[str, Any]] | None = None,
    ) -> None:
        self.inbox = inbox
        self.tree = tree
        self.snapshot = snapshot
        self._samples: list[np.ndarray] = []
        self._anomaly: AnomalyRecord | None = None
        self._snapshot: dict[str, Any] | None = None
        self._asked = 0.0
        self._passes = 1
        self._starts: dict[int, int] = {}
        self._seen: dict[int, tuple[int, int | None]] = {}

    def begin(self) -> None:
        """A run starts."""
        self._samples, self._anomaly, self._snapshot, self._passes = [], None, None, 1
        self._starts = {id(t): t.starts for t in self._trackers()}
        self._seen = {}

    def after_tick(self, clock: float = 0.0) -> None:
        """After a tick of the run (before the world moves on); ``clock`` is the host's
        time, kept as when the question was asked."""
        if self._anomaly is not None:
            return
        measured = self._measured()
        if measured is not None:
            self._samples.append(measured)
        anomaly = self.tree.anomaly
        if anomaly is None:
            return
        self._anomaly, self._asked = anomaly, float(clock)
        self._passes = max(1, sum(
            t.starts - self._starts.get(id(t), 0)
            for t in self._trackers() if t.action == anomaly.action
        ))
        if self.snapshot is not None:
            self._snapshot = self.snapshot()

    def finish(self, **context: Any) -> Question | None:
        """The run has ended: its question (kept in the inbox), or None without an
        anomaly. ``context`` is kept with it (plain values)."""
        anomaly, self._anomaly = self._anomaly, None
        if anomaly is None:
            return None
        graph = self.tree.graph
        record = self.tree.policy
        return self.inbox.ask(
            anomaly,
            model=graph.action(anomaly.action).model,
            revision=self.tree.compiled_revision,
            samples=np.array(self._samples),
            start=self._passes,
            after=None if record is None else record.measurements,
            policy="hold" if record is None else record.policy,
            asked=self._asked,
            snapshot=self._snapshot,
            context=context,
        )

    def _measured(self) -> np.ndarray | None:
        """The sample a tracker measured in this tick (the last one to, if two did)."""
        found = None
        for tracker in self._trackers():
            now = (tracker.starts, tracker.last_step)
            if self._seen.get(id(tracker)) != now and tracker.last_measurement is not None:
                found = tracker.last_measurement
            self._seen[id(tracker)] = now
        return None if found is None else np.array(found, dtype=np.float64)

    def _trackers(self) -> list[TrackAction]:
        return [n for n in self.tree.decorated.iterate() if isinstance(n, TrackAction)]
