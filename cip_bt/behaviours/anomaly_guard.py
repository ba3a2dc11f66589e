"""``AnomalyGuard``: monitor a tracked action and stop it at an anomaly (Sect. 4.2)."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from cip_bt.behaviours.board import TaskBoard
from cip_bt.behaviours.stopping import StopOnShutdown
from cip_bt.behaviours.track_action import TrackAction
from cip_bt.graph import split_step
from cip_bt.learning import AnomalyMonitor
from cip_bt.records import AnomalyRecord, FaultRecord


class AnomalyGuard(StopOnShutdown, py_trees.decorators.Decorator):
    """Run an anomaly monitor on every measurement of a :class:`TrackAction`.

    On an anomaly the robot is held, the action is stopped, the guard returns FAILURE
    and an :class:`~cip_bt.records.AnomalyRecord` is published on the board. A fault
    of the child (or of the monitor) is published as a
    :class:`~cip_bt.records.FaultRecord`; so is a hold that raises at the anomaly,
    next to the anomaly. With ``monitoring`` off (auto-refine) the guard only passes
    the child's status through.

    Args:
        name: the behaviour's name.
        child: the action tracker to watch.
        monitor: the action's anomaly monitor.
        board: where records are published.
        alpha: placement of a decision state for the record's ``t_alpha`` (Eq. 5).
        monitoring: whether anomalies are detected.
    """

    def __init__(
        self,
        name: str,
        *,
        child: TrackAction,
        monitor: AnomalyMonitor,
        board: TaskBoard,
        alpha: float,
        monitoring: bool = True,
    ) -> None:
        super().__init__(name=name, child=child)
        self.tracker = child
        self.monitor = monitor
        self.board = board
        self.alpha = float(alpha)
        self.monitoring = bool(monitoring)
        self.anomaly: AnomalyRecord | None = None

    def initialise(self) -> None:
        """Forget the previous execution."""
        self.monitor.reset()
        self.anomaly = None
        self.feedback_message = "monitoring" if self.monitoring else "monitoring off"

    def update(self) -> Status:
        """Check the child's latest measurement against the action's model."""
        tracker = self.tracker
        if tracker.status == Status.FAILURE:
            if tracker.fault is not None and self.board.fault is not tracker.fault:
                self.board.publish_fault(tracker.fault)
            self.feedback_message = tracker.feedback_message
            return Status.FAILURE
        step, measured = tracker.last_step, tracker.last_measurement
        if not self.monitoring or step is None or measured is None:
            return tracker.status
        try:
            # The tracker's RobotIO has checked the sample's shape and finiteness.
            found = self.monitor.update_measured(step, measured)
        except Exception as exc:
            reason = f"anomaly monitor raised {type(exc).__name__}: {exc}"
            problem = tracker.halt("after the anomaly monitor failed")
            if problem is not None:
                reason = f"{reason}; then {problem.reason}"
            record = FaultRecord(node=self.name, step=step, call="monitor", reason=reason)
            self.board.publish_fault(record)
            self.feedback_message = reason
            return Status.FAILURE
        if found is None:
            return tracker.status
        self.anomaly = AnomalyRecord(
            action=tracker.action,
            t_thresh=int(found.t_thresh),
            t_anomaly=int(found.t_anomaly),
            t_alpha=split_step(
                found.t_thresh, consecutive=self.monitor.consecutive, alpha=self.alpha
            ),
            modality=found.modality,
            ratios=dict(found.ratios),
            measurements=tracker.measurements(),
        )
        problem = tracker.halt(f"at a {found.modality} anomaly")
        self.board.publish_anomaly(self.anomaly)
        self.feedback_message = self.anomaly.describe()
        if problem is not None:
            self.feedback_message += f"; {problem.reason}"
        return Status.FAILURE
