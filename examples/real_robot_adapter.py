"""A ``Robot`` adapter for a real arm, run here against the simulation.

``ArmAdapter`` is the class you write for your arm (see docs/real-robot.md): it turns
what the arm's driver offers into cip_bt's ``measure()`` / ``command()`` / ``hold()``.
It forms the 15-D sample itself: the TCP pose with its quaternion made scalar-first and
kept on one hemisphere, the raw wrist wrench with the tool's weight and the sensor's
offset removed and turned into the world frame, the finger distance and the grasp
status. ``SimulatedDriver`` plays the driver: it is the only code here that touches the
simulator, and it offers only what a real driver does (joint states, the TCP pose, the
raw sensor reading, the tool's load, the gripper's width and grasp flag; a Cartesian
target and gripper moves). Swap it for your driver and the adapter stays as it is.

The host loop ticks the shipped box-sorting task once per 50 Hz period; the simulation
advances one period between ticks where a real robot's clock would. Every tick the
adapter's sample is compared with the simulation's own measurement:

    PYTHONPATH=. .venv/bin/python examples/real_robot_adapter.py --condition small-heavy
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np
import pybullet as pb
from py_trees.common import Status

from cip_bt.data import shipped_tree
from cip_bt.graph import TaskGraph
from cip_bt.robot import GripperCommand, GripperRule
from cip_bt.sim import make_world
from cip_bt.sim.panda import rotation_to_quaternion
from cip_bt.state import (
    CONTROL_RATE_HZ,
    GRASP_STATUS,
    GRIPPER_WIDTH,
    HOLDING,
    MOVING,
    NO_OBJECT,
    ORIENTATION,
    POSITION,
    STATE_DIM,
    WRENCH,
    check_states,
    quat_align,
    quat_from_xyzw,
    quat_to_matrix,
    quat_to_xyzw,
)
from cip_bt.task_tree import TaskTree

GRAVITY = np.array([0.0, 0.0, -9.81])
"""Gravity in the robot's base frame [m/s^2] (z up)."""


@dataclass(frozen=True)
class ToolLoad:
    """The tool hanging on the sensor: mass [kg] and centre of mass [m], sensor frame."""

    mass: float
    com: np.ndarray


@dataclass(frozen=True)
class GripperState:
    """What a parallel gripper reports: opening width [m] and its object-grasped flag."""

    width: float
    is_grasped: bool


