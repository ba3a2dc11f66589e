"""``TrackAction``: follow an action's mean trajectory, one step per tick."""

from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.behaviours.board import TaskBoard
from cip_bt.behaviours.robot_io import RobotFault, RobotIO
from cip_bt.behaviours.stopping import StopOnShutdown
from cip_bt.learning import ActionModel
from cip_bt.records import FaultRecord
from cip_bt.robot import Robot
from cip_bt.state import STATE_DIM
from cip_bt.validation import check_scalar


class TrackAction(StopOnShutdown, py_trees.behaviour.Behaviour):
    """Command an action's GMR mean step by step and record what the robot measures.

    At step k (one per tick) it measures the state ``x_k``, records it, and commands the
    mean sample ``k + 1`` for the next control period (its 15 base dimensions: a vision
    model's chromaticity is what the camera should see, not a command). :attr:`last_step` and
    :attr:`last_measurement` hold the step and sample of the latest tick, for the
    :class:`~cip_bt.behaviours.AnomalyGuard` above it. It is RUNNING until it has
    measured the last step, then SUCCESS.

    Every robot call goes through :class:`~cip_bt.behaviours.robot_io.RobotIO`: a robot
    that raises or measures a bad sample, or a mean that is not finite (a corrupted
    model, refused before anything is commanded), makes it hold the robot and FAIL with
    the record in :attr:`fault` (and on the board). Stopped while RUNNING (preemption,
    :meth:`halt`, ``shutdown()``) it holds the robot once; a hold that raises is a fault.

    Args:
        name: the behaviour's name (``track <action>`` in compiled trees).
        action: the name of the action in the task graph; the behaviour's name if None.
        model: the action's encoding; its ``mean`` is tracked.
        robot: what is commanded and measured.
        start_step: the step to start from, to resume an action (auto-refine).
        board: where faults are published; None keeps them in :attr:`fault` only.

    Attributes:
        starts: how many times it has started (``initialise()``) since it was built;
            in a loop it starts once per pass, so a host can tell the passes apart.
        last_step: the step measured in the latest tick; None before the first.
        last_measurement: the sample measured in the latest tick; None before the first.
        fault: the :class:`~cip_bt.records.FaultRecord` of this execution, or None.
    """

    def __init__(
        self,
        name: str,
        *,
        model: ActionModel,
        robot: Robot,
        action: str | None = None,
        start_step: int = 0,
        board: TaskBoard | None = None,
    ) -> None:
        super().__init__(name=name)
        self.action = name if action is None else action
        check_scalar(start_step, "start_step", int, min_val=0, max_val=model.n_steps - 1)
        self.model = model
        self.robot = robot
        self.io = RobotIO(robot, node=name, board=board, layout=model.layout)
        self.start_step = int(start_step)
        self.step = self.start_step
        self.last_step: int | None = None
        self.last_measurement: np.ndarray | None = None
        self.fault: FaultRecord | None = None
        self.starts = 0
        self._mean = _commands(model)
        self._last = model.n_steps - 1
        self._refused: FaultRecord | None = None
        # Allocated at the first run: a compiled tree has many actions, few running.
        self._measured = np.empty((0, model.layout.dim))

    def measurements(self) -> np.ndarray:
        """The samples measured in this execution, steps ``start_step .. last_step``."""
        if self.last_step is None:
            return self._measured[:0].copy()
        return self._measured[self.start_step : self.last_step + 1].copy()

    def initialise(self) -> None:
        """Start from ``start_step`` with an empty record; refuse a corrupted mean."""
        self.starts += 1
        self.step = self.start_step
        self.last_step = None
        self.last_measurement = None
        self.fault = None
        self.io.held = False
        self._mean = _commands(self.model)
        self._refused = None
        try:
            self.io.check_targets(self._mean, self.step, what=f"the mean of {self.action}")
        except RobotFault as fault:
            self._refused = fault.record
        if len(self._measured) != self.model.n_steps:
            self._measured = np.empty((self.model.n_steps, self.model.layout.dim))
        self._measured.fill(np.nan)
        self.feedback_message = f"tracking steps {self.step}..{self._last}"

    def update(self) -> Status:
        """Measure, record, command the next mean sample."""
        if self._refused is not None:
            return self._failed(self._refused)
        step = self.step
        io = self.io
        try:
            x = io.measure(step)
            row = self._measured[step]
            row[:] = x
            self.last_step = step
            self.last_measurement = row
            last = step >= self._last
            io.command(self._mean[step if last else step + 1], step)
        except RobotFault as fault:
            return self._failed(fault.record)
        if last:
            self.feedback_message = f"done ({self._last + 1} steps)"
            return Status.SUCCESS
        self.step = step + 1
        return Status.RUNNING

    def halt(self, why: str) -> FaultRecord | None:
        """Hold the robot and stop (INVALID if RUNNING), e.g. at an anomaly.

        Returns the fault if ``hold()`` raised (also in :attr:`fault` and on the board).
        """
        problem = self.io.hold(self._held_step(), why=why)
        if problem is not None:
            self.fault = problem
        if self.status == Status.RUNNING:
            self.stop(Status.INVALID)  # held already: terminate() does not hold again
        return problem

    def terminate(self, new_status: Status) -> None:
        """Hold the robot when stopped while RUNNING (preemption, shutdown), unless it is
        held since the last command (a halt, a robot call that raised)."""
        if new_status == Status.INVALID and self.status == Status.RUNNING and not self.io.held:
            problem = self.io.hold(self._held_step(), why=f"while stopping {self.action}")
            if problem is not None:
                self.fault = problem

    def _held_step(self) -> int:
        return self.start_step if self.last_step is None else self.last_step

    def _failed(self, record: FaultRecord) -> Status:
        self.fault = record
        self.feedback_message = record.reason
        return Status.FAILURE


def _commands(model: ActionModel) -> np.ndarray:
    """The part of the mean that is commanded: the 15 base dimensions (a camera's
    feature is sensed, never commanded), a view of the read-only mean."""
    mean = model.mean
    return mean if mean.shape[1] == STATE_DIM else mean[:, :STATE_DIM]
