"""A scene whose conditions differ in appearance only: boxes sorted by their colour."""

from __future__ import annotations

import numpy as np

from cip_bt.sim.camera import CameraSpec
from cip_bt.sim.scene_base import (
    TABLE_FRICTION,
    Scene,
    Task,
    box,
    jitter,
    mark,
    object_pose,
    rests_at,
)


class ColourSorting(Scene):
    """Colour-based sorting: what only the camera can tell apart.

    Boxes of one size (5 x 5.5 x 6 cm) and one weight (0.25 kg) wait at the pick spot,
    each red or blue; red boxes go to the left spot of the part storage, blue ones to
    the right, each spot marked in its colour. The arm's own sensors find the two boxes
    alike: the same motion, the same load, the fingers stopping at the same 5.5 cm. The
    scene's camera (:attr:`camera`, in front of the table, looking back at the
    workspace) watches the box.
    """

    name = "colour-sorting"
    conditions = ("red", "blue")
    colours = {"red": (0.80, 0.15, 0.15, 1.0), "blue": (0.15, 0.25, 0.80, 1.0)}
    """The boxes' colours (matte)."""
    size = np.array([0.05, 0.055, 0.06])
    mass = 0.25
    pick = np.array([0.50, -0.22])
    storage_top = 0.01
    spots = {"red": np.array([0.40, 0.22]), "blue": np.array([0.56, 0.22])}
    tolerance = 0.03
    camera = CameraSpec()
    box: int
    """The box's body (made anew at each reset)."""

    def build(self, client: int, condition: str) -> None:
        super().build(client, condition)
        self._table()
        mark(client, center=(self.pick[0], self.pick[1]), z=0.0, size=(0.09, 0.09),
             color=(0.3, 0.3, 0.3, 1.0))
        box(client, size=(0.32, 0.16, self.storage_top),
            position=(0.48, self.spots["red"][1], 0.5 * self.storage_top), mass=0.0,
            color=(0.55, 0.55, 0.55, 1.0), friction=TABLE_FRICTION)
        for colour, spot in self.spots.items():
            mark(client, center=(spot[0], spot[1]), z=self.storage_top,
                 size=(self.size[0] + 0.01, self.size[1] + 0.01), color=self.colours[colour])
        self._movable("box", size=tuple(self.size), mass=self.mass,
                      color=self.colours[condition])

    def place(self, condition: str, rng: np.random.Generator) -> None:
        dxy, dyaw = jitter(rng)
        self._set_pose(self.box, xy=self.pick + dxy, z=0.5 * self.size[2], yaw=dyaw)

    def task(self, condition: str) -> Task:
        spot = self.spots[condition]
        others = tuple(np.array([*xy, self.storage_top]) for c, xy in self.spots.items()
                       if c != condition)
        return Task(object_id=self.box, size=self.size,
                    goal=np.array([spot[0], spot[1], self.storage_top]), goal_yaw=None,
                    others=others)

    def success(self, condition: str) -> bool:
        task = self.task(condition)
        pose = object_pose(self.client, self.box)
        return rests_at(pose, size=self.size, goal=task.goal, tolerance=self.tolerance)
