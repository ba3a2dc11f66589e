"""The one path from behaviours to the robot: every call checked, every fault a record.

Behaviours never call ``measure``, ``command`` or ``hold`` on a robot themselves; each
owns a :class:`RobotIO` naming it. A call that raises, a sample that is not 15 finite
numbers, or a series of targets that is not (N, 15) finite numbers becomes a
:class:`~cip_bt.records.FaultRecord` naming the node, the step, the call and the reason.
The robot is then held (a hold that raises is added to the same record), the record is
published on the task's board, and :class:`RobotFault` is raised for the behaviour to
fail its branch. A hold that raises on its own (at an anomaly, at preemption) is
published as a fault too; nothing is swallowed.

A call that raises something that is not an ``Exception`` (``KeyboardInterrupt``,
``SystemExit``) is answered with a hold too, and then propagates. Once the task is
stopping (:mod:`cip_bt.behaviours.line`) every call is refused before it is made, and a
call under way when the stop came is followed by a hold; either is the run's fault record
("not called: the task was stopped", "returned after the task was stopped"). A robot
that declares ``call_deadline_s`` has each call abandoned past it: a fault, the robot
held.

The tracker calls :meth:`RobotIO.measure` and :meth:`RobotIO.command` at 50 Hz, so
they check cheaply: the sum of a sample is finite only if every value is, and the
targets are checked once per series (:meth:`RobotIO.check_targets`) rather than per
command.
"""

from __future__ import annotations

import math

import numpy as np

from cip_bt.behaviours.board import TaskBoard
from cip_bt.behaviours.line import CallTimedOut, RobotLine, call_deadline
from cip_bt.errors import RobotFault
from cip_bt.records import FaultRecord
from cip_bt.robot import Robot, robot_layout
from cip_bt.state import BASE_LAYOUT, STATE_DIM, StateLayout


