"""What tells a task's conditions apart, and whether a watching user sees it or sees it
touched.

A person who has set out both conditions of a task knows what differs between them: an
object that stands otherwise (the turned block of reorientation) or one that is there
only in one of them (the block on target I of contact-sorting). :func:`differing`
finds those objects the way that person would, by comparing the start of the condition
with the start of the nominal one: an object is different when it is missing from the
nominal start, or lies :data:`VISIBLE_SHIFT` away or :data:`VISIBLE_TURN` turned from
where it lay there (far above the 2 mm and 2 degrees a placement varies by).

Whether the user sees such an object depends on where they stand (:class:`Viewpoint`,
user parameters): the object is in sight when at least :data:`VISIBLE_POINTS` of the
centre and the four corners of its top face can be seen from the user's eye, a line of
sight being blocked by whatever it meets first that is not the object (the arm, the
object it carries). A turned block on an empty table is in sight from the start; a
block on the far target may be hidden behind the arm. Touching is what the user sees
of contact: the robot, or the object it holds, touching a different object.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from cip_bt.sim import World

VISIBLE_SHIFT = 0.01
"""An object this far [m] from where it lay in the nominal start looks moved."""
VISIBLE_TURN = math.radians(15.0)
"""An object turned this far from its yaw in the nominal start looks turned (the block's
yaw tolerance at its goal)."""
VISIBLE_POINTS = 3
"""Of the five points of an object's top face (centre, corners), this many must be in
sight for the user to see the object: more than half of it."""
CORNER_INSET = 0.9
"""The corners are taken this far out along the half extents (not on the very edge, where
a line of sight grazes the object's sides)."""
WORKSPACE = np.array([0.45, 0.0, 0.0])
"""The middle of the table's workspace, at the table top: the point a user's viewpoint is
given from."""


@dataclass(frozen=True)
class Viewpoint:
    """Where a user's eye is while they watch, around :data:`WORKSPACE`.

    Attributes:
        azimuth: the direction from the workspace to the user [rad, from the world x
            axis; the robot's base lies at pi].
        distance: how far [m] from the workspace, horizontally.
        height: how high [m] above the table top.
    """

    azimuth: float
    distance: float
    height: float

    @property
    def eye(self) -> np.ndarray:
        """The eye's position in the world (3,) [m]."""
        offset = [self.distance * math.cos(self.azimuth), self.distance * math.sin(self.azimuth)]
        return WORKSPACE + np.array([*offset, self.height])


def layout(world: World) -> dict[str, tuple[np.ndarray, float]]:
    """Where each movable object lies now: its centre and yaw, by name."""
    from cip_bt.sim.scenes import object_pose

    out = {}
    for name, body in world.scene_object().movables.items():
        pose = object_pose(world.client, body)
        out[name] = (pose.position, pose.yaw)
    return out


def differing(world: World, nominal: str, condition: str, *, seed: int) -> tuple[str, ...]:
    """The objects a person sees differ between the starts of ``nominal`` and
    ``condition`` (placed with ``seed``), by name; the world is left reset to
    ``condition``."""
    from cip_bt.sim.scenes import yaw_difference

    world.reset(nominal, seed)
    before = layout(world)
    world.reset(condition, seed)
    out = []
    for name, (position, yaw) in layout(world).items():
        if name not in before:
            out.append(name)
            continue
        was, was_yaw = before[name]
        moved = float(np.linalg.norm(position - was)) > VISIBLE_SHIFT
        if moved or yaw_difference(yaw, was_yaw) > VISIBLE_TURN:  # a box looks alike at pi
            out.append(name)
    return tuple(out)


def top_points(world: World, body: int) -> np.ndarray:
    """The centre and the four corners of a box's top face (5, 3), inset a little."""
    import pybullet as pb

    client = world.client
    low, high = pb.getAABB(body, physicsClientId=client)
    position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    rotation = np.array(pb.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    shape = pb.getCollisionShapeData(body, -1, physicsClientId=client)
    half = np.array(shape[0][3]) / 2 if shape else (np.array(high) - np.array(low)) / 2
    corners = [(0.0, 0.0)] + [(sx, sy) for sx in (-1, 1) for sy in (-1, 1)]
    local = np.array([[sx * CORNER_INSET * half[0], sy * CORNER_INSET * half[1], half[2]]
                      for sx, sy in corners])
    return np.asarray(position) + local @ rotation.T


def in_sight(world: World, eye: np.ndarray, body: int) -> bool:
    """Can the user at ``eye`` see ``body``? (:data:`VISIBLE_POINTS` of its top points.)"""
    import pybullet as pb

    points = top_points(world, body)
    hits = pb.rayTestBatch(
        [list(eye)] * len(points), points.tolist(), physicsClientId=world.client
    )
    clear = sum(hit[0] in (-1, body) for hit in hits)
    return clear >= VISIBLE_POINTS


def touched(world: World, body: int, held: int) -> bool:
    """Is the robot, or the object ``held`` (when it is not ``body``), touching ``body``?"""
    import pybullet as pb

    client = world.client
    if pb.getContactPoints(bodyA=world.robot.body, bodyB=body, physicsClientId=client):
        return True
    return held != body and bool(
        pb.getContactPoints(bodyA=held, bodyB=body, physicsClientId=client)
    )


def bodies(world: World, names: Sequence[str]) -> list[int]:
    """The current bodies of the objects ``names`` (a reset makes them afresh)."""
    movables = world.scene_object().movables
    return [movables[name] for name in names if name in movables]
