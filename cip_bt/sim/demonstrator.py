"""The scripted kinesthetic demonstrator and the robot repetition.

:func:`demonstrate` stands in for a person guiding the robot: it looks at the scene's
ground truth and the robot's current state, plans what is left to do, and drives the
robot through the impedance controller, tick by tick, while the measured states are
recorded. It works from any state: from home, from where an anomaly stopped the robot
mid-grasp, or while the held block presses onto an occupied target.

The plan is phase-aware. If the object is not held: open the gripper if needed, rise
clear of the table, move above the object, descend and close. Once held: lift,
carry it above its goal (turning the hand when the goal's yaw needs it), lower it,
open, retreat and return home. If the object already lies at its goal, only the
retreat is left. If the object is not there yet (still on its way), the person backs
off: opens the gripper and takes the hand back up to where it hovered before it came
down, and waits there; the task goes on from that state when the object has come. A
seed varies speed, pauses and via points by a few millimetres, as a person's
demonstrations vary; a :class:`~cip_bt.sim.manner.Manner` gives one person's habits
(speed, pauses, approach, grasp, when the object is turned, the place path, tremor), and
the default manner is the demonstrator's own.

:func:`replay` is the robot repetition: it commands a recorded series row by row.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pybullet as pb

from cip_bt.sim.manner import Manner, Style
from cip_bt.sim.panda import rotation_to_quaternion
from cip_bt.sim.recorder import Recorder
from cip_bt.sim.scenes import Task, object_pose
from cip_bt.sim.world import HOME_ROTATION, World
from cip_bt.state import (
    GRASP_STATUS,
    GRIPPER_WIDTH,
    HOLDING,
    MOVING,
    NO_OBJECT,
    ORIENTATION,
    POSITION,
    STATE_DIM,
    check_states,
    quat_align,
    quat_to_matrix,
)

_FINGERTIP_CLEARANCE = 0.012
"""The TCP stays this high above the surface an object rests on [m]."""
_LIFT_HEIGHT = 0.06
_CARRY_CLEARANCE = 0.08
_PLACE_CLEARANCE = 0.002
_FINAL_HEIGHT = 0.02
_SPEED = 0.2
_VERTICAL_SPEED = 0.12
_FINAL_SPEED = 0.03
_GRIPPER_TIMEOUT = 2.5
_SETTLED_TICKS = 3


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _yaw_of(rotation: np.ndarray) -> float:
    return math.atan2(rotation[1, 0], rotation[0, 0])


def _wrap(angle: float, *, period: float, low: float) -> float:
    """``angle`` moved by whole periods into [low, low + period)."""
    return (angle - low) % period + low


def _min_jerk(s: np.ndarray) -> np.ndarray:
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


class _Executor:
    """Drives the robot along planned segments and records the measured states."""

    def __init__(self, world: World, style: Style) -> None:
        self.world = world
        self.robot = world.robot
        self.style = style
        self.recorder = Recorder(world)
        self.targets: list[np.ndarray] = []
        sample = self.robot.measure()
        self.position = sample[POSITION].copy()
        self.rotation = quat_to_matrix(sample[ORIENTATION])
        self.quaternion = sample[ORIENTATION].copy()
        self.closed = self.robot.gripper.command.close
        self.width = self.robot.gripper.command.width
        self.tremor = style.tremor()

    def _target(self, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        target = np.zeros(STATE_DIM)
        target[POSITION] = position
        quaternion = rotation_to_quaternion(rotation)
        self.quaternion = quat_align(quaternion, self.quaternion)
        target[ORIENTATION] = self.quaternion
        target[GRIPPER_WIDTH] = self.width
        target[GRASP_STATUS] = HOLDING if self.closed else NO_OBJECT
        return target

    def tick(self, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """Command one pose (with the current gripper command), step, return the sample."""
        if self.tremor is not None:
            position = position + self.tremor.sample()
        target = self._target(position, rotation)
        self.targets.append(target)
        self.robot.command(target)
        return self.recorder.step()

    def move(self, position: np.ndarray, rotation: np.ndarray, *, speed: float) -> None:
        """Move to a pose along a straight line with a minimum-jerk profile."""
        start_p, start_r = self.position, self.rotation
        turn = pin.log3(rotation @ start_r.T)
        angle = float(np.linalg.norm(turn))
        distance = float(np.linalg.norm(position - start_p))
        duration = self.style.duration(distance=distance, speed=speed, angle=angle)
        ticks = max(1, int(round(duration / self.world.period)))
        profile = _min_jerk(np.arange(1, ticks + 1) / ticks)
        for s in profile:
            p = start_p + s * (position - start_p)
            r = pin.exp3(s * turn) @ start_r
            self.tick(p, r)
        self.position = np.array(position, dtype=np.float64)
        self.rotation = pin.exp3(turn) @ start_r

    def wait(self, duration: float) -> None:
        """Keep the pose for ``duration`` seconds."""
        for _ in range(int(round(duration / self.world.period))):
            self.tick(self.position, self.rotation)

    def gripper(self, *, close: bool, width: float) -> float:
        """Close or open and wait until the fingers settle; return the measured status."""
        self.closed = close
        self.width = width
        status = MOVING
        settled = 0
        limit = int(round(_GRIPPER_TIMEOUT / self.world.period))
        for _ in range(limit):
            status = float(self.tick(self.position, self.rotation)[GRASP_STATUS])
            settled = settled + 1 if status != MOVING else 0
            if settled >= _SETTLED_TICKS:
                break
        return status

    def settle_gripper(self) -> None:
        """If the fingers are still moving, hold still until they stop."""
        if self.robot.measure()[GRASP_STATUS] != MOVING:
            return
        self.gripper(close=self.closed, width=self.width)


def is_held(world: World, task: Task) -> bool:
    """Does the robot hold the task's object: closed, pressing, both fingers on it?"""
    robot = world.robot
    if not robot.gripper.command.close or robot.measure()[GRASP_STATUS] != HOLDING:
        return False
    for finger in world.config.finger_joints:
        contacts = pb.getContactPoints(
            bodyA=robot.body, bodyB=task.object_id, linkIndexA=finger,
            physicsClientId=world.client,
        )
        if not contacts:
            return False
    return True