def _described(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


class RobotIO:
    """The robot calls of one behaviour, each turning any fault into a published record.

    Every call goes through the task's :class:`~cip_bt.behaviours.line.RobotLine` (the
    board's, or one of its own without a board): refused once the task is stopping, and
    run within the robot's ``call_deadline_s`` when it declares one.

    Args:
        robot: the robot.
        node: the name of the behaviour, for the records.
        board: where records are published; None keeps them in the raised
            :class:`RobotFault` and the return values only.
        layout: the layout of the samples the behaviour uses (its model's). A robot
            whose layout extends it (a camera's feature after the 15 dimensions) is
            measured in full and the sample cut to ``layout``.

    Attributes:
        held: True when this RobotIO has held the robot since it last sent a command
            (a behaviour stopping then need not hold again); behaviours reset it when
            they start.

    Raises:
        ValueError: the robot's ``call_deadline_s`` is neither None nor a positive
            finite number.
    """

    __slots__ = ("_deadline", "_shape", "_take", "board", "held", "line", "node", "robot")

    def __init__(
        self,
        robot: Robot,
        *,
        node: str,
        board: TaskBoard | None = None,
        layout: StateLayout = BASE_LAYOUT,
    ) -> None:
        self.robot = robot
        self.node = node
        self.board = board
        measured = robot_layout(robot)
        wider = measured != layout and measured.extends(layout)
        self._shape = (measured.dim,) if wider else (layout.dim,)
        self._take = layout.dim if wider else None
        self.line = board.line if board is not None else RobotLine()
        self._deadline = call_deadline(robot)
        self.held = False

    def measure(self, step: int) -> np.ndarray:
        """The robot's current sample, all finite, of the behaviour's layout.

        Raises:
            RobotFault: ``measure()`` raised, did not return within the deadline or
                returned something else, or the task is stopping; robot held.
            BaseException: ``measure()`` raised one that is not an Exception
                (KeyboardInterrupt, SystemExit); robot held first.
        """
        line = self.line
        if line.stopping:
            raise self._refused(step, "measure")
        try:
            if self._deadline is None:
                raw = self.robot.measure()
            else:
                raw = line.call(self.robot.measure, self._deadline)
            x = np.asarray(raw, dtype=np.float64)
        except Exception as exc:  # any robot failure must not reach the host tree
            raise self._raised(exc, step, "measure") from exc
        except BaseException:  # KeyboardInterrupt, SystemExit: held, then on their way
            self._try_hold()
            raise
        if line.stopping:
            raise self._refused(step, "measure", late=True)
        if x.shape != self._shape:
            raise self.fail(
                step,
                "measure",
                f"robot.measure() returned shape {x.shape}, expected {self._shape}",
            )
        # A sum is NaN or inf if any value is; much cheaper than np.isfinite per tick.
        if not math.isfinite(sum(x.tolist())):
            raise self.fail(step, "measure", "robot.measure() returned NaN or inf")
        return x if self._take is None else x[: self._take]

    def command(self, target: np.ndarray, step: int) -> None:
        """Send ``target``, a row of a series passed by :meth:`check_targets`.

        Raises:
            RobotFault: ``command()`` raised or did not return within the deadline, or
                the task is stopping; robot held.
            BaseException: ``command()`` raised one that is not an Exception; robot
                held first.
        """
        line = self.line
        if line.stopping:
            raise self._refused(step, "command")
        robot = self.robot
        try:
            if self._deadline is None:
                robot.command(target)
            else:
                line.call(lambda: robot.command(target), self._deadline)
        except Exception as exc:
            raise self._raised(exc, step, "command") from exc
        except BaseException:
            self._try_hold()
            raise
        if line.stopping:
            raise self._refused(step, "command", late=True)
        self.held = False

    def _refused(self, step: int, call: str, *, late: bool = False) -> RobotFault:
        """The fault of a call the task's stop refused, or cut into (``late``); held."""
        if late:  # a signal handler stopped the task during the call
            reason = f"robot.{call}() returned after the task was stopped; held again"
        else:
            reason = f"robot.{call}() not called: the task was stopped"
        return self.fail(step, call, reason)

    def _raised(self, exc: Exception, step: int, call: str) -> RobotFault:
        """The fault of a call that raised ``exc`` (or ran past its deadline); held."""
        if isinstance(exc, CallTimedOut):
            reason = f"robot.{call}() did not return within {self._deadline:g} s (call_deadline_s)"
        else:
            reason = f"robot.{call}() raised {_described(exc)}"
        return self.fail(step, call, reason)

    def check_targets(self, series: np.ndarray, step: int, *, what: str) -> None:
        """Refuse a series of targets that is not (N, 15) finite numbers (a corrupted model).

        Nothing of a refused series reaches the robot.

        Raises:
            RobotFault: the series is refused; robot held.
        """
        series = np.asarray(series)
        if series.ndim != 2 or series.shape[1] != STATE_DIM or not len(series):
            reason = f"{what} has shape {series.shape}, expected (N, 15)"
        elif not np.isfinite(series).all():
            row = int(np.argmax(~np.isfinite(series).all(axis=1)))
            reason = f"{what} has NaN or inf at step {row}"
        else:
            return
        raise self.fail(step, "command", f"refused to command {reason}: a corrupted model")

    def hold(self, step: int, *, why: str) -> FaultRecord | None:
        """Hold the robot; a ``hold()`` that raises is published as a fault and returned.

        Args:
            step: the step the behaviour stopped at.
            why: what the hold is for, e.g. "at a wrench anomaly", for the record.
        """
        problem = self._try_hold()
        if problem is None:
            return None
        return self._publish(
            FaultRecord(node=self.node, step=step, call="hold", reason=f"{problem} {why}")
        )

    def fail(self, step: int, call: str, reason: str) -> RobotFault:
        """Hold the robot after a fault, publish the record, return the exception to raise."""
        problem = self._try_hold()
        if problem is not None:
            reason = f"{reason}; then {problem}"
        record = FaultRecord(node=self.node, step=step, call=call, reason=reason)
        return RobotFault(self._publish(record))

    def _try_hold(self) -> str | None:
        self.held = True
        try:
            self.line.call(self.robot.hold, self._deadline)
        except CallTimedOut:
            return f"robot.hold() did not return within {self._deadline:g} s (call_deadline_s)"
        except Exception as exc:
            return f"robot.hold() raised {_described(exc)}"
        return None

    def _publish(self, record: FaultRecord) -> FaultRecord:
        if self.board is not None:
            self.board.publish_fault(record)
        return record
