"""The parallel gripper: coupled fingers, open to a width or close with a force limit.

Both fingers are position-controlled motors with the same force limit, and a gear
constraint couples them, like the Panda hand's single drive. Opening drives them to
half the commanded width each; closing drives them towards zero until they stop on an
object, where they press with the force limit.

The grasp status h (see :mod:`cip_bt.state`) follows the fingers: MOVING while the width
changes, HOLDING once the fingers stand still on an object while pressing, NO_OBJECT
when the gripper stands open or has closed on nothing. Standing still means two
consecutive 50 Hz samples below the moving speed, so the instant a command starts
the fingers moving never reads as a grasp. Once HOLDING, the status stays so while the
gripper is closed and the width stays within ``slip_width`` of where the fingers
stopped: an object rocking in the fingers while it is carried and turned moves them a
little, and a flickering h would read as a release to anyone replaying the series.
"""

from __future__ import annotations

import pybullet as pb

from cip_bt.robot import GripperCommand
from cip_bt.sim.config import GripperParams
from cip_bt.state import HOLDING, MOVING, NO_OBJECT

_STILL_SAMPLES = 2
_PRESSING_FRACTION = 0.5


class Gripper:
    """Drives the two finger joints of a PyBullet body.

    Args:
        client: PyBullet client id.
        body: the robot's body id.
        joints: the two finger joint indices.
        params: gripper parameters.
    """

    def __init__(
        self, *, client: int, body: int, joints: tuple[int, int], params: GripperParams
    ) -> None:
        self.client = client
        self.body = body
        self.joints = joints
        self.params = params
        self.command: GripperCommand = GripperCommand(close=False, width=params.max_width)
        self.status = NO_OBJECT
        self._still = 0
        self._held_width = 0.0
        gear = pb.createConstraint(
            body, joints[0], body, joints[1],
            jointType=pb.JOINT_GEAR, jointAxis=[1, 0, 0],
            parentFramePosition=[0, 0, 0], childFramePosition=[0, 0, 0],
            physicsClientId=client,
        )
        pb.changeConstraint(
            gear, gearRatio=-1, erp=0.1, maxForce=2.0 * params.grasp_force,
            physicsClientId=client,
        )

    def reset(self, *, width: float) -> None:
        """Put the fingers at ``width`` at rest and command them to stay open there."""
        width = self._clip(width)
        for joint in self.joints:
            pb.resetJointState(self.body, joint, 0.5 * width, 0.0, physicsClientId=self.client)
        self.command = GripperCommand(close=False, width=width)
        self._drive()
        self.status = NO_OBJECT
        self._still = _STILL_SAMPLES

    def state(self) -> dict[str, float | bool]:
        """The drive's command and the status's memory, for :meth:`restore`."""
        return {
            "close": self.command.close, "width": self.command.width, "status": self.status,
            "still": self._still, "held_width": self._held_width,
        }

    def restore(self, state: dict[str, float | bool]) -> None:
        """Command and remember as :meth:`state` said (the fingers' joints are set apart)."""
        self.command = GripperCommand(close=bool(state["close"]), width=float(state["width"]))
        self.status = float(state["status"])
        self._still = int(state["still"])
        self._held_width = float(state["held_width"])
        self._drive()

    def apply(self, command: GripperCommand) -> None:
        """Follow ``command``; an open width within the deadband of the last is ignored."""
        width = self._clip(command.width)
        if command.close == self.command.close:
            if command.close:
                return
            if abs(width - self.command.width) < self.params.width_deadband:
                return
        self.command = GripperCommand(close=command.close, width=width)
        self._still = 0
        self._drive()

    def update_status(self, *, width: float, width_rate: float, finger_force: float) -> float:
        """Update and return h from the fingers' width [m], its rate [m/s] and force [N]."""
        p = self.params
        if (
            self.status == HOLDING
            and self.command.close
            and width > p.empty_width
            and abs(width - self._held_width) <= p.slip_width
        ):
            return self.status
        if abs(width_rate) > p.moving_speed:
            self._still = 0
        elif self._still < _STILL_SAMPLES:
            self._still += 1
        if self._still < _STILL_SAMPLES:
            self.status = MOVING
        elif (
            self.command.close
            and width > p.empty_width
            and finger_force >= _PRESSING_FRACTION * p.grasp_force
        ):
            self.status = HOLDING
            self._held_width = width
        else:
            self.status = NO_OBJECT
        return self.status

    def _clip(self, width: float) -> float:
        return min(max(float(width), 0.0), self.params.max_width)

    def _drive(self) -> None:
        target = 0.0 if self.command.close else 0.5 * self.command.width
        for joint in self.joints:
            pb.setJointMotorControl2(
                self.body, joint, pb.POSITION_CONTROL,
                targetPosition=target, force=self.params.grasp_force,
                maxVelocity=self.params.finger_speed, physicsClientId=self.client,
            )