def _object_top_bottom(world: World, task: Task) -> tuple[np.ndarray, float, float]:
    pose = object_pose(world.client, task.object_id)
    half = 0.5 * task.size[2]
    return pose.position, pose.position[2] + half, pose.position[2] - half


def _lower(run: _Executor, target: np.ndarray, rotation: np.ndarray) -> None:
    """Come down to ``target``: briskly to just above it, then slowly, like a person."""
    run.move(target + [0.0, 0.0, _FINAL_HEIGHT], rotation, speed=_VERTICAL_SPEED)
    run.move(target, rotation, speed=_FINAL_SPEED)


def _grasp(run: _Executor, world: World, task: Task) -> None:
    """From a state without the object in hand: open, approach, descend, close."""
    style = run.style
    manner = style.manner
    max_width = world.config.gripper.max_width
    if run.closed or run.robot.measure()[GRIPPER_WIDTH] < max_width - 0.005:
        run.gripper(close=False, width=max_width)
        run.wait(style.pause())
    centre, top, bottom = _object_top_bottom(world, task)
    pose = object_pose(world.client, task.object_id)
    grasp_z = max(top - manner.grasp_depth, bottom + _FINGERTIP_CLEARANCE)
    approach_z = grasp_z + manner.approach_height
    # The hand keeps its usual yaw, squared to the object's nearest edge.
    yaw = _wrap(pose.yaw, period=math.pi / 2, low=-math.pi / 4)
    rotation = _rot_z(yaw) @ HOME_ROTATION
    if run.position[2] < approach_z - 0.01:
        run.move(np.array([run.position[0], run.position[1], approach_z]), run.rotation,
                 speed=_VERTICAL_SPEED)
    grasp = np.array([centre[0], centre[1], grasp_z]) + style.offset(0.0015) * [1, 1, 0]
    if manner.grasp_along:
        grasp = grasp + _along_pads(task, pose.yaw, yaw) * manner.grasp_along
    above = np.array([0.0, 0.0, manner.approach_height])
    if manner.approach_offset:
        azimuth = style.approach_direction()
        above[:2] = manner.approach_offset * np.array([math.cos(azimuth), math.sin(azimuth)])
    run.move(grasp + above + style.via(0.004), rotation, speed=_SPEED)
    _lower(run, grasp, rotation)
    run.wait(style.pause())
    run.gripper(close=True, width=max_width)
    run.wait(style.pause())