class SimulatedDriver:
    """The low-level calls a real arm's driver offers, played by the simulation.

    Frames: positions in the robot's base frame [m], quaternions scalar-last
    (x, y, z, w) as ROS messages carry them; the wrench in the sensor frame, at the
    sensor's origin, as the load on the sensor (the tool's weight included).
    """

    def __init__(self, world) -> None:
        self._world = world
        self._robot = world.robot
        config = world.robot.config
        self._joints = list(config.arm_joints) + list(config.finger_joints)

    def time(self) -> float:
        """Timestamp of the latest robot state [s]."""
        return self._robot.time

    def joint_states(self) -> tuple[np.ndarray, np.ndarray]:
        """Arm joint positions [rad] and velocities [rad/s], (7,) each."""
        states = pb.getJointStates(self._robot.body, self._joints[:7], physicsClientId=self._client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (3,) and orientation (x, y, z, w) in the base frame (forward
        kinematics of the measured joints, as the arm's controller reports it)."""
        states = pb.getJointStates(self._robot.body, self._joints, physicsClientId=self._client)
        position, rotation = self._robot.controller.forward(np.array([s[0] for s in states]))
        w, x, y, z = rotation_to_quaternion(rotation)
        return position, np.array([x, y, z, w])

    def raw_wrench(self) -> np.ndarray:
        """The sensor's filtered reading (fx, fy, fz, tx, ty, tz): the load on the sensor
        in its own frame, torques about its origin; nothing compensated."""
        sensor = self._robot.sensor
        # The simulation keeps the joint reaction on the hand (torque about the hand
        # link's centre of mass); the sensor reads the opposite load at its origin.
        support, moment = sensor.filtered[:3], sensor.filtered[3:]
        return -np.concatenate([support, moment + np.cross(sensor.link_com, support)])

    def tool_load(self) -> ToolLoad:
        """The tool's mass and centre of mass, as configured for the arm (the hand's)."""
        sensor = self._robot.sensor
        return ToolLoad(mass=sensor.hand_mass, com=sensor.hand_com.copy())

    def gripper_state(self) -> GripperState:
        """The fingers' opening width and whether they hold an object."""
        states = pb.getJointStates(self._robot.body, self._joints[7:], physicsClientId=self._client)
        width = states[0][0] + states[1][0]
        return GripperState(width=width, is_grasped=self._robot.gripper.status == HOLDING)

    def set_cartesian_target(self, position: np.ndarray, quaternion: np.ndarray) -> None:
        """The impedance controller's new target pose (quaternion x, y, z, w)."""
        rotation = quat_to_matrix(quat_from_xyzw(quaternion))
        self._robot.interpolator.set_goal(position=np.asarray(position), rotation=rotation)

    def gripper_move(self, width: float) -> None:
        """Open (or close) the fingers to ``width`` [m]."""
        self._robot.gripper.apply(GripperCommand(close=False, width=width))

    def gripper_grasp(self) -> None:
        """Close the fingers with the grasp force until they stop on an object."""
        self._robot.gripper.apply(GripperCommand(close=True, width=0.0))

    @property
    def _client(self) -> int:
        return self._world.client


class ArmAdapter:
    """cip_bt's ``Robot`` protocol over an arm driver (``SimulatedDriver`` or yours).

    Args:
        driver: the arm's driver.
        moving_speed: a finger width rate above this [m/s] reads as the gripper moving.
        width_deadband: open-width commands changing the width less than this [m] are
            not sent (the learned g wavers by fractions of a millimetre).
    """

    def __init__(self, driver, *, moving_speed: float = 0.004, width_deadband: float = 0.002):
        self.driver = driver
        self.moving_speed = moving_speed
        self.width_deadband = width_deadband
        self.rule = GripperRule()
        self.tool = driver.tool_load()
        self.offset = np.zeros(6)
        self._sent: GripperCommand | None = None
        self._sample: np.ndarray | None = None
        self._stamp: float | None = None
        self._width: float | None = None
        self._still = 2

    def tare(self) -> None:
        """Zero the sensor's offset: call with the arm at rest and nothing in the hand."""
        _, velocities = self.driver.joint_states()
        if np.max(np.abs(velocities)) > 0.01:
            raise RuntimeError("tare needs the arm at rest")
        _, quaternion = self.driver.tcp_pose()
        rotation = quat_to_matrix(quat_from_xyzw(quaternion))
        self.offset = self.driver.raw_wrench() - self._tool_reading(rotation)

    def measure(self) -> np.ndarray:
        """The 15-D sample of the latest robot state (formed once per state)."""
        stamp = self.driver.time()
        if self._sample is None or stamp != self._stamp:
            self._sample = self._form(stamp)
            self._stamp = stamp
        return self._sample.copy()

    def command(self, target: np.ndarray) -> None:
        """The target's pose to the impedance controller, its (g, h) to the gripper."""
        target = check_states(target, name="target")
        if target.shape != (STATE_DIM,):
            raise ValueError(f"target must have shape ({STATE_DIM},), got {target.shape}")
        self.driver.set_cartesian_target(target[POSITION], quat_to_xyzw(target[ORIENTATION]))
        self._gripper(self.rule.update(target))

    def hold(self) -> None:
        """Stop where the arm is: the target becomes the measured pose; the gripper stays."""
        sample = self.measure()
        self.driver.set_cartesian_target(sample[POSITION], quat_to_xyzw(sample[ORIENTATION]))

    def _form(self, stamp: float) -> np.ndarray:
        position, quaternion = self.driver.tcp_pose()
        orientation = quat_from_xyzw(quaternion)
        # q and -q are one rotation: keep every sample on its predecessor's hemisphere.
        reference = self._sample[ORIENTATION] if self._sample is not None else [0, 1, 0, 0]
        orientation = quat_align(orientation, np.asarray(reference, dtype=np.float64))
        rotation = quat_to_matrix(orientation)
        sample = np.empty(STATE_DIM)
        sample[POSITION] = position
        sample[ORIENTATION] = orientation
        sample[WRENCH] = self._external_wrench(rotation)
        gripper = self.driver.gripper_state()
        sample[GRIPPER_WIDTH] = gripper.width
        sample[GRASP_STATUS] = self._grasp_status(gripper, stamp)
        return sample

    def _tool_reading(self, rotation: np.ndarray) -> np.ndarray:
        """What the sensor reads (sensor frame) from the tool's weight alone."""
        weight = rotation.T @ (self.tool.mass * GRAVITY)
        return np.concatenate([weight, np.cross(self.tool.com, weight)])

    def _external_wrench(self, rotation: np.ndarray) -> np.ndarray:
        """Gravity compensation: the wrench the world exerts on the tool, base frame."""
        load = self.driver.raw_wrench() - self.offset
        # The sensor carries the tool's weight and the external wrench; subtract the
        # weight's share (force and its moment about the sensor origin) in the base frame.
        weight = self.tool.mass * GRAVITY
        force = rotation @ load[:3] - weight
        torque = rotation @ load[3:] - np.cross(rotation @ self.tool.com, weight)
        return np.concatenate([force, torque])

    def _grasp_status(self, gripper: GripperState, stamp: float) -> float:
        """h: HOLDING on the grasp flag, MOVING while the fingers move, else NO_OBJECT."""
        if self._width is not None and self._stamp is not None and stamp > self._stamp:
            rate = (gripper.width - self._width) / (stamp - self._stamp)
            self._still = 0 if abs(rate) > self.moving_speed else min(self._still + 1, 2)
        self._width = gripper.width
        if gripper.is_grasped:
            return HOLDING
        return MOVING if self._still < 2 else NO_OBJECT

    def _gripper(self, wanted: GripperCommand) -> None:
        sent = self._sent
        if sent is not None and sent.close == wanted.close:
            if wanted.close or abs(wanted.width - sent.width) < self.width_deadband:
                return
        if wanted.close:
            self.driver.gripper_grasp()
        else:
            self.driver.gripper_move(wanted.width)
        self._sent = wanted
        self._still = 0  # a new gripper command: the fingers start to move


@dataclass(frozen=True)
class Outcome:
    """One execution through the adapter, and how far its samples were from the
    simulation's own: the largest pose, wrench and g differences, and the share of
    ticks where h agreed."""

    status: Status
    success: bool
    path: list[str]
    ticks: int
    pose_error: float
    wrench_error: float
    width_error: float
    grasp_agreement: float


def run(graph: TaskGraph, scene: str, condition: str, *, seed: int = 0) -> Outcome:
    """Execute ``graph`` on ``condition`` with the adapter as the robot."""
    with make_world(scene, condition=condition, seed=seed) as world:
        robot = ArmAdapter(SimulatedDriver(world))
        robot.tare()
        _check(robot)
        task = TaskTree(graph, robot)
        errors, agree, ticks = np.zeros(3), 0, 0
        while ticks < 120 * CONTROL_RATE_HZ:
            task.tick_once()
            ticks += 1
            if task.status != Status.RUNNING:
                break
            world.step()  # a real robot: wait for the next 20 ms period
            mine, truth = robot.measure(), world.robot.measure()
            errors = np.maximum(errors, _differences(mine, truth))
            agree += mine[GRASP_STATUS] == truth[GRASP_STATUS]
        robot.hold()
        for _ in range(25):  # let released objects come to rest before judging
            world.step()
        return Outcome(
            status=task.status,
            success=world.success(),
            path=[d.chosen for d in task.trace],
            ticks=ticks,
            pose_error=float(errors[0]),
            wrench_error=float(errors[1]),
            width_error=float(errors[2]),
            grasp_agreement=agree / max(ticks - 1, 1),
        )


def _differences(mine: np.ndarray, truth: np.ndarray) -> np.ndarray:
    return np.array(
        [
            np.max(np.abs(mine[:7] - truth[:7])),
            np.max(np.abs(mine[WRENCH] - truth[WRENCH])),
            abs(mine[GRIPPER_WIDTH] - truth[GRIPPER_WIDTH]),
        ]
    )


def _check(robot: ArmAdapter) -> None:
    """Run cip_bt's adapter checker when this cip_bt has it."""
    try:
        from cip_bt.testing import check_robot
    except ImportError:
        print("cip_bt.testing.check_robot is not in this cip_bt; skipping the check")
        return
    check_robot(robot)
    print("check_robot: the adapter passes")


def main(argv: list[str] | None = None) -> int:
    """Run the shipped box-sorting task through the adapter; 0 if the goal was reached."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--condition", default="small-heavy", help="a box-sorting condition")
    parser.add_argument("--seed", type=int, default=0, help="seed of the placement")
    args = parser.parse_args(argv)
    graph = TaskGraph.load(shipped_tree("box-sorting"))
    outcome = run(graph, "box-sorting", args.condition, seed=args.seed)
    route = " -> ".join(outcome.path) or "no decision"
    print(
        f"{args.condition}: task {outcome.status.name.lower()} via {route} after "
        f"{outcome.ticks / CONTROL_RATE_HZ:.1f} s; "
        f"goal {'reached' if outcome.success else 'not reached'}"
    )
    print(
        f"adapter vs simulation: pose {outcome.pose_error:.1e}, wrench "
        f"{outcome.wrench_error:.1e} N/Nm, g {outcome.width_error:.1e} m; h agreed in "
        f"{100 * outcome.grasp_agreement:.1f} % of ticks"
    )
    return 0 if outcome.success else 1


if __name__ == "__main__":
    raise SystemExit(main())
