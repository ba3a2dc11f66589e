"""The paper's scenes: fixtures, objects, conditions, ground truth and success checks.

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

import numpy as np
import pybullet as pb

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
        others: the scene's other targets, (x, y, surface height) each: places a person
            sees but that are not this condition's goal.
    """

    object_id: int
    size: np.ndarray
    goal: np.ndarray
    goal_yaw: float | None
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


def _box(
    client: int,
    *,
    size: tuple[float, float, float],
    position: tuple[float, float, float],
    mass: float,
    color: tuple[float, float, float, float],
    collide: bool = True,
    friction: float = OBJECT_FRICTION,
) -> int:
    half = [0.5 * s for s in size]
    visual = pb.createVisualShape(
        pb.GEOM_BOX, halfExtents=half, rgbaColor=color, physicsClientId=client
    )
    collision = (
        pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=client)
        if collide
        else -1
    )
    body = pb.createMultiBody(
        baseMass=mass, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
        basePosition=list(position), physicsClientId=client,
    )
    if collide:
        pb.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=client)
    return body


def _mark(client: int, *, center: tuple[float, float], z: float, size: tuple[float, float],
          color: tuple[float, float, float, float]) -> int:
    """A flat visual-only marking on a surface."""
    return _box(
        client, size=(size[0], size[1], 0.001), position=(center[0], center[1], z + 0.0005),
        mass=0.0, color=color, collide=False,
    )


def _rests_at(pose: Pose, *, size: np.ndarray, goal: np.ndarray, tolerance: float) -> bool:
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

    def __init__(self) -> None:
        self.client = -1
        self._movables: dict[str, dict] = {}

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

    def renew_objects(self) -> None:
        """Remove the movable objects and create them afresh (at a parking pose).

        A fresh body carries no contact history, so a run after a reset does not depend
        on what ran before; :meth:`place` then puts the new bodies at their start.
        """
        for name, spec in self._movables.items():
            pb.removeBody(getattr(self, name), physicsClientId=self.client)
            setattr(self, name, _box(self.client, **spec))

    # Shared helpers.
    def _movable(
        self, name: str, *, size: tuple[float, float, float], mass: float,
        color: tuple[float, float, float, float],
    ) -> int:
        """Create a movable box, remembered under attribute ``name`` for renewal."""
        spec = {"size": size, "position": (0.0, 0.0, 1.0), "mass": mass, "color": color}
        self._movables[name] = spec
        body = _box(self.client, **spec)
        setattr(self, name, body)
        return body

    def _table(self) -> None:
        c = self.client
        _box(c, size=(1.2, 1.4, 0.04), position=(0.3, 0.0, -0.02), mass=0.0,
             color=(0.75, 0.65, 0.5, 1.0), friction=TABLE_FRICTION)

    def _set_pose(self, body: int, *, xy: np.ndarray, z: float, yaw: float) -> None:
        orientation = pb.getQuaternionFromEuler([0.0, 0.0, yaw])
        pb.resetBasePositionAndOrientation(
            body, [float(xy[0]), float(xy[1]), z], orientation, physicsClientId=self.client
        )
        pb.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)


def _jitter(rng: np.random.Generator, *, position: float = 0.002, yaw_deg: float = 2.0):
    """A person's placement error: (dx, dy) [m] and a yaw [rad].

    Objects are set back on marked spots, to within 2 mm: the rotated block leaves the
    open fingers 6 mm on either side, and two placements 3 mm apart each way made a
    blind robot land a finger on its end in one execution of ten.
    """
    dxy = rng.uniform(-position, position, size=2)
    dyaw = math.radians(rng.uniform(-yaw_deg, yaw_deg))
    return dxy, dyaw