def _along_pads(task: Task, object_yaw: float, hand_yaw: float) -> np.ndarray:
    """Half the object's extent along the finger pads (the hand's x axis), as a vector."""
    pads = np.array([math.cos(hand_yaw), math.sin(hand_yaw), 0.0])
    d = object_yaw - hand_yaw
    extent = abs(math.cos(d)) * task.size[0] + abs(math.sin(d)) * task.size[1]
    return 0.5 * extent * pads


def _place(run: _Executor, world: World, task: Task) -> None:
    """From a state with the object in hand: lift, carry, turn, lower, release, home.

    The manner says when the hand turns (while lifting, while carrying, or above the
    goal just before lowering) and whether the carry goes by way of another target.
    """
    style = run.style
    turn_at = style.manner.turn
    centre, _, _ = _object_top_bottom(world, task)
    pose = object_pose(world.client, task.object_id)
    measured = run.robot.measure()
    tcp = measured[POSITION]
    hand_yaw = _yaw_of(quat_to_matrix(measured[ORIENTATION]))
    # Where the object sits in the hand, in the hand's yaw frame.
    offset = _rot_z(-hand_yaw) @ (centre - tcp)
    turn = 0.0
    if task.goal_yaw is not None:
        # One turning direction for every demonstration, whichever way the jitter went.
        turn = _wrap(task.goal_yaw - pose.yaw, period=math.pi, low=-0.75 * math.pi)
    rotation = _rot_z(turn) @ run.rotation
    carried = _rot_z(hand_yaw + turn) @ offset
    place = np.array([
        task.goal[0] - carried[0],
        task.goal[1] - carried[1],
        task.goal[2] + 0.5 * task.size[2] - carried[2] + _PLACE_CLEARANCE,
    ])
    place = place + style.offset(0.002) * [1, 1, 0]
    carry_z = max(run.position[2] + _LIFT_HEIGHT, place[2] + _CARRY_CLEARANCE)
    run.move(np.array([run.position[0], run.position[1], carry_z]),
             rotation if turn_at == "lift" else run.rotation, speed=_VERTICAL_SPEED)
    carry_rotation = run.rotation if turn_at == "place" else rotation
    if style.manner.path == "via-other" and task.others:
        other = np.asarray(task.others[0], dtype=np.float64)[:2] - carried[:2]
        run.move(np.array([other[0], other[1], carry_z]) + style.via(0.004), carry_rotation,
                 speed=_SPEED)
    run.move(np.array([place[0], place[1], carry_z]) + style.via(0.004), carry_rotation,
             speed=_SPEED)
    if turn_at == "place":
        run.move(run.position, rotation, speed=_SPEED)
    run.wait(style.pause())
    # A person sees where the object is: make up for the load's sag under the spring.
    place = place + (run.position - run.robot.measure()[POSITION])
    _lower(run, place, rotation)
    run.wait(style.settle())
    run.gripper(close=False, width=world.config.gripper.max_width)
    run.wait(style.pause())
    _retreat(run, world)


