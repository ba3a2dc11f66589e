"""The paper's scenes: box sorting (Sect. 5), reorientation and contact-sorting (Sect. 6)."""

from __future__ import annotations

import math

import numpy as np

from cip_bt.sim.scene_base import (
    ALUMINIUM_DENSITY,
    TABLE_FRICTION,
    Scene,
    Task,
    box,
    jitter,
    mark,
    object_pose,
    rests_at,
    yaw_difference,
)


class BoxSorting(Scene):
    """Geometry-based sorting (Sect. 5.2, Figs. 5-6).

    A box arrives at the pick location on a conveyor. Wide boxes go to the left spot of
    the part storage, small boxes to the right one; the weight does not matter. The
    fingers close across the box's y edge: 6.5 cm (wide) or 4.5 cm (small). Light boxes
    weigh 0.25 kg, heavy ones 0.75 kg, so holding a heavy box adds 4.9 N to -f_z.
    """

    name = "box-sorting"
    conditions: tuple[str, ...] = ("wide-light", "wide-heavy", "small-light", "small-heavy")
    box: int  # the movable box, made by build()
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
        box(client, size=(0.7, 0.14, self.conveyor_top),
             position=(0.45, self.pick[1], 0.5 * self.conveyor_top), mass=0.0,
             color=(0.2, 0.35, 0.8, 1.0), friction=TABLE_FRICTION)
        box(client, size=(0.32, 0.16, self.storage_top),
             position=(0.48, self.spots["wide"][1], 0.5 * self.storage_top), mass=0.0,
             color=(0.55, 0.55, 0.55, 1.0), friction=TABLE_FRICTION)
        for kind, spot in self.spots.items():
            w = self.widths[kind]
            mark(client, center=(spot[0], spot[1]), z=self.storage_top,
                  size=(self.depth + 0.01, w + 0.01), color=(0.1, 0.1, 0.1, 1.0))
        geometry, weight = condition.split("-")
        self.size = np.array([self.depth, self.widths[geometry], self.height])
        self._movable("box", size=tuple(self.size), mass=self.masses[weight],
                      color=(0.85, 0.55, 0.2, 1.0))

    def place(self, condition: str, rng: np.random.Generator) -> None:
        dxy, dyaw = jitter(rng)
        self._set_pose(self.box, xy=self.pick + dxy, z=self.conveyor_top + 0.5 * self.height,
                       yaw=dyaw)

    def task(self, condition: str) -> Task:
        spot = self.spots[condition.split("-")[0]]
        return Task(object_id=self.box, size=self.size,
                    goal=np.array([spot[0], spot[1], self.storage_top]), goal_yaw=None)

    def success(self, condition: str) -> bool:
        task = self.task(condition)
        pose = object_pose(self.client, self.box)
        return rests_at(pose, size=self.size, goal=task.goal, tolerance=self.tolerance)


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
        mark(self.client, center=(self.start[0], self.start[1]), z=0.0,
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
    block: int  # the movable block, made by build()
    target = np.array([0.45, 0.20])
    tolerance = 0.025
    yaw_tolerance = math.radians(15.0)

    def build(self, client: int, condition: str) -> None:
        super().build(client, condition)
        self._table()
        self._start_mark()
        mark(client, center=(self.target[0], self.target[1]), z=0.0,
              size=(0.09, 0.06), color=(0.3, 0.3, 0.3, 1.0))
        mark(client, center=(self.target[0], self.target[1]), z=0.001,
              size=(0.12, 0.004), color=(0.9, 0.1, 0.1, 1.0))
        self._block("block", color=(0.75, 0.77, 0.8, 1.0))

    def place(self, condition: str, rng: np.random.Generator) -> None:
        dxy, dyaw = jitter(rng)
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
        return rests_at(pose, size=self.block_size, goal=task.goal, tolerance=self.tolerance)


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
    block: int  # the movable block, made by build()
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
            mark(client, center=(spot[0], spot[1]), z=0.0, size=(0.085, 0.055),
                  color=(0.3, 0.3, 0.3, 1.0))
        self._block("block", color=(0.75, 0.77, 0.8, 1.0))
        self.occupant: int | None = None
        if condition == "occupied":
            self._block("occupant", color=(0.35, 0.6, 0.35, 1.0))

    def place(self, condition: str, rng: np.random.Generator) -> None:
        dxy, dyaw = jitter(rng)
        z = 0.5 * self.block_size[2]
        self._set_pose(self.block, xy=self.start + dxy, z=z, yaw=dyaw)
        if self.occupant is not None:
            dxy, dyaw = jitter(rng)
            self._set_pose(self.occupant, xy=self.targets["I"] + dxy, z=z, yaw=dyaw)

    def task(self, condition: str) -> Task:
        name = "II" if condition == "occupied" else "I"
        spot = self.targets[name]
        others = tuple(np.array([*xy, 0.0]) for key, xy in self.targets.items() if key != name)
        return Task(object_id=self.block, size=self.block_size,
                    goal=np.array([spot[0], spot[1], 0.0]), goal_yaw=None, others=others)

    def success(self, condition: str) -> bool:
        task = self.task(condition)
        placed = rests_at(object_pose(self.client, self.block), size=self.block_size,
                           goal=task.goal, tolerance=self.tolerance)
        if self.occupant is None:
            return placed
        kept = rests_at(object_pose(self.client, self.occupant), size=self.block_size,
                         goal=np.array([*self.targets["I"], 0.0]), tolerance=self.tolerance)
        return placed and kept
