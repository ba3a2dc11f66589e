"""``TrackAction``: follow an action's mean trajectory, one step per tick."""

from __future__ import annotations

import math

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.learning import ActionModel
from cip_bt.records import FaultRecord
from cip_bt.robot import Robot
from cip_bt.state import STATE_DIM


class TrackAction(py_trees.behaviour.Behaviour):
    """Command an action's GMR mean step by step and record what the robot measures.

    At step k (one per tick) it measures the state ``x_k``, records it, and commands the
    mean sample ``k + 1`` for the next control period. :attr:`last_step` and
    :attr:`last_measurement` hold the step and sample of the latest tick, for the
    :class:`~cip_bt.behaviours.AnomalyGuard` above it. It is RUNNING until it has
    measured the last step, then SUCCESS. A robot that raises or measures a bad sample
    makes it hold the robot and FAIL, with the reason in :attr:`fault` and the feedback.

    Args:
        name: the behaviour's name (``track <action>`` in compiled trees).
        action: the name of the action in the task graph; the behaviour's name if None.
        model: the action's encoding; its ``mean`` is tracked.
        robot: what is commanded and measured.
        start_step: the step to start from, to resume an action (auto-refine).
    """

    def __init__(
        self,
        name: str,
        *,
        model: ActionModel,
        robot: Robot,
        action: str | None = None,
        start_step: int = 0,
    ) -> None:
        super().__init__(name=name)
        self.action = name if action is None else action
        if not 0 <= start_step < model.n_steps:
            raise ValueError(f"start_step must be in [0, {model.n_steps}), got {start_step}")
        self.model = model
        self.robot = robot
        self.start_step = int(start_step)
        self.step = self.start_step
        self.last_step: int | None = None
        self.last_measurement: np.ndarray | None = None
        self.fault: FaultRecord | None = None
        self._mean = model.mean
        self._last = model.n_steps - 1
        # Allocated at the first run: a compiled tree has many actions, few running.
        self._measured = np.empty((0, STATE_DIM))

    def measurements(self) -> np.ndarray:
        """The samples measured in this execution, steps ``start_step .. last_step``."""
        if self.last_step is None:
            return self._measured[:0].copy()
        return self._measured[self.start_step : self.last_step + 1].copy()

    def initialise(self) -> None:
        """Start from ``start_step`` with an empty record."""
        self.step = self.start_step
        self.last_step = None
        self.last_measurement = None
        self.fault = None
        if len(self._measured) != self.model.n_steps:
            self._measured = np.empty((self.model.n_steps, STATE_DIM))
        self._measured.fill(np.nan)
        self.feedback_message = f"tracking steps {self.step}..{self._last}"

    def update(self) -> Status:
        """Measure, record, command the next mean sample."""
        step = self.step
        try:
            x = np.asarray(self.robot.measure(), dtype=np.float64)
        except Exception as exc:  # any robot failure must not reach the host tree
            return self._fail(step, f"robot.measure() raised {type(exc).__name__}: {exc}")
        if x.shape != (STATE_DIM,):
            return self._fail(step, f"robot.measure() returned shape {x.shape}, expected (15,)")
        # A sum is NaN or inf if any sample is; much cheaper than np.isfinite per tick.
        if not math.isfinite(sum(x.tolist())):
            return self._fail(step, "robot.measure() returned NaN or inf")
        row = self._measured[step]
        row[:] = x
        self.last_step = step
        self.last_measurement = row
        last = step >= self._last
        try:
            self.robot.command(self._mean[step if last else step + 1])
        except Exception as exc:
            return self._fail(step, f"robot.command() raised {type(exc).__name__}: {exc}")
        if last:
            self.feedback_message = f"done ({self._last + 1} steps)"
            return Status.SUCCESS
        self.step = step + 1
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Hold the robot when interrupted (INVALID while running)."""
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            hold_quietly(self.robot)

    def _fail(self, step: int, reason: str) -> Status:
        problem = hold_quietly(self.robot)
        if problem:
            reason = f"{reason}; {problem}"
        self.fault = FaultRecord(node=self.name, step=step, reason=reason)
        self.feedback_message = reason
        return Status.FAILURE


def hold_quietly(robot: Robot) -> str:
    """Hold the robot; return a description of the failure if ``hold()`` raised."""
    try:
        robot.hold()
    except Exception as exc:
        return f"robot.hold() raised {type(exc).__name__}: {exc}"
    return ""
