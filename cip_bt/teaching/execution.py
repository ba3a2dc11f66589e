"""Running a compiled task in a simulated world, tick by tick, as a host loop would."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import py_trees
from py_trees.common import Status

from cip_bt.behaviours import TrackAction
from cip_bt.records import (
    AnomalyRecord,
    DecisionRecord,
    FaultRecord,
    RetryLimitRecord,
    RetryRecord,
)
from cip_bt.state import CONTROL_RATE_HZ
from cip_bt.task_tree import TaskTree

if TYPE_CHECKING:
    from cip_bt.sim import World

SETTLE_TICKS = 25
"""Ticks the world runs on after the task ends, so that released objects come to rest
before the scene's success check."""

MAX_TICKS = int(CONTROL_RATE_HZ * 120)
"""No execution runs longer than two minutes of simulated time."""


@dataclass
class Execution:
    """What one execution of a task did.

    Attributes:
        condition: the scene's condition.
        seed: the seed of the scene's placement.
        status: the task's final status (SUCCESS, FAILURE, or RUNNING if stopped early).
        success: the scene's success check after the run (the only judge of success).
        ticks: 50 Hz ticks until the task ended.
        anomaly: the anomaly that stopped the task, or None.
        fault: the fault that stopped the task, or None.
        decisions: the decisions taken, in order.
        details: what else the method reports (e.g. SBP's switches), as plain values.
        retries: the loops the task restarted, in order.
        retry_limit: the retry limit that ended the task, or None.
        anomaly_pass: which start of the anomaly's action, in this run, the anomaly
            came in (1 unless a loop ran the action again).
    """

    condition: str
    seed: int
    status: Status
    success: bool
    ticks: int
    anomaly: AnomalyRecord | None = None
    fault: FaultRecord | None = None
    decisions: list[DecisionRecord] = field(default_factory=list)
    details: dict[str, Any] = field(default_factory=dict)
    retries: list[RetryRecord] = field(default_factory=list)
    retry_limit: RetryLimitRecord | None = None
    anomaly_pass: int = 1

    @property
    def path(self) -> list[str]:
        """The branches chosen, e.g. ``["s2"]``."""
        return [d.chosen for d in self.decisions]

    def describe(self) -> str:
        """One line for the transcript."""
        if self.anomaly is not None:
            a = self.anomaly
            outcome = f"stopped in {a.action} at step {a.t_anomaly}: {a.modality} anomaly"
            if self.fault is not None:
                outcome += f" (and fault in {self.fault.node}: {self.fault.reason})"
        elif self.fault is not None:
            outcome = f"fault in {self.fault.node}: {self.fault.reason}"
        elif self.retry_limit is not None:
            outcome = self.retry_limit.describe()
        else:
            outcome = f"task {self.status.name.lower()}"
        chosen = ", ".join(f"{d.decision} -> {d.chosen}" for d in self.decisions)
        route = f" via {chosen}" if chosen else ""
        if self.retries:
            loops = ", ".join(f"{r.action} -> {r.loop}" for r in self.retries)
            retries = "retry" if len(self.retries) == 1 else "retries"
            route += f" ({len(self.retries)} {retries}: {loops})"
        goal = "goal reached" if self.success else "goal not reached"
        seconds = self.ticks / CONTROL_RATE_HZ
        return f"{self.condition}: {outcome}{route} after {seconds:.1f} s; {goal}"

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {
            "condition": self.condition,
            "seed": self.seed,
            "status": self.status.name,
            "success": bool(self.success),
            "ticks": self.ticks,
            "anomaly": self.anomaly.to_dict() if self.anomaly else None,
            "fault": self.fault.to_dict() if self.fault else None,
            "decisions": [d.to_dict() for d in self.decisions],
            **self._loops(),
            **self.details,
        }

    def _loops(self) -> dict[str, Any]:
        """What a task with loops adds to :meth:`to_dict` (nothing for one without)."""
        out: dict[str, Any] = {}
        if self.retries:
            out["retries"] = [r.to_dict() for r in self.retries]
        if self.retry_limit is not None:
            out["retry_limit"] = self.retry_limit.to_dict()
        if self.anomaly_pass != 1:
            out["anomaly_pass"] = self.anomaly_pass
        return out


def find_tracker(tree: TaskTree, action: str) -> TrackAction:
    """The (first) tracker of ``action`` in the tree's compiled subtree."""
    return find_trackers(tree, action)[0]


