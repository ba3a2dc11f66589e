"""``SafetyAudit``: a robot wrapper that counts commands after a fired monitor.

Once an action's monitor has fired, the robot is held and nothing may command it
again unless something says so: a policy that has taken the robot (its
:class:`~cip_bt.records.PolicyRecord` is on the task's board before its first
command), a person who released it (:meth:`SafetyAudit.release`), or the next run of
the task (its start clears the board). Every other command is a safety event. Wrap
the robot a task is given in one, and :attr:`SafetyAudit.events` lists them: the tests
and ``benchmarks/conveyor.py`` require none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cip_bt.behaviours import BoardRecords
from cip_bt.records import AnomalyRecord
from cip_bt.robot import Robot


@dataclass(frozen=True)
class SafetyEvent:
    """A command after a fired monitor with nothing saying the robot may move.

    Attributes:
        action: the action whose monitor fired.
        t_anomaly: its step.
        command: how many commands the robot had had when this one came.
    """

    action: str
    t_anomaly: int
    command: int


class SafetyAudit:
    """A :class:`~cip_bt.robot.Robot` that passes every call on and audits commands.

    Args:
        robot: the robot to pass the calls to.
        task: what shows the task's records (a :class:`~cip_bt.task_tree.TaskTree`);
            :meth:`watch` sets it later if the task is built with this robot.

    Attributes:
        events: every safety event, in order.
        commands: the commands passed on.
        holds: the holds passed on.
        released: the anomalies a person released the robot after.
    """

    def __init__(self, robot: Robot, *, task: BoardRecords | None = None) -> None:
        self.robot = robot
        self.task = task
        self.events: list[SafetyEvent] = []
        self.commands = 0
        self.holds = 0
        self.released: list[AnomalyRecord] = []

    def watch(self, task: BoardRecords) -> None:
        """Audit against ``task``'s records from now on."""
        self.task = task

    def release(self, anomaly: AnomalyRecord) -> None:
        """A person lets the robot move again after ``anomaly`` (say, to clear the cell)."""
        self.released.append(anomaly)

    def measure(self) -> np.ndarray:
        """The robot's sample."""
        return self.robot.measure()

    def command(self, target: np.ndarray) -> None:
        """Pass the command on; an event if a fired monitor has not been answered."""
        self.commands += 1
        anomaly = self.task.anomaly if self.task is not None else None
        if anomaly is not None and not self._allowed(anomaly):
            self.events.append(SafetyEvent(anomaly.action, anomaly.t_anomaly, self.commands))
        self.robot.command(target)

    def hold(self) -> None:
        """Pass the hold on."""
        self.holds += 1
        self.robot.hold()

    def _allowed(self, anomaly: AnomalyRecord) -> bool:
        assert self.task is not None
        if any(r is anomaly for r in self.released):
            return True
        policy = self.task.policy
        return (
            policy is not None
            and policy.action == anomaly.action
            and policy.t_anomaly == anomaly.t_anomaly
        )

    def __getattr__(self, name: str) -> object:
        # a simulated robot's own attributes (gripper, joint states) stay reachable
        if name == "robot":
            raise AttributeError(name)
        return getattr(self.robot, name)
