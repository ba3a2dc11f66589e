"""What every scene is made of: the Scene base class, ground truth, poses, boxes, marks.

The robot's base stands at the origin on the table top (z = 0); x points away from
the robot, y to its left. Every scene puts one object to be moved at a start location;
a condition changes that object (size, mass, orientation) or the surroundings. A seed
jitters the start pose by a few millimetres and degrees, as a person setting up the
scene by hand would.

Ground truth (:class:`Task`) tells the scripted demonstrator what a person who knows
the task would do in a condition; the success check looks at the objects' final poses
only.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as pb

from cip_bt.sim.camera import CameraSpec

ALUMINIUM_DENSITY = 2700.0
"""kg/m^3."""

TABLE_FRICTION = 0.6
OBJECT_FRICTION = 0.8

HOME_POSITION = np.array([0.45, 0.0, 0.30])
"""Where every scene's robot waits: the tool centre point above the table."""

_SETTLE_TOLERANCE = 0.01
_TILT_TOLERANCE = math.radians(15.0)


@dataclass(frozen=True)
class Task:
    """What the user knows about the task in the current condition.

    Attributes:
        object_id: PyBullet body of the object to move.
        size: its edge lengths (x, y, z) in its own frame [m].
        goal: where its centre goes: (x, y) and the height of the surface it rests on.
        goal_yaw: the yaw its x edge must have there (modulo pi), or None for any.
        arriving: the object is still on its way to where it is picked up (a person
            sees that it is not there yet).
        others: the scene's other targets, (x, y, surface height) each: places a person
            sees but that are not this condition's goal.
    """

    object_id: int
    size: np.ndarray
    goal: np.ndarray
    goal_yaw: float | None
    arriving: bool = False
    others: tuple[np.ndarray, ...] = ()


@dataclass(frozen=True)
class Pose:
    """An object's pose: centre position (3,) and yaw, tilt [rad]."""

    position: np.ndarray
    yaw: float
    tilt: float


def object_pose(client: int, body: int) -> Pose:
    """Read a body's pose from the simulation."""
    position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    matrix = np.array(pb.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    yaw = math.atan2(matrix[1, 0], matrix[0, 0])
    tilt = math.acos(min(1.0, max(-1.0, matrix[2, 2])))
    return Pose(position=np.array(position), yaw=yaw, tilt=tilt)


def yaw_difference(a: float, b: float, *, period: float = math.pi) -> float:
    """Smallest absolute difference of two yaws, modulo ``period``."""
    d = (a - b) % period
    return min(d, period - d)


def box(
    client: int,
    *,
    size: tuple[float, float, float],
    position: tuple[float, float, float],
    mass: float,
    color: tuple[float, float, float, float],
    collide: bool = True,
    friction: float = OBJECT_FRICTION,
) -> int:
    """A box body: visual always, collision and friction unless ``collide`` is False."""
    half = [0.5 * s for s in size]
    visual = pb.createVisualShape(
        pb.GEOM_BOX, halfExtents=half, rgbaColor=color, physicsClientId=client
    )
    collision = (
        pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=client)
        if collide
        else -1
    )
    # Fixtures (mass 0) are static rigid bodies: as multibodies they would cost the
    # physics a forward-dynamics pass each step and move nothing.
    body = pb.createMultiBody(
        baseMass=mass, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
        basePosition=list(position), useMaximalCoordinates=mass == 0.0,
        physicsClientId=client,
    )
    if collide:
        pb.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=client)
    return body


def mark(client: int, *, center: tuple[float, float], z: float, size: tuple[float, float],
          color: tuple[float, float, float, float]) -> int:
    """A flat visual-only marking on a surface."""
    return box(
        client, size=(size[0], size[1], 0.001), position=(center[0], center[1], z + 0.0005),
        mass=0.0, color=color, collide=False,
    )


def rests_at(pose: Pose, *, size: np.ndarray, goal: np.ndarray, tolerance: float) -> bool:
    """Is an object of ``size`` lying flat on the surface at ``goal`` within ``tolerance``?"""
    if pose.tilt > _TILT_TOLERANCE:
        return False
    if np.hypot(*(pose.position[:2] - goal[:2])) > tolerance:
        return False
    return abs(pose.position[2] - (goal[2] + 0.5 * size[2])) < _SETTLE_TOLERANCE


