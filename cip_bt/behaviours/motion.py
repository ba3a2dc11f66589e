"""Moving the robot along safe paths, leg by leg: what the policies at an anomaly do.

A :class:`SafeMotion` runs a list of :class:`Leg`\\ s: a move to a pose along a
:func:`~cip_bt.behaviours.safe_path.safe_path` (planned when the leg starts, from where
the robot then is), or opening the gripper where the hand is. Each tick it measures
(recording the sample) and commands the next target, all through its
:class:`~cip_bt.behaviours.robot_io.RobotIO`; after a move's last target it goes on
commanding it until the hand is there (within :data:`REACHED` metres, or after
:data:`SETTLE_TICKS`). When the last leg is done the robot is held. Stopped while
RUNNING (preemption, ``shutdown()``) it holds the robot; a robot fault holds it and
fails with the record.

:class:`SafeMove` is the motion on its own, SUCCESS at the end: a host application's
way of sending the robot to a known pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.behaviours.board import TaskBoard
from cip_bt.behaviours.robot_io import RobotFault, RobotIO
from cip_bt.behaviours.safe_path import PathLimits, safe_path
from cip_bt.behaviours.stopping import StopOnShutdown
from cip_bt.records import FaultRecord
from cip_bt.robot import Robot
from cip_bt.state import (
    CONTROL_RATE_HZ,
    GRASP_STATUS,
    GRIPPER_WIDTH,
    NO_OBJECT,
    ORIENTATION,
    POSITION,
    STATE_DIM,
)

REACHED = 0.01
"""How near its goal [m] the hand must be for a move to be done."""
SETTLE_TICKS = int(1.5 * CONTROL_RATE_HZ)
"""How long a move goes on commanding its goal after its last target, at most."""
OPEN_TICKS = int(0.6 * CONTROL_RATE_HZ)
"""How long opening the gripper takes: it is commanded open for this many ticks."""
OPEN_WIDTH = 0.08
"""The finger distance [m] an opening leg commands (the Panda hand's widest)."""


@dataclass(frozen=True)
class Leg:
    """One part of a safe motion.

    Attributes:
        pose: the name of the pose the leg goes to (``"start"``, ``"reject"``, ...); for
            an opening leg the pose it opens at.
        goal: position (3,) and quaternion (4,) to reach; None opens the gripper where
            the hand is. A NaN quaternion keeps the hand's orientation at the leg's start.
        gripper: the (g, h) every target of a move carries: what keeps the gripper as
            it is, or what keeps it open.
    """

    pose: str
    goal: np.ndarray | None
    gripper: tuple[float, float] = (OPEN_WIDTH, NO_OBJECT)


class SafeMotion(StopOnShutdown, py_trees.behaviour.Behaviour):
    """Runs legs of safe motion one after another (see the module).

    Subclasses choose the legs in :meth:`legs` (called when a run starts, with the
    first measured sample) and what the end means in :meth:`finished`.

    Args:
        name: the behaviour's name.
        robot: what is commanded and measured.
        board: where faults are published.
        limits: how the paths are shaped.
    """

    def __init__(
        self, name: str, *, robot: Robot, board: TaskBoard | None, limits: PathLimits
    ) -> None:
        super().__init__(name=name)
        self.robot = robot
        self.io = RobotIO(robot, node=name, board=board)
        self.limits = limits
        self.fault: FaultRecord | None = None
        self._legs: list[Leg] = []
        self._targets = np.zeros((0, STATE_DIM))
        self._index = 0
        self._settle = 0
        self._measured: list[np.ndarray] = []
        self._step = 0
        self._held = False

    # -- what subclasses say ------------------------------------------------------------

    def legs(self, x: np.ndarray) -> Sequence[Leg]:
        """The legs of this run, given the robot's sample ``x`` when it starts."""
        raise NotImplementedError

    def finished(self) -> Status:
        """The status once the last leg is done and the robot held."""
        return Status.SUCCESS

    # -- life cycle ---------------------------------------------------------------------

    def initialise(self) -> None:
        """A new motion: no legs yet (they are planned at the first tick)."""
        self.fault = None
        self._legs = []
        self._targets = np.zeros((0, STATE_DIM))
        self._index = self._settle = self._step = 0
        self._measured = []
        self._held = False
        self.feedback_message = "starting"

    def measurements(self) -> np.ndarray:
        """The samples measured in this motion so far, (M, 15)."""
        if not self._measured:
            return np.zeros((0, STATE_DIM))
        return np.array(self._measured)

    def start_motion(self, x: np.ndarray) -> None:
        """Take the legs of this run and plan the first (``x`` the robot's sample).

        Raises:
            RobotFault: the first leg's path is refused (not finite); the robot held.
        """
        self._legs = list(self.legs(x))
        if not self._legs:
            raise ValueError(f"{self.name}: a motion needs at least one leg")
        self._plan(x)

    def advance(self) -> Status:
        """One tick of motion: measure, record, command; the status after it."""
        try:
            x = self.io.measure(self._step)
            self._measured.append(x)
            if not self._legs:
                self.start_motion(x)
            elif self._index >= len(self._targets) and self._leg_done(x):
                self._legs.pop(0)
                if not self._legs:
                    return self._end()
                self._plan(x)
            target = self._targets[min(self._index, len(self._targets) - 1)]
            self.io.command(target, self._step)
        except RobotFault as fault:
            self.fault = fault.record
            self.feedback_message = fault.record.reason
            return Status.FAILURE
        self._index += 1
        self._step += 1
        return Status.RUNNING

    def update(self) -> Status:
        """Move on by one tick (see :meth:`advance`)."""
        return self.advance()

    def terminate(self, new_status: Status) -> None:
        """Hold the robot when stopped while RUNNING (preemption, shutdown)."""
        if new_status == Status.INVALID and self.status == Status.RUNNING and not self._held:
            problem = self.io.hold(self._step, why=f"while stopping {self.name}")
            if problem is not None:
                self.fault = problem
        self._held = False

    # -- pieces -------------------------------------------------------------------------

    def _plan(self, x: np.ndarray) -> None:
        """The targets of the first leg left, from the sample ``x``."""
        leg = self._legs[0]
        self._index = self._settle = 0
        if leg.goal is None:
            target = np.zeros(STATE_DIM)
            target[:7] = x[:7]
            target[GRIPPER_WIDTH], target[GRASP_STATUS] = leg.gripper
            self._targets = np.repeat(target[None, :], OPEN_TICKS, axis=0)
            self.feedback_message = f"opening the gripper at {leg.pose}"
            return
        goal = np.array(leg.goal, dtype=np.float64)
        if not np.isfinite(goal[ORIENTATION]).all():
            goal[ORIENTATION] = x[ORIENTATION]
        poses = safe_path(x[:7], goal, limits=self.limits)
        targets = np.zeros((len(poses), STATE_DIM))
        targets[:, :7] = poses
        targets[:, GRIPPER_WIDTH], targets[:, GRASP_STATUS] = leg.gripper
        self.io.check_targets(targets, self._step, what=f"the path to {leg.pose}")
        self._targets = targets
        self.feedback_message = f"moving to {leg.pose} ({len(targets)} steps)"

    def _leg_done(self, x: np.ndarray) -> bool:
        """Whether the current leg is over: an opening has had its ticks, a move is at
        its goal or has settled as long as it may."""
        if self._legs[0].goal is None:
            return True
        self._settle += 1
        goal = self._targets[-1, POSITION]
        return bool(np.linalg.norm(x[POSITION] - goal) <= REACHED) or (
            self._settle > SETTLE_TICKS
        )

    def _end(self) -> Status:
        problem = self.io.hold(self._step, why=f"at the end of {self.name}")
        self._held = True
        if problem is not None:
            self.fault = problem
            self.feedback_message = problem.reason
            return Status.FAILURE
        return self.finished()


class SafeMove(SafeMotion):
    """Move the robot to one pose along a safe path and hold it there; SUCCESS at the end.

    Args:
        name: the behaviour's name.
        robot: what is commanded and measured.
        pose: the name of the goal (for messages).
        goal: position (3,) and quaternion (4,); a NaN quaternion keeps the orientation.
        gripper: the (g, h) the targets carry; open by default.
        board: where faults are published, if anywhere.
        limits: how the path is shaped.
        open_first: open the gripper where the hand is before moving.
    """

    def __init__(
        self,
        name: str,
        *,
        robot: Robot,
        pose: str,
        goal: np.ndarray,
        gripper: tuple[float, float] = (OPEN_WIDTH, NO_OBJECT),
        board: TaskBoard | None = None,
        limits: PathLimits | None = None,
        open_first: bool = False,
    ) -> None:
        super().__init__(name, robot=robot, board=board, limits=limits or PathLimits())
        self.pose = pose
        self.goal = np.asarray(goal, dtype=np.float64)
        self.gripper = (float(gripper[0]), float(gripper[1]))
        self.open_first = bool(open_first)

    def legs(self, x: np.ndarray) -> list[Leg]:
        """Open (if asked), then the move."""
        opening = [Leg(self.pose, None)] if self.open_first else []
        return [*opening, Leg(self.pose, self.goal, self.gripper)]

    def finished(self) -> Status:
        """At the pose: SUCCESS."""
        self.feedback_message = f"at {self.pose}"
        return Status.SUCCESS