class BoxSorting(Scene):
    """Geometry-based sorting (Sect. 5.2, Figs. 5-6).

    A box arrives at the pick location on a conveyor. Wide boxes go to the left spot of
    the part storage, small boxes to the right one; the weight does not matter. The
    fingers close across the box's y edge: 6.5 cm (wide) or 4.5 cm (small). Light boxes
    weigh 0.25 kg, heavy ones 0.75 kg, so holding a heavy box adds 4.9 N to -f_z.
    """

    name = "box-sorting"
    conditions = ("wide-light", "wide-heavy", "small-light", "small-heavy")
    widths = {"wide": 0.065, "small": 0.045}
    masses = {"light": 0.25, "heavy": 0.75}
    depth = 0.05
    height = 0.06
    conveyor_top = 0.05
    pick = np.array([0.50, -0.25])
    storage_top = 0.01
    spots = {"wide": np.array([0.40, 0.22]), "small": np.array([0.56, 0.22])}
    tolerance = 0.03

    def build(self, client: int, condition: str) -> None:
        super().build(client, condition)
        self._table()
        _box(client, size=(0.7, 0.14, self.conveyor_top),
             position=(0.45, self.pick[1], 0.5 * self.conveyor_top), mass=0.0,
             color=(0.2, 0.35, 0.8, 1.0), friction=TABLE_FRICTION)
        _box(client, size=(0.32, 0.16, self.storage_top),
             position=(0.48, self.spots["wide"][1], 0.5 * self.storage_top), mass=0.0,
             color=(0.55, 0.55, 0.55, 1.0), friction=TABLE_FRICTION)
        for kind, spot in self.spots.items():
            w = self.widths[kind]
            _mark(client, center=(spot[0], spot[1]), z=self.storage_top,
                  size=(self.depth + 0.01, w + 0.01), color=(0.1, 0.1, 0.1, 1.0))
        geometry, weight = condition.split("-")
        self.size = np.array([self.depth, self.widths[geometry], self.height])
        self._movable("box", size=tuple(self.size), mass=self.masses[weight],
                      color=(0.85, 0.55, 0.2, 1.0))

    def place(self, condition: str, rng: np.random.Generator) -> None:
        dxy, dyaw = _jitter(rng)
        self._set_pose(self.box, xy=self.pick + dxy, z=self.conveyor_top + 0.5 * self.height,
                       yaw=dyaw)

    def task(self, condition: str) -> Task:
        spot = self.spots[condition.split("-")[0]]
        return Task(object_id=self.box, size=self.size,
                    goal=np.array([spot[0], spot[1], self.storage_top]), goal_yaw=None)

    def success(self, condition: str) -> bool:
        task = self.task(condition)
        pose = object_pose(self.client, self.box)
        return _rests_at(pose, size=self.size, goal=task.goal, tolerance=self.tolerance)


class _BlockScene(Scene):
    """Shared by the two user-study tasks: the 6.8 x 4 x 2 cm aluminium block."""

    block_size = np.array([0.068, 0.04, 0.02])
    start = np.array([0.45, -0.22])

    @property
    def block_mass(self) -> float:
        """The block's mass from the density of aluminium [kg]."""
        return float(np.prod(self.block_size) * ALUMINIUM_DENSITY)

    def _block(self, name: str, *, color: tuple[float, float, float, float]) -> int:
        return self._movable(name, size=tuple(self.block_size), mass=self.block_mass,
                             color=color)

    def _start_mark(self) -> None:
        _mark(self.client, center=(self.start[0], self.start[1]), z=0.0,
              size=(0.09, 0.09), color=(0.3, 0.3, 0.3, 1.0))


class Reorientation(_BlockScene):
    """Task 1 of the user study (Sect. 6.4, Figs. 7-9).

    The block goes from the start to the target, its long edge along the mark there
    (the x axis). In ``aligned`` it starts with the long edge along x, so the fingers,
    closing along y, grasp it over the 4 cm edge and it needs no turn. In ``rotated``
    it starts turned by 90 degrees: the gripper, coming down the same way, grasps it
    over the 6.8 cm edge, and the block must be turned by 90 degrees before placing.
    """

    name = "reorientation"
    conditions = ("aligned", "rotated")
    target = np.array([0.45, 0.20])
    tolerance = 0.025
    yaw_tolerance = math.radians(15.0)

    def build(self, client: int, condition: str) -> None:
        super().build(client, condition)
        self._table()
        self._start_mark()
        _mark(client, center=(self.target[0], self.target[1]), z=0.0,
              size=(0.09, 0.06), color=(0.3, 0.3, 0.3, 1.0))
        _mark(client, center=(self.target[0], self.target[1]), z=0.001,
              size=(0.12, 0.004), color=(0.9, 0.1, 0.1, 1.0))
        self._block("block", color=(0.75, 0.77, 0.8, 1.0))

    def place(self, condition: str, rng: np.random.Generator) -> None:
        dxy, dyaw = _jitter(rng)
        yaw = (math.pi / 2 if condition == "rotated" else 0.0) + dyaw
        self._set_pose(self.block, xy=self.start + dxy, z=0.5 * self.block_size[2], yaw=yaw)

    def task(self, condition: str) -> Task:
        return Task(object_id=self.block, size=self.block_size,
                    goal=np.array([self.target[0], self.target[1], 0.0]), goal_yaw=0.0)

    def success(self, condition: str) -> bool:
        pose = object_pose(self.client, self.block)
        task = self.task(condition)
        if yaw_difference(pose.yaw, 0.0) > self.yaw_tolerance:
            return False
        return _rests_at(pose, size=self.block_size, goal=task.goal, tolerance=self.tolerance)


