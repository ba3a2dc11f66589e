"""What the robot does at an anomaly while its question waits: the policies.

Today's answer, and the default, is to hold: the :class:`~cip_bt.behaviours.AnomalyGuard`
holds the robot where the monitor fired and the task fails; someone must come and
answer. The other two policies keep the cell safe and, for the second, working:

* :class:`Retreat` takes the robot along a safe path (up, across, down) to a named safe
  pose and holds it there, the gripper kept as it was;
* :class:`RejectAndContinue` takes it to where rejects go, opens the gripper, and
  returns it to the start of the task (the first action's first sample, as taught),
  so that the next run can take the next part.

A policy never resumes the action whose monitor fired, nor any other action: it moves
only along its own safe path, and only after an anomaly of one of the actions it is
given (its ``actions``), with no fault or retry limit beside it. Its
first tick takes the robot (it measures and publishes a
:class:`~cip_bt.records.PolicyRecord` with status "running", commanding nothing, so
the robot is still held where the anomaly stopped it); it moves from the next tick on;
at the end it holds the robot, publishes the record "done" with the samples it
measured, and fails: the task did not do its job on this part. Stopped while RUNNING,
or by a robot fault, it holds the robot and publishes "stopped".

In a compiled tree the policies sit in a :class:`PolicySelector` after the task's own
tree: it runs the task, and when the task fails, the policies in turn; one whose
actions do not include the anomaly's fails at once, without a robot call.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.behaviours.board import TaskBoard
from cip_bt.behaviours.motion import OPEN_WIDTH, Leg, SafeMotion
from cip_bt.behaviours.robot_io import RobotFault
from cip_bt.behaviours.safe_path import PathLimits
from cip_bt.behaviours.stopping import StopOnShutdown
from cip_bt.behaviours.walk import FlatIterate
from cip_bt.records import AnomalyRecord, PolicyRecord
from cip_bt.robot import Robot
from cip_bt.state import GRASP_STATUS, GRIPPER_WIDTH, NO_OBJECT

POLICIES = ("hold", "retreat", "reject")
"""The policies at an anomaly: hold where it stopped (the default), retreat to a safe
pose, reject the part and continue."""


class AnomalyPolicy(SafeMotion):
    """A policy for the anomalies of some actions (see the module).

    Args:
        name: the behaviour's name.
        actions: the actions whose anomalies it answers.
        robot: what is commanded and measured.
        board: the task's board: the anomaly is read there, the records published.
        means: each action's mean trajectory, to repeat the gripper part of the
            action's last target (so that the gripper keeps its command while moving).
        poses: the goals by name, position (3,) and quaternion (4,) each.
        limits: how the safe paths are shaped.
    """

    policy = ""
    final_pose = "start"
    """The pose the policy ends at."""

    def __init__(
        self,
        name: str,
        *,
        actions: Iterable[str],
        robot: Robot,
        board: TaskBoard,
        means: Mapping[str, np.ndarray],
        poses: Mapping[str, np.ndarray],
        limits: PathLimits,
    ) -> None:
        super().__init__(name, robot=robot, board=board, limits=limits)
        self.actions = frozenset(actions)
        self.board = board
        self.means = dict(means)
        self.poses = {k: np.asarray(v, dtype=np.float64) for k, v in poses.items()}
        self.anomaly: AnomalyRecord | None = None
        self.record: PolicyRecord | None = None

    def initialise(self) -> None:
        """A new run: nothing claimed yet."""
        super().initialise()
        self.anomaly = None
        self.record = None

    def update(self) -> Status:
        """Claim the robot after an anomaly of one of its actions, then move."""
        if self.anomaly is None:
            return self._claim()
        status = self.advance()
        if status == Status.FAILURE and self.record is not None and self.record.status != "done":
            self._publish("stopped")
        return status

    def terminate(self, new_status: Status) -> None:
        """Hold when stopped while moving; the record says it was stopped."""
        stopped = new_status == Status.INVALID and self.status == Status.RUNNING
        super().terminate(new_status)
        if stopped and self.record is not None:
            self._publish("stopped")

    def finished(self) -> Status:
        """The robot is held at the end: the record "done"; the task failed on this part."""
        self._publish("done")
        self.feedback_message = self.record.describe() if self.record else "done"
        return Status.FAILURE

    def kept_gripper(self) -> tuple[float, float]:
        """The (g, h) of the anomalous action's last target: repeated, it keeps the
        gripper's command as it was (open, closing or holding)."""
        assert self.anomaly is not None
        mean = self.means[self.anomaly.action]
        last = mean[min(self.anomaly.t_anomaly + 1, len(mean) - 1)]
        return float(last[GRIPPER_WIDTH]), float(last[GRASP_STATUS])

    def _claim(self) -> Status:
        anomaly = self.board.anomaly
        board = self.board
        mine = anomaly is not None and anomaly.action in self.actions
        if not mine or board.fault is not None or board.retry_limit is not None:
            self.feedback_message = "not for this stop: held where it stopped"
            return Status.FAILURE
        self.anomaly = anomaly
        try:
            x = self.io.measure(0)
            self._measured.append(x)
            self.start_motion(x)
            self._step = 1  # the steps count the policy's ticks, this one 0
        except RobotFault as fault:
            self.fault = fault.record
            self.feedback_message = fault.record.reason
            self._publish("stopped")
            return Status.FAILURE
        self._publish("running")
        return Status.RUNNING

    def _publish(self, status: str) -> None:
        assert self.anomaly is not None
        pose = self._legs[0].pose if self._legs else self.final_pose
        self.record = PolicyRecord(
            policy=self.policy,
            action=self.anomaly.action,
            t_anomaly=self.anomaly.t_anomaly,
            pose=pose,
            status=status,
            measurements=self.measurements(),
        )
        self.board.publish_policy(self.record)


