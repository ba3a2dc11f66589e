"""The simulated Panda: arm under impedance control, gripper and wrist sensor.

``SimRobot`` implements :class:`cip_bt.robot.Robot`. Its :meth:`SimRobot.run_tick`
advances one 50 Hz period: it expands the impedance law around the current state,
then at each of the 1 kHz physics steps reads the arm's joint states and the wrist
sensor in one call, evaluates the law, sends the arm torques and steps the physics.
At the end of the period it reads every joint once more and forms the 15-D sample
that :meth:`SimRobot.measure` returns until the next period (followed by the feature
of its world's camera, when it has one: the vision layout).
"""

from __future__ import annotations

import math
from operator import itemgetter
from pathlib import Path
from typing import Protocol

import numpy as np
import pinocchio as pin
import pybullet as pb
import pybullet_data

from cip_bt.errors import SimulationError
from cip_bt.robot import GripperRule
from cip_bt.sim.config import RobotConfig
from cip_bt.sim.controller import ImpedanceController
from cip_bt.sim.gripper import Gripper
from cip_bt.sim.sensors import WristSensor
from cip_bt.sim.setpoint import SetpointInterpolator
from cip_bt.state import (
    BASE_LAYOUT,
    CONTROL_RATE_HZ,
    GRASP_STATUS,
    GRIPPER_WIDTH,
    ORIENTATION,
    POSITION,
    STATE_DIM,
    WRENCH,
    StateLayout,
    check_states,
)

HEMISPHERE = np.array([0.0, 1.0, 0.0, 0.0])
"""Orientation samples after a reset are put on the hemisphere of this quaternion
(the hand pointing down), later ones on the hemisphere of their predecessor."""


# All collision filter groups, and a group bit of the robot's own (Bullet's predefined
# groups use the bits up to 32).
_ALL_FILTERS = -1
_ROBOT_FILTER = 64

class Injected(Protocol):
    """A fault acting on the robot while it runs (see :mod:`cip_bt.sim.faults`)."""

    def before_step(self) -> None:
        """Act before one physics step (push the hand, say)."""

    def alter_sample(self, sample: np.ndarray, time: float) -> None:
        """Change the measured 15-D sample in place (a sensor's bias, say)."""


class Camera(Protocol):
    """What the robot reads of its world's camera (see :mod:`cip_bt.sim.camera`)."""

    layout: StateLayout
    feature: np.ndarray


# Position and velocity of a joint in what pybullet.getJointStates returns per joint.
_position = itemgetter(0)
_velocity = itemgetter(1)



def urdf_path(config: RobotConfig) -> Path:
    """The robot's URDF file inside ``pybullet_data``."""
    return Path(pybullet_data.getDataPath()) / config.urdf


_SCALAR_FIRST = np.array([3, 0, 1, 2])
"""Pinocchio's quaternion coefficients (x, y, z, w) reordered to (w, x, y, z)."""


def rotation_to_quaternion(rotation: np.ndarray) -> np.ndarray:
    """Scalar-first unit quaternion of a rotation matrix."""
    return pin.Quaternion(rotation).coeffs()[_SCALAR_FIRST]