class ContactSorting(_BlockScene):
    """Task 2 of the user study (Sect. 6.4, Figs. 7, 11-12).

    The block fills the part storage starting with target I. In ``occupied`` another
    block already lies on target I, so lowering the held block there meets it 2 cm
    early: the impedance controller yields and the wrist senses a clear upward force.
    Target II is then the right place.

    Args:
        spacing: the distance [m] between the two targets' centres, symmetric about
            their default middle; None keeps the default 14 cm.
    """

    name = "contact-sorting"
    conditions = ("free", "occupied")
    targets = {"I": np.array([0.42, 0.20]), "II": np.array([0.56, 0.20])}
    tolerance = 0.025
    min_spacing = 0.08
    """Closer than this [m] the two 6.8 cm blocks and their 8.5 cm marks would touch."""

    def __init__(self, *, spacing: float | None = None) -> None:
        super().__init__()
        if spacing is not None:
            if not (math.isfinite(spacing) and spacing >= self.min_spacing):
                raise ValueError(
                    f"spacing must be at least {self.min_spacing} m, got {spacing}"
                )
            middle = 0.5 * (self.targets["I"] + self.targets["II"])
            half = np.array([0.5 * spacing, 0.0])
            self.targets = {"I": middle - half, "II": middle + half}

    def build(self, client: int, condition: str) -> None:
        super().build(client, condition)
        self._table()
        self._start_mark()
        for spot in self.targets.values():
            _mark(client, center=(spot[0], spot[1]), z=0.0, size=(0.085, 0.055),
                  color=(0.3, 0.3, 0.3, 1.0))
        self._block("block", color=(0.75, 0.77, 0.8, 1.0))
        self.occupant: int | None = None
        if condition == "occupied":
            self._block("occupant", color=(0.35, 0.6, 0.35, 1.0))

    def place(self, condition: str, rng: np.random.Generator) -> None:
        dxy, dyaw = _jitter(rng)
        z = 0.5 * self.block_size[2]
        self._set_pose(self.block, xy=self.start + dxy, z=z, yaw=dyaw)
        if self.occupant is not None:
            dxy, dyaw = _jitter(rng)
            self._set_pose(self.occupant, xy=self.targets["I"] + dxy, z=z, yaw=dyaw)

    def task(self, condition: str) -> Task:
        name = "II" if condition == "occupied" else "I"
        spot = self.targets[name]
        others = tuple(np.array([*xy, 0.0]) for key, xy in self.targets.items() if key != name)
        return Task(object_id=self.block, size=self.block_size,
                    goal=np.array([spot[0], spot[1], 0.0]), goal_yaw=None, others=others)

    def success(self, condition: str) -> bool:
        task = self.task(condition)
        placed = _rests_at(object_pose(self.client, self.block), size=self.block_size,
                           goal=task.goal, tolerance=self.tolerance)
        if self.occupant is None:
            return placed
        kept = _rests_at(object_pose(self.client, self.occupant), size=self.block_size,
                         goal=np.array([*self.targets["I"], 0.0]), tolerance=self.tolerance)
        return placed and kept


SCENES: dict[str, type[Scene]] = {
    cls.name: cls for cls in (BoxSorting, Reorientation, ContactSorting)
}
"""Scene names and their classes."""