def _back_off(run: _Executor, world: World, to: np.ndarray | None) -> None:
    """The object is not there yet: open, take the hand up to pose ``to`` (straight up
    by the approach height if None), and wait there until the hand is at rest."""
    style = run.style
    max_width = world.config.gripper.max_width
    if run.closed or run.robot.measure()[GRIPPER_WIDTH] < max_width - 0.005:
        run.gripper(close=False, width=max_width)
        run.wait(style.pause())
    if to is None:
        position, rotation = run.position + [0.0, 0.0, style.manner.approach_height], run.rotation
    else:
        position, rotation = np.array(to[POSITION]), quat_to_matrix(to[ORIENTATION])
    run.move(position, rotation, speed=_VERTICAL_SPEED)
    run.wait(style.settle())


def _retreat(run: _Executor, world: World) -> None:
    """The task is done: open if needed, rise clear of the object, return home."""
    max_width = world.config.gripper.max_width
    if run.closed:
        run.gripper(close=False, width=max_width)
        run.wait(run.style.pause())
    height = run.style.manner.approach_height
    rise = min(height, max(0.0, world.scene_object().home_position[2] - run.position[2]))
    if rise > 0.01:
        run.move(run.position + [0.0, 0.0, rise], run.rotation, speed=_VERTICAL_SPEED)
    home = world.scene_object().home_position + run.style.via(0.005)
    run.move(home, HOME_ROTATION, speed=_SPEED)


def demonstrate(
    world: World, *, seed: int, back_to: np.ndarray | None = None, manner: Manner | None = None
) -> np.ndarray:
    """Demonstrate the rest of the task from the robot's current state.

    Args:
        world: the world, in the state to continue from.
        seed: varies speed, pauses and via points as a person's demonstrations vary.
        back_to: where to back off to when the object is not there yet: a state
            (15,) whose pose the hand returns to (the person saw it hover there); None
            backs straight up by the approach height.
        manner: the demonstrating person's habits; the demonstrator's own by default.

    Returns:
        The measured 50 Hz state series, shape (N, 15), one sample after each tick.
    """
    measured, _ = demonstrate_with_plan(world, seed=seed, back_to=back_to, manner=manner)
    return measured


def demonstrate_with_plan(
    world: World,
    *,
    seed: int,
    back_to: np.ndarray | None = None,
    manner: Manner | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Like :func:`demonstrate`, and also return the targets that were commanded.

    Returns:
        ``(measured, targets)``, both (N, 15): row k of ``targets`` was commanded
        before tick k, row k of ``measured`` was measured after it.
    """
    style = Style.draw(int(seed), manner)
    world.robot.hold()
    world.robot.gripper_rule.reset()
    run = _Executor(world, style)
    task = world.task()
    run.settle_gripper()
    if not is_held(world, task) and task.arriving:
        _back_off(run, world, back_to)
    elif not is_held(world, task) and world.success():
        _retreat(run, world)
    else:
        if not is_held(world, task):
            _grasp(run, world, task)
        if is_held(world, task):
            _place(run, world, task)
    targets = np.array(run.targets) if run.targets else np.zeros((0, STATE_DIM))
    return run.recorder.series(), targets


def replay(world: World, targets: np.ndarray) -> np.ndarray:
    """Command each target row in turn, one per tick, and return the measured series.

    Args:
        world: the world to run.
        targets: (N, D) targets of the robot's layout, e.g. a recorded demonstration
            (of a robot with a camera, only the first 15 dimensions are commanded).

    Returns:
        The measured series, shape (N, D).
    """
    layout = world.robot.layout
    targets = check_states(targets, name="targets", layout=layout)
    if targets.ndim != 2:
        raise ValueError(f"targets must have shape (N, {layout.dim}), got {targets.shape}")
    world.robot.gripper_rule.reset()
    recorder = Recorder(world, max_samples=len(targets))
    for row in targets[:, :STATE_DIM]:
        world.robot.command(row)
        recorder.step()
    return recorder.series()