def quaternion_to_rotation(quaternion: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a scalar-first unit quaternion (not normalised again)."""
    w, x, y, z = quaternion.tolist()
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


class SimRobot:
    """The Panda in a PyBullet world; implements the ``Robot`` protocol.

    The robot's base stands at the world origin, on the table top (z = 0).

    Args:
        client: PyBullet client id; the world's gravity and time step must be set.
        config: robot description.

    Attributes:
        body: the PyBullet body id.
        model: the pinocchio model (7 arm joints, then 2 finger joints).
        controller: the impedance controller.
        interpolator: turns commanded targets into per-step setpoints.
        gripper: the fingers' drive and the grasp status.
        gripper_rule: turns targets' (g, h) into gripper commands (shared by all robots).
        sensor: the wrist force-torque sensor.
        exact_control: evaluate the full control law at every step instead of its
            per-tick expansion (about 2.5 times slower; for checks and benchmarks).
        injected: a fault acting on the robot, or None; a reset removes it.
        camera: the world's camera, whose feature follows the 15 dimensions of each
            sample, or None.
    """

    def __init__(self, *, client: int, config: RobotConfig) -> None:
        self.client = client
        self.config = config
        self.model = pin.buildModelFromUrdf(str(urdf_path(config)))
        if self.model.nq != 9:
            raise ValueError(f"{config.urdf}: expected 7 arm and 2 finger joints")
        arm = list(config.arm_joints)
        fingers = list(config.finger_joints)
        # Pinocchio's joint order (arm, fingers), then the sensor joint; within a tick
        # only the arm and the sensor are read.
        self._read = arm + fingers + [config.sensor_joint]
        self._read_fast = arm + [config.sensor_joint]
        self._arm = arm
        self._arm_count = len(arm)
        self.controller = ImpedanceController(
            model=self.model, tcp_frame=config.tcp_frame,
            params=config.impedance, torque_limits=config.torque_limits,
        )
        self.gripper_rule = GripperRule()
        self.interpolator = SetpointInterpolator(
            params=config.setpoint, period=1.0 / CONTROL_RATE_HZ,
            substeps=config.steps_per_tick,
        )
        self._sample = np.zeros(STATE_DIM)
        self._q = np.zeros(9)
        self._v = np.zeros(9)
        self._finger_force = 0.0
        self._state_sum = 0.0
        self._fastest = 0.0
        self._reaction: tuple[float, ...] = (0.0,) * 6
        self._time_steps = 0
        self.exact_control = False
        self.injected: Injected | None = None
        self.camera: Camera | None = None
        self._stepped = False
        self.body = -1
        self.load()

    def load(self) -> None:
        """Load the robot into the client's (new) simulation; call after resetSimulation."""
        client, config = self.client, self.config
        self.body = pb.loadURDF(
            str(urdf_path(config)),
            useFixedBase=True,
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        # The default velocity motors would fight the torque commands.
        pb.setJointMotorControlArray(
            self.body, self._arm, pb.VELOCITY_CONTROL, forces=[0.0] * self._arm_count,
            physicsClientId=client,
        )
        self._filter_self_collision()
        pb.enableJointForceTorqueSensor(
            self.body, config.sensor_joint, True, physicsClientId=client
        )
        self.sensor = self._make_sensor()
        self.gripper = Gripper(
            client=client, body=self.body, joints=config.finger_joints, params=config.gripper
        )

    # ----------------------------------------------------------------- setup
    def _filter_self_collision(self) -> None:
        """Keep the robot's links out of each other's broadphase pairs.

        Without ``URDF_USE_SELF_COLLISION`` PyBullet never lets two links of the robot
        collide, but it still pairs every two links whose bounding boxes overlap and
        rejects each pair again at every step. The links get a group bit of their own
        that their masks leave out: PyBullet pairs two objects when either one's group
        is in the other's mask, so no two links pair, and each still pairs with every
        other body, whose masks hold all bits.
        """
        c = self.client
        for link in range(pb.getNumJoints(self.body, physicsClientId=c)):
            pb.setCollisionFilterGroupMask(
                self.body, link, _ROBOT_FILTER, _ALL_FILTERS & ~_ROBOT_FILTER,
                physicsClientId=c,
            )

    def _make_sensor(self) -> WristSensor:
        """The wrist sensor, with the hand's mass and centre of mass from the URDF."""
        c = self.client
        hand = self.config.sensor_joint
        links = [hand] + list(self.config.finger_joints)
        masses_of: list[float] = []
        centres = []
        for link in links:
            info = pb.getDynamicsInfo(self.body, link, physicsClientId=c)
            joint = pb.getJointInfo(self.body, link, physicsClientId=c)
            offset = np.zeros(3) if link == hand else np.asarray(joint[14])
            masses_of.append(info[0])
            centres.append(offset + np.asarray(info[3]))
        masses = np.asarray(masses_of)
        com = (masses[:, None] * np.asarray(centres)).sum(axis=0) / masses.sum()
        com[1] = 0.0  # symmetric fingers
        link_com = np.asarray(pb.getDynamicsInfo(self.body, hand, physicsClientId=c)[3])
        return WristSensor(
            hand_mass=float(masses.sum()), hand_com=com, link_com=link_com,
            cutoff_frequency=self.config.sensor_cutoff_frequency,
            time_step=self.config.time_step,
        )

    @property
    def time(self) -> float:
        """Simulated time since the last reset [s]."""
        return self._time_steps * self.config.time_step

    def reset(self, *, joints: np.ndarray, width: float) -> None:
        """Put the arm at rest at ``joints`` (7,), the gripper open at ``width``.

        The setpoint becomes the pose there; the gripper rule forgets its history.
        """
        joints = np.asarray(joints, dtype=np.float64)
        if joints.shape != (self._arm_count,):
            raise ValueError(f"joints must have shape ({self._arm_count},), got {joints.shape}")
        for index, angle in zip(self._arm, joints, strict=True):
            pb.resetJointState(self.body, index, float(angle), 0.0, physicsClientId=self.client)
        pb.setJointMotorControlArray(
            self.body, self._arm, pb.VELOCITY_CONTROL, forces=[0.0] * self._arm_count,
            physicsClientId=self.client,
        )
        self.gripper.reset(width=width)
        self.gripper_rule.reset()
        self.controller.posture = joints.copy()
        self.controller.set_gravity_only(False)
        self.injected = None
        self._time_steps = 0
        self._read_state()
        # Joint reactions are those of the last step before the reset until the next.
        self._stepped = False
        position, rotation = self.controller.forward(self._q)
        self.sensor.reset(rotation=rotation)
        self.interpolator.reset(position=position, rotation=rotation)
        self._sample[:] = 0.0
        self._sample[ORIENTATION] = HEMISPHERE
        self._form_sample(position=position, rotation=rotation)

    # ------------------------------------------------------------- protocol
    @property
    def layout(self) -> StateLayout:
        """The layout of its samples: the base layout, or the camera's."""
        return BASE_LAYOUT if self.camera is None else self.camera.layout

    def measure(self) -> np.ndarray:
        """Return the state at the end of the last 50 Hz period, shape (15,), followed
        by the camera's latest feature when there is a camera."""
        if self.camera is None:
            return self._sample.copy()
        return np.concatenate((self._sample, self.camera.feature))

    def command(self, target: np.ndarray) -> None:
        """Set the pose goal and the gripper from a 15-D target; its wrench is ignored.

        Raises:
            ValueError: the target is not a finite (15,) sample with a unit quaternion.
        """
        target = check_states(target, name="target")
        if target.ndim != 1:
            raise ValueError(f"target must have shape ({STATE_DIM},), got {target.shape}")
        self.interpolator.set_goal(
            position=target[POSITION], rotation=quaternion_to_rotation(target[ORIENTATION])
        )
        self.gripper.apply(self.gripper_rule.update(target))

    def hold(self) -> None:
        """Stop at the measured pose; the gripper keeps its command."""
        self.interpolator.reset(
            position=self._sample[POSITION],
            rotation=quaternion_to_rotation(self._sample[ORIENTATION]),
        )

    # ------------------------------------------------------------- stepping
    def run_tick(self) -> None:
        """Advance one 50 Hz period: the physics steps under impedance control.

        Raises:
            SimulationError: NaN states or a joint faster than the runaway speed.
        """
        position_d, rotation_d, steps, velocity, acceleration = self.interpolator.advance()
        controller = self.controller
        body, client, arm, read = self.body, self.client, self._arm, self._read_fast
        get_states, set_motors = pb.getJointStates, pb.setJointMotorControlArray
        simulate, torque_mode = pb.stepSimulation, pb.TORQUE_CONTROL
        exact, step_torque = self.exact_control, controller.step_torque
        injected = self.injected
        if not exact:
            controller.begin_tick(
                self._q, self._v, position_d=position_d, rotation_d=rotation_d,
                steps=steps, velocity_d=velocity, acceleration_d=acceleration,
            )
        # The first step sees the state read at the end of the last tick.
        qv = np.concatenate([self._q[:7], self._v[:7]])
        raws = [self._reaction if self._stepped else tuple(self.sensor.filtered)]
        self._stepped = True
        for k in range(self.config.steps_per_tick):
            if k:
                states = get_states(body, read, physicsClientId=client)
                raws.append(states[7][2])
                arm_states = states[:7]
                qv = np.array([*map(_position, arm_states), *map(_velocity, arm_states)])
            if exact:
                tau = self._exact_step(
                    qv, position_d, rotation_d, steps[k], velocity, acceleration
                )
            else:
                tau = step_torque(k, qv)
            set_motors(body, arm, torque_mode, forces=tau, physicsClientId=client)
            if injected is not None:
                injected.before_step()
            simulate(physicsClientId=client)
        self.sensor.update(raws)
        self._time_steps += self.config.steps_per_tick
        self._read_state()
        self._check()
        position, rotation = controller.forward(self._q)
        self._form_sample(position=position, rotation=rotation)
        if injected is not None:
            injected.alter_sample(self._sample, self.time)

    def _exact_step(
        self,
        qv: np.ndarray,
        position_d: np.ndarray,
        rotation_d: np.ndarray,
        step: np.ndarray,
        velocity: np.ndarray,
        acceleration: np.ndarray,
    ) -> list[float]:
        """The full control law at one physics step (for checks and benchmarks)."""
        q = np.concatenate([qv[:7], self._q[7:]])
        v = np.concatenate([qv[7:], self._v[7:]])
        return self.controller.exact_torque(
            q, v, position_d=position_d + step[:3],
            rotation_d=pin.exp3(step[3:]) @ rotation_d, velocity_d=velocity,
            acceleration_d=acceleration,
        ).tolist()

    def _read_state(self) -> None:
        states = pb.getJointStates(self.body, self._read, physicsClientId=self.client)
        q, v, reactions, torques = zip(*states, strict=True)
        # The next tick's first step sees this same state.
        self._reaction = reactions[9]
        self._q = np.array(q[:9])
        self._v = np.array(v[:9])
        self._finger_force = min(abs(torques[7]), abs(torques[8]))
        self._state_sum = sum(q) + sum(v)
        self._fastest = max(map(abs, v[: self._arm_count]))

    def _check(self) -> None:
        # A NaN or infinite joint state makes the sum of all of them non-finite.
        if not math.isfinite(self._state_sum):
            raise SimulationError(f"the simulation blew up at t = {self.time:.3f} s: NaN state")
        fastest = self._fastest
        if fastest > self.config.runaway_joint_speed:
            joint = int(np.argmax(np.abs(self._v[: self._arm_count])))
            raise SimulationError(
                f"the simulation blew up at t = {self.time:.3f} s: joint {joint} runs at "
                f"{fastest:.1f} rad/s (limit {self.config.runaway_joint_speed} rad/s)"
            )

    def _form_sample(self, *, position: np.ndarray, rotation: np.ndarray) -> None:
        sample = self._sample
        quaternion = rotation_to_quaternion(rotation)
        # On the hemisphere of the previous sample (q and -q are the same rotation).
        if quaternion.dot(sample[ORIENTATION]) < 0.0:
            np.negative(quaternion, out=quaternion)
        sample[POSITION] = position
        sample[ORIENTATION] = quaternion
        sample[WRENCH] = self.sensor.external_wrench(rotation)
        width = self._q[7] + self._q[8]
        sample[GRIPPER_WIDTH] = width
        sample[GRASP_STATUS] = self.gripper.update_status(
            width=width, width_rate=self._v[7] + self._v[8], finger_force=self._finger_force
        )

    # ----------------------------------------------------------- inspection
    @property
    def joint_positions(self) -> np.ndarray:
        """Arm joint angles at the end of the last period, shape (7,)."""
        return self._q[:7].copy()

    @property
    def joint_velocities(self) -> np.ndarray:
        """Arm joint speeds at the end of the last period, shape (7,)."""
        return self._v[:7].copy()

    @property
    def setpoint(self) -> tuple[np.ndarray, np.ndarray]:
        """The controller's current setpoint: position (3,) and rotation (3, 3)."""
        return self.interpolator.position.copy(), self.interpolator.rotation.copy()