def find_trackers(tree: TaskTree, action: str) -> list[TrackAction]:
    """Every tracker of ``action`` in the tree's compiled subtree: one, or one per way
    into a shared rest of the task."""
    found = [
        n for n in tree.decorated.iterate() if isinstance(n, TrackAction) and n.action == action
    ]
    if not found:
        raise ValueError(f"the compiled task has no action {action!r}")
    return found


def tick_in_world(
    root: py_trees.behaviour.Behaviour,
    world: World,
    *,
    until: Callable[[], bool] | None = None,
) -> tuple[Status, int]:
    """Tick ``root`` with ``world.step()`` between ticks until it ends (or ``until()``).

    A run still going after :data:`MAX_TICKS` or stopped by ``until`` is stopped
    (INVALID), which holds the robot. So is a run during which anything raises (a
    ``SimulationError`` from ``world.step()``, an error in ``until``): the exception
    propagates, the tree is INVALID and the next run starts at step 0. Returns the
    status before stopping and the ticks.
    """
    ticks = 0
    try:
        while ticks < MAX_TICKS:
            root.tick_once()
            ticks += 1
            if root.status != Status.RUNNING or (until is not None and until()):
                break
            world.step()
        status = root.status
    finally:
        if root.status == Status.RUNNING:
            root.stop(Status.INVALID)
    return status, ticks


def settle(world: World) -> None:
    """Hold the robot for :data:`SETTLE_TICKS` so released objects come to rest."""
    world.robot.hold()
    for _ in range(SETTLE_TICKS):
        world.step()


def running_action(tree: TaskTree) -> tuple[str, int] | None:
    """The action the tree's last tick ran, and the step it measured, or None.

    Where one action ends and the next starts in the same tick, the next one.
    """
    for node in tree.decorated.iterate():
        if isinstance(node, TrackAction) and node.status == Status.RUNNING:
            assert node.last_step is not None  # a RUNNING tracker has measured a step
            return node.action, int(node.last_step)
    return None


def execute(
    tree: TaskTree,
    world: World,
    *,
    stop_at: tuple[str, int] | tuple[str, int, int] | None = None,
    until: Callable[[], bool] | None = None,
) -> Execution:
    """Execute a task graph's tree in ``world``, already reset to the run's condition.

    Args:
        tree: the task.
        world: the simulated world its robot lives in.
        stop_at: ``(action, step)`` or ``(action, step, start)``: stop right after that
            action has measured that step (to bring the robot back to a state of an
            earlier run) in its ``start``-th start of the run (the first by default; a
            loop starts an action once per pass); the status is then RUNNING and the
            robot is held there. Otherwise the world settles after the task ends,
            before the success check.
        until: called after every tick while the task runs (before the world steps);
            True stops the run there as ``stop_at`` does. With ``stop_at``, either
            stops it.

    The run always starts at step 0: a tree left RUNNING by its caller is stopped
    first (holding the robot). Whatever raises during the run (``world.step()``, say)
    propagates with the tree stopped and the robot held.
    """
    if tree.status == Status.RUNNING:
        tree.stop(Status.INVALID)
    if tree.compiled_revision != tree.graph.revision:
        tree.recompile()
    trackers = [n for n in tree.decorated.iterate() if isinstance(n, TrackAction)]
    starts = {id(t): t.starts for t in trackers}
    stop = until
    if stop_at is not None:
        reached = _stop_at(tree, stop_at)

        def stop() -> bool:
            return reached() or (until is not None and until())

    status, ticks = tick_in_world(tree, world, until=stop)
    if status != Status.RUNNING:
        settle(world)
    anomaly = tree.anomaly
    passes = 1
    if anomaly is not None:
        passes = sum(t.starts - starts[id(t)] for t in trackers if t.action == anomaly.action)
    return Execution(
        condition=world.condition,
        seed=world.seed,
        status=status,
        success=world.success(),
        ticks=ticks,
        anomaly=anomaly,
        fault=tree.fault,
        decisions=tree.trace,
        retries=tree.retries,
        retry_limit=tree.retry_limit,
        anomaly_pass=max(1, passes),
    )


def _stop_at(tree: TaskTree, where: tuple) -> Callable[[], bool]:
    """``until`` for :func:`tick_in_world`: true once the action has measured the step
    in its ``start``-th start of this run."""
    action, step, *rest = where
    start = int(rest[0]) if rest else 1
    trackers = find_trackers(tree, action)
    before = {id(t): t.starts for t in trackers}

    def until() -> bool:
        # a tracker that has not started in this run keeps its last run's last_step
        started = sum(t.starts - before[id(t)] for t in trackers)
        return started == start and any(
            t.last_step == step and t.starts > before[id(t)] and t.status == Status.RUNNING
            for t in trackers
        )

    return until