class Scene(ABC):
    """A scene: its fixtures and objects in one PyBullet client.

    Subclasses set ``name`` and ``conditions`` (the first is the nominal one) and
    implement :meth:`build`, :meth:`place`, :meth:`task` and :meth:`success`; objects
    that move are created with ``_movable`` so that :meth:`renew_objects` can renew
    them at each reset.
    """

    name: str = ""
    conditions: tuple[str, ...] = ()
    home_position: np.ndarray = HOME_POSITION
    moves: bool = False
    """Whether :meth:`advance` moves anything: the world then calls it every tick."""
    camera: CameraSpec | None = None
    """The scene's camera, watching the task's object; None for a scene without one (a
    world can be given the default camera anyway: ``make_world(..., camera=True)``)."""

    def __init__(self) -> None:
        self.client = -1
        self._movables: dict[str, dict[str, Any]] = {}

    def check_condition(self, condition: str | None) -> str:
        """Return ``condition`` (the nominal one for None) if valid, else raise ValueError."""
        if condition is None:
            return self.conditions[0]
        if condition not in self.conditions:
            raise ValueError(
                f"unknown condition {condition!r} for scene {self.name!r}; "
                f"valid conditions: {', '.join(self.conditions)}"
            )
        return condition

    def build(self, client: int, condition: str) -> None:
        """Create the fixtures and objects for ``condition`` in ``client``.

        Subclasses start with ``super().build(client, condition)``.
        """
        self.client = client
        self._movables = {}

    @abstractmethod
    def place(self, condition: str, rng: np.random.Generator) -> None:
        """Put the objects at their start poses, jittered by ``rng``."""

    @abstractmethod
    def task(self, condition: str) -> Task:
        """The ground truth of ``condition``."""

    @abstractmethod
    def success(self, condition: str) -> bool:
        """Do the objects' poses fulfil the task?"""

    def advance(self, time: float, tcp: np.ndarray) -> None:
        """Move what the scene moves by itself, once per 50 Hz tick (scenes with
        :attr:`moves`); ``time`` is the simulated time since the reset [s], ``tcp`` the
        robot's tool centre point (3,) [m]."""
        return

    @property
    def movables(self) -> dict[str, int]:
        """The movable objects of the current condition: their PyBullet bodies by name."""
        return {name: getattr(self, name) for name in self._movables}

    def renew_objects(self) -> None:
        """Remove the movable objects and create them afresh (at a parking pose).

        A fresh body carries no contact history, so a run after a reset does not depend
        on what ran before; :meth:`place` then puts the new bodies at their start.
        """
        for name, spec in self._movables.items():
            pb.removeBody(getattr(self, name), physicsClientId=self.client)
            setattr(self, name, box(self.client, **spec))

    def snapshot(self) -> dict[str, Any]:
        """The movable objects as they are now (pose and velocity, plain values), for
        :meth:`restore`."""
        bodies = []
        for name in self._movables:
            body = getattr(self, name)
            position, orientation = pb.getBasePositionAndOrientation(
                body, physicsClientId=self.client
            )
            linear, angular = pb.getBaseVelocity(body, physicsClientId=self.client)
            bodies.append({"name": name, "position": list(position),
                           "orientation": list(orientation), "linear": list(linear),
                           "angular": list(angular)})
        return {"bodies": bodies}

    def restore(self, snapshot: dict[str, Any]) -> None:
        """Put the movable objects back as :meth:`snapshot` found them (after a reset
        with the same condition and seed)."""
        for entry in snapshot["bodies"]:
            body = getattr(self, entry["name"])
            pb.resetBasePositionAndOrientation(
                body, entry["position"], entry["orientation"], physicsClientId=self.client
            )
            pb.resetBaseVelocity(body, entry["linear"], entry["angular"],
                                 physicsClientId=self.client)

    # Shared helpers.
    def _movable(
        self, name: str, *, size: tuple[float, float, float], mass: float,
        color: tuple[float, float, float, float],
    ) -> int:
        """Create a movable box, remembered under attribute ``name`` for renewal."""
        spec: dict[str, Any] = {
            "size": size, "position": (0.0, 0.0, 1.0), "mass": mass, "color": color
        }
        self._movables[name] = spec
        body = box(self.client, **spec)
        setattr(self, name, body)
        return body

    def _table(self) -> None:
        c = self.client
        box(c, size=(1.2, 1.4, 0.04), position=(0.3, 0.0, -0.02), mass=0.0,
             color=(0.75, 0.65, 0.5, 1.0), friction=TABLE_FRICTION)

    def _set_pose(self, body: int, *, xy: np.ndarray, z: float, yaw: float) -> None:
        orientation = pb.getQuaternionFromEuler([0.0, 0.0, yaw])
        pb.resetBasePositionAndOrientation(
            body, [float(xy[0]), float(xy[1]), z], orientation, physicsClientId=self.client
        )
        pb.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)


def jitter(rng: np.random.Generator, *, position: float = 0.002, yaw_deg: float = 2.0):
    """A person's placement error: (dx, dy) [m] and a yaw [rad].

    Objects are set back on marked spots, to within 2 mm: the rotated block leaves the
    open fingers 6 mm on either side, and two placements 3 mm apart each way made a
    blind robot land a finger on its end in one execution of ten.
    """
    dxy = rng.uniform(-position, position, size=2)
    dyaw = math.radians(rng.uniform(-yaw_deg, yaw_deg))
    return dxy, dyaw
