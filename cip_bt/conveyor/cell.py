"""One shift of the conveyor cell, unattended: the task runs part after part while the
line keeps coming, and every question goes to the inbox.

The host (:func:`run_shift`) ticks the task's tree at 50 Hz, one run per part: it
waits, held at the start, until a part rests at the pick spot with the belt standing,
then runs the task on it; after the run it lets the world settle and judges the part
(sorted, rejected, dropped). At an anomaly the robot does what the task's policy says
(:mod:`cip_bt.behaviours.at_anomaly`) and the question is kept
(:class:`~cip_bt.inbox.QuestionKeeper`), with a snapshot of the world. Under ``hold``
the robot stands where it stopped until an operator comes by, ``operator_s`` later (a
stated parameter: :data:`OPERATOR_S`); the operator takes the part to the reject tray by
the robot's own safe motion and sends it back to the start, and leaves the question in
the inbox. Every robot command goes through a :class:`~cip_bt.audit.SafetyAudit`: a
command after a fired monitor that no policy and no operator released is a safety event.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from py_trees.common import Status

from cip_bt.audit import SafetyAudit
from cip_bt.behaviours import OPEN_WIDTH, Leg, PathLimits, SafeMotion
from cip_bt.inbox import Inbox, QuestionKeeper
from cip_bt.policies import TaskPolicies
from cip_bt.records import AnomalyRecord
from cip_bt.state import CONTROL_RATE_HZ, GRASP_STATUS, GRIPPER_WIDTH, NO_OBJECT
from cip_bt.task_tree import TaskTree

if TYPE_CHECKING:
    from cip_bt.graph import TaskGraph
    from cip_bt.sim import World
    from cip_bt.sim.conveyor import ConveyorSorting, LinePart

OPERATOR_S = 60.0
"""Under hold, how long after the robot stopped an operator comes by [s]: the time a
question costs the line when nobody stands by (``--operator-s`` of ``cip-bt conveyor`` and
``benchmarks/conveyor.py``)."""
SETTLE_TICKS = 25
"""Ticks the world runs on after a run before the part is judged."""


@dataclass
class PartOutcome:
    """What happened to one part the robot worked on.

    Attributes:
        part: its index in the schedule.
        condition: its condition.
        outcome: ``sorted``, ``rejected`` or ``dropped``.
        started: when its run started [s of the shift].
        question: the question its run asked, or None.
    """

    part: int
    condition: str
    outcome: str
    started: float
    question: str | None = None


@dataclass
class ShiftResult:
    """What one shift did.

    Attributes:
        policy: the task's default policy.
        parts: how many parts the feeder sent.
        counts: parts sorted, rejected, dropped, lost (and unfinished).
        seconds: the shift's length [s].
        outcomes: one per part the robot worked on, in order.
        questions: the ids of the questions it asked, in order.
        held_s: how long the robot stood held at an anomaly [s].
        safety_events: commands after a fired monitor that nothing released.
        skipped_takts: takts the belt did not index (the pick station was occupied).
    """

    policy: str
    parts: int
    counts: dict[str, int]
    seconds: float
    outcomes: list[PartOutcome] = field(default_factory=list)
    questions: list[str] = field(default_factory=list)
    held_s: float = 0.0
    safety_events: int = 0
    skipped_takts: int = 0

    @property
    def per_minute(self) -> float:
        """Parts sorted per minute of the shift."""
        return 60.0 * self.counts["sorted"] / self.seconds if self.seconds else 0.0

    def to_dict(self) -> dict[str, Any]:
        """Plain values."""
        return {
            "policy": self.policy, "parts": self.parts, "counts": dict(self.counts),
            "seconds": round(self.seconds, 2), "sorted_per_minute": round(self.per_minute, 3),
            "questions": list(self.questions), "held_s": round(self.held_s, 2),
            "safety_events": self.safety_events, "skipped_takts": self.skipped_takts,
            "outcomes": [vars(o) for o in self.outcomes],
        }


class OperatorClears(SafeMotion):
    """The operator's button under hold: the part to the reject tray, the robot back to
    the start, by the same safe motion a reject policy uses.

    Args:
        name: the behaviour's name.
        robot: the robot.
        anomaly: the anomaly the robot stopped at (its gripper command is kept).
        mean: the anomalous action's mean, for that gripper command.
        reject: the goal above the reject tray (7,).
        start: the start (7,).
        limits: the safe path's limits.
    """

    def __init__(self, name: str, *, robot: Any, anomaly: AnomalyRecord, mean: np.ndarray,
                 reject: np.ndarray, start: np.ndarray, limits: PathLimits) -> None:
        super().__init__(name, robot=robot, board=None, limits=limits)
        last = mean[min(anomaly.t_anomaly + 1, len(mean) - 1)]
        self.kept = (float(last[GRIPPER_WIDTH]), float(last[GRASP_STATUS]))
        self.reject, self.start = reject, start

    def legs(self, x: np.ndarray) -> list[Leg]:
        """To the tray holding the part, open, back to the start."""
        opened = (OPEN_WIDTH, NO_OBJECT)
        return [Leg("reject", self.reject, self.kept), Leg("reject", None, opened),
                Leg("start", self.start, opened)]


class _Cell:
    """The host of one shift (see the module)."""

    def __init__(self, world: World, graph: TaskGraph, policies: TaskPolicies,
                 inbox: Inbox, operator_s: float, say: Callable[[str], object]) -> None:
        from cip_bt.sim.snapshot import take_snapshot

        self.world, self.graph, self.policies, self.say = world, graph, policies, say
        self.scene: ConveyorSorting = world.scene_object()  # type: ignore[assignment]
        self.audit = SafetyAudit(world.robot)
        self.task = TaskTree(graph, self.audit, policies=policies, name=graph.name)
        self.audit.watch(self.task)
        self.keeper = QuestionKeeper(inbox, self.task, snapshot=lambda: take_snapshot(world))
        self.operator_ticks = int(round(operator_s * CONTROL_RATE_HZ))
        self.state, self.wait = "waiting", 0
        self.part: LinePart | None = None
        self.question: str | None = None
        self.operator: OperatorClears | None = None
        self.outcomes: list[PartOutcome] = []
        self.questions: list[str] = []
        self.held_ticks = 0
        self.started = 0.0

    def tick(self) -> None:
        """One 50 Hz period of the host, before the world steps."""
        getattr(self, f"_{self.state}")()

    def _waiting(self) -> None:
        part = self.scene.waiting()
        if part is None:
            return
        self.scene.mark_taken(part)
        self.part, self.started, self.question = part, self.world.time, None
        self.keeper.begin()
        self.state = "running"
        self._running()

    def _running(self) -> None:
        assert self.part is not None
        self.task.tick_once()
        self.keeper.after_tick(clock=self.world.time)
        if self.task.status == Status.RUNNING:
            return
        anomaly = self.task.anomaly
        question = self.keeper.finish(part=self.part.index, condition=self.part.condition)
        if question is not None:
            self.question = question.id
            self.questions.append(question.id)
            self.say(f"  {self.world.time:6.1f} s  part {self.part.index} "
                     f"({self.part.condition}): {question.describe()}")
        if anomaly is not None and self.task.policy is None and self.task.fault is None:
            self.state, self.wait = "held", self.operator_ticks
        else:
            self.state, self.wait = "settling", SETTLE_TICKS

    def _held(self) -> None:
        self.held_ticks += 1
        self.wait -= 1
        if self.wait > 0:
            return
        anomaly = self.task.anomaly
        assert anomaly is not None
        self.audit.release(anomaly)  # the operator's button
        goals = self.policies.goals(self.graph)
        self.operator = OperatorClears(
            "operator clears", robot=self.audit, anomaly=anomaly,
            mean=self.graph.action(anomaly.action).model.mean,
            reject=goals[self.policies.reject_to], start=goals["start"],
            limits=self.policies.limits,
        )
        self.state = "clearing"
        self._clearing()

    def _clearing(self) -> None:
        assert self.operator is not None
        self.operator.tick_once()
        if self.operator.status != Status.RUNNING:
            self.state, self.wait = "settling", SETTLE_TICKS

    def _settling(self) -> None:
        self.wait -= 1
        if self.wait > 0:
            return
        assert self.part is not None
        outcome = self.scene.judge(self.part)
        if outcome != "belt":
            self.outcomes.append(PartOutcome(self.part.index, self.part.condition, outcome,
                                             round(self.started, 2), self.question))
        self.state = "waiting"

    def done(self) -> bool:
        """Whether every part has an outcome and the robot waits."""
        counts = self.scene.counts()
        return self.state == "waiting" and counts["unfinished"] == 0


def run_shift(
    world: World,
    graph: TaskGraph,
    *,
    schedule: list[tuple[str, int]],
    policies: TaskPolicies,
    inbox: Inbox,
    operator_s: float = OPERATOR_S,
    echo: Callable[[str], object] | None = None,
) -> ShiftResult:
    """Run one unattended shift of ``schedule`` (condition, seed per part) on the
    conveyor ``world`` with ``graph`` under ``policies``; questions go to ``inbox``.

    The graph is not changed: nobody answers during the shift.
    """
    say = echo or (lambda text: None)
    world.reset(schedule[0][0], schedule[0][1])
    scene = world.scene_object()
    scene.start_line(schedule, time=world.time, robot=world.robot.body)  # type: ignore[attr-defined]
    cell = _Cell(world, graph, policies, inbox, operator_s, say)
    # a bound, never reached: every part asking and waiting for the operator
    seconds = (len(schedule) + 4) * (scene.period + operator_s)  # type: ignore[attr-defined]
    limit = int(seconds * CONTROL_RATE_HZ)
    try:
        for _ in range(limit):
            cell.tick()
            if cell.done():
                break
            world.step()
    finally:
        cell.task.close()
    counts = scene.counts()  # type: ignore[attr-defined]
    return ShiftResult(
        policy=policies.default, parts=len(schedule), counts=counts, seconds=world.time,
        outcomes=cell.outcomes, questions=cell.questions,
        held_s=cell.held_ticks / CONTROL_RATE_HZ, safety_events=len(cell.audit.events),
        skipped_takts=scene.skipped,  # type: ignore[attr-defined]
    )


def schedule_of(conditions: tuple[str, ...], *, parts: int, seed: int) -> list[tuple[str, int]]:
    """The parts of a shift: conditions drawn evenly at random (the first part the
    nominal one), each with a seed of its own, all from ``seed``."""
    rng = np.random.default_rng(seed)
    drawn = [conditions[0], *rng.choice(conditions, size=parts - 1).tolist()]
    return [(str(c), seed * 10_000 + 100 + k) for k, c in enumerate(drawn)]
