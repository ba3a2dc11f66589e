"""Scenes beyond the paper: a decision with three branches, a part that comes late."""

from __future__ import annotations

import numpy as np
import pybullet as pb

from cip_bt.sim.paper_scenes import BoxSorting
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


class BoxSortingThree(BoxSorting):
    """Box sorting with a third, medium box width and its own spot between the wide and
    the small one: one decision state at the grasp with three branches.

    The widths are 6.5, 5.5 and 4.5 cm; the nominal box is the wide one, as in
    :class:`BoxSorting`. The narrower boxes are both sensed once the fingers pass the
    wide box's width, so the decision state the first of them makes is the one the
    other must be told apart at: it must come once the fingers have stopped on both.
    Placed at a third of e after the threshold was crossed (Eq. 5's alpha of 1/3) it
    comes while they still close on the small box; the demo of this scene places it at
    0.9 of e (:data:`~cip_bt.demo.plans.PLANS`), 0.54 s after the crossing, when every
    box holds the fingers.
    """

    name = "box-sorting-3"
    conditions = (
        "wide-light",
        "wide-heavy",
        "medium-light",
        "medium-heavy",
        "small-light",
        "small-heavy",
    )
    widths = {"wide": 0.065, "medium": 0.055, "small": 0.045}
    spots = {
        "wide": np.array([0.37, 0.22]),
        "medium": np.array([0.48, 0.22]),
        "small": np.array([0.59, 0.22]),
    }


class LatePart(Scene):
    """A part that is not there yet when the robot first reaches for it.

    Parts come along a conveyor (along x) to the pick spot; the robot takes each to the
    target spot on the storage. In ``on-time`` the part waits at the pick spot. In
    ``late`` the feeder is slow: it sends the part only when the robot's hand first
    comes down at the pick spot (a presence sensor: the tool centre point within
    :attr:`trigger_radius` of the spot and below :attr:`trigger_height` above the
    part's top), and the conveyor brings it the :attr:`travel` of 20 cm at
    :attr:`speed` (4 cm/s): it arrives five seconds after the grasp attempt began.
    The fingers close on nothing; the part turns up later, between the open fingers
    of a hand that backed off, and is there for the next try.

    The part is carried kinematically: each tick it is put where the conveyor has
    brought it, moving at the conveyor's speed, then it is left to rest at the spot.

    Attributes:
        trigger_radius: how near the pick spot the tool centre point sends the part [m].
        trigger_height: how high above the part's top it may be then [m].
        travel: how far the conveyor carries the part to the pick spot [m].
        speed: the conveyor's speed [m/s].
    """

    name = "late-part"
    conditions = ("on-time", "late")
    part: int  # the movable part, made by build()
    size = np.array([0.05, 0.055, 0.06])
    mass = 0.25
    conveyor_top = 0.05
    pick = np.array([0.50, -0.25])
    travel = 0.20
    speed = 0.04
    trigger_radius = 0.03
    trigger_height = 0.03
    storage_top = 0.01
    target = np.array([0.48, 0.22])
    tolerance = 0.03
    moves = True

    def build(self, client: int, condition: str) -> None:
        super().build(client, condition)
        self._table()
        box(client, size=(0.7, 0.14, self.conveyor_top),
             position=(0.5, self.pick[1], 0.5 * self.conveyor_top), mass=0.0,
             color=(0.2, 0.35, 0.8, 1.0), friction=TABLE_FRICTION)
        box(client, size=(0.16, 0.16, self.storage_top),
             position=(self.target[0], self.target[1], 0.5 * self.storage_top), mass=0.0,
             color=(0.55, 0.55, 0.55, 1.0), friction=TABLE_FRICTION)
        mark(client, center=(self.target[0], self.target[1]), z=self.storage_top,
              size=(self.size[0] + 0.01, self.size[1] + 0.01), color=(0.1, 0.1, 0.1, 1.0))
        self._movable("part", size=tuple(self.size), mass=self.mass,
                      color=(0.3, 0.7, 0.35, 1.0))

    def place(self, condition: str, rng: np.random.Generator) -> None:
        dxy, dyaw = jitter(rng)
        self._spot = self.pick + dxy
        self._yaw = dyaw
        self._sent: float | None = None
        self._travelled = 0.0
        self._late = condition == "late"
        self._at(self.travel if self._late else 0.0, moving=False)

    @property
    def arriving(self) -> bool:
        """Whether the part is still to come, or on its way."""
        return self._late and (self._sent is None or not self._arrived)

    @property
    def _arrived(self) -> bool:
        return self._sent is not None and self._travelled >= self.travel

    def advance(self, time: float, tcp: np.ndarray) -> None:
        if not self._late or self._arrived:
            return
        if self._sent is None:
            top = self.conveyor_top + self.size[2]
            near = np.hypot(*(tcp[:2] - self._spot)) <= self.trigger_radius
            if near and tcp[2] <= top + self.trigger_height:
                self._sent = time
            return
        self._travelled = min(self.travel, (time - self._sent) * self.speed)
        self._at(self.travel - self._travelled, moving=not self._arrived)

    def _at(self, upstream: float, *, moving: bool) -> None:
        """Put the part ``upstream`` [m] of its spot, moving towards it or at rest."""
        xy = self._spot + np.array([upstream, 0.0])
        self._set_pose(self.part, xy=xy, z=self.conveyor_top + 0.5 * self.size[2], yaw=self._yaw)
        if moving:
            pb.resetBaseVelocity(self.part, [-self.speed, 0, 0], [0, 0, 0],
                                 physicsClientId=self.client)

    def task(self, condition: str) -> Task:
        return Task(object_id=self.part, size=self.size,
                    goal=np.array([self.target[0], self.target[1], self.storage_top]),
                    goal_yaw=None, arriving=self.arriving)

    def success(self, condition: str) -> bool:
        pose = object_pose(self.client, self.part)
        goal = np.array([self.target[0], self.target[1], self.storage_top])
        return rests_at(pose, size=self.size, goal=goal, tolerance=self.tolerance)