class Retreat(AnomalyPolicy):
    """Retreat to a named safe pose along a safe path and hold there (see the module).

    Args:
        name: the behaviour's name.
        pose: the name of the safe pose, a key of ``poses``.
        **kwargs: as for :class:`AnomalyPolicy`.
    """

    policy = "retreat"

    def __init__(self, name: str, *, pose: str, **kwargs) -> None:
        super().__init__(name, **kwargs)
        if pose not in self.poses:
            raise ValueError(f"{name}: no pose {pose!r}; poses: {sorted(self.poses)}")
        self.pose = self.final_pose = pose

    def legs(self, x: np.ndarray) -> list[Leg]:
        """The one move, the gripper kept as it was."""
        return [Leg(self.pose, self.poses[self.pose], self.kept_gripper())]


class RejectAndContinue(AnomalyPolicy):
    """Put the part where rejects go, then return to the start (see the module).

    Args:
        name: the behaviour's name.
        reject: the name of the pose where rejects are let go, a key of ``poses``.
        **kwargs: as for :class:`AnomalyPolicy`; ``poses`` must hold ``"start"``.
    """

    policy = "reject"

    def __init__(self, name: str, *, reject: str, **kwargs) -> None:
        super().__init__(name, **kwargs)
        missing = sorted({reject, "start"} - set(self.poses))
        if missing:
            raise ValueError(f"{name}: no poses {missing}; poses: {sorted(self.poses)}")
        self.reject = reject

    def legs(self, x: np.ndarray) -> list[Leg]:
        """To the reject pose holding the part, open, back to the start open."""
        opened = (OPEN_WIDTH, NO_OBJECT)
        return [
            Leg(self.reject, self.poses[self.reject], self.kept_gripper()),
            Leg(self.reject, None, opened),
            Leg("start", self.poses["start"], opened),
        ]


class PolicySelector(StopOnShutdown, FlatIterate, py_trees.composites.Selector):
    """The task's tree, then its policies: ``Selector(memory)[task, policy, ...]``.

    A py_trees ``Selector`` that also stops on ``shutdown()``: while the task runs it
    runs; when it succeeds the selector succeeds; when it fails the policies are ticked
    in turn, and each that is not for this stop fails at once (see the module).

    Args:
        name: the behaviour's name.
        children: the task's root, then the policies.
    """

    def __init__(self, name: str, *, children: list[py_trees.behaviour.Behaviour]) -> None:
        super().__init__(name=name, memory=True, children=children)

    def initialise(self) -> None:
        """A new run: the task and every policy start INVALID (none keeps the status
        of the last run)."""
        super().initialise()
        for child in self.children:
            if child.status != Status.INVALID:
                child.stop(Status.INVALID)
