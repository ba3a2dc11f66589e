"""The conveyor: box sorting on a belt whose parts come whether the robot is ready or not.

:class:`ConveyorSorting` is the box-sorting cell of Sect. 5 (the same belt, pick spot,
storage and boxes) with the belt running. It has two modes:

* **teaching** (after every ``world.reset``): one box waits at the pick spot, as in
  :class:`~cip_bt.sim.scenes.BoxSorting`; demonstrations, repetitions and the runs of a
  teaching session use it, and it is what a question's snapshot is restored into;
* **the line** (:meth:`ConveyorSorting.start_line`): the belt indexes, and a feeder puts
  the next part on it at every takt, whatever the robot is doing.

The line's physics, stated here and nowhere else: the belt carries parts in pockets
:attr:`~ConveyorSorting.pitch` (15 cm) apart, from the infeed pocket one pitch upstream of
the pick spot towards the robot's side of the belt, where it ends at x =
:attr:`~ConveyorSorting.belt_end`. Every :attr:`~ConveyorSorting.period` (20 s) it moves on
by one pitch at :attr:`~ConveyorSorting.index_speed` (1.5 s), and then the feeder puts the
next part into the infeed pocket. A light curtain guards the pick station: while the hand
is in it (within :attr:`~ConveyorSorting.curtain_radius` of the pick spot, lower than
:attr:`~ConveyorSorting.curtain_height` above the belt) the belt does not index at that
takt, and the feeder's part, finding the infeed pocket still full, goes to the feeder's
overflow: lost. A part the robot did not take rides on with the belt and falls off its
end: lost. So a robot that stands at the pick station for a minute loses the three parts
the feeder sends meanwhile.

Parts are carried kinematically while the belt moves (put where the belt has brought
them, at its speed), and otherwise rest on it under physics; a part touching the robot
or lifted off the belt is not moved by it. Each part's condition (its width and mass)
and seed come from the schedule; the seed places it in its pocket exactly as a teaching
reset with that condition and seed places the box at the pick spot, so a question about
part k can be restored in teaching mode.

Rejects go into a tray on the table (:attr:`~ConveyorSorting.tray`);
:meth:`~ConveyorSorting.named_poses` gives the pose above it where a policy lets a part
go, and a safe pose clear of the belt and the storage.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as pb

from cip_bt.sim.paper_scenes import BoxSorting
from cip_bt.sim.scene_base import TABLE_FRICTION, Task, box, jitter, mark, object_pose, rests_at

OUTCOMES = ("sorted", "rejected", "dropped", "lost")
"""What becomes of a part: sorted to its spot, put into the reject tray, dropped
elsewhere, or lost (it fell off the belt's end, or the feeder had no pocket for it)."""


@dataclass
class LinePart:
    """One part of the line.

    Attributes:
        index: its place in the schedule (0 for the first).
        condition: its condition (width and mass).
        seed: the seed of its placement in its pocket.
        body: its PyBullet body, or -1 once it is gone.
        pocket: its pocket, counted from the pick spot (1 the infeed, 0 the pick spot,
            negative downstream), while it is on the belt.
        where: ``belt``, ``taken`` (the robot has it), or one of :data:`OUTCOMES`.
    """

    index: int
    condition: str
    seed: int
    body: int = -1
    pocket: int = 1
    where: str = "belt"


class ConveyorSorting(BoxSorting):
    """Box sorting on the running belt (see the module)."""

    name = "conveyor"
    moves = True
    pitch = 0.15
    """Distance between two pockets of the belt [m]."""
    index_speed = 0.10
    """The belt's speed while it indexes [m/s]."""
    period = 20.0
    """The takt [s]: the belt indexes and the feeder sends a part once per period; longer
    than the slowest motion the scripted user teaches here (16.3 s, a small box)."""
    belt_end = 0.10
    """Where the belt ends [m, x]: a part carried past it falls off."""
    curtain_radius = 0.08
    """The light curtain's reach around the pick spot [m]."""
    curtain_height = 0.22
    """The light curtain's height above the belt [m]: a hand that has lifted a box off
    the belt is still in it."""
    tray = np.array([0.25, -0.02])
    """The centre of the reject tray on the table [m]."""
    tray_size = 0.18
    tray_top = 0.01

    def build(self, client: int, condition: str) -> None:
        super().build(client, condition)
        box(client, size=(self.tray_size, self.tray_size, self.tray_top),
            position=(self.tray[0], self.tray[1], 0.5 * self.tray_top), mass=0.0,
            color=(0.6, 0.15, 0.15, 1.0), friction=TABLE_FRICTION)
        mark(client, center=(self.tray[0], self.tray[1]), z=self.tray_top,
             size=(self.tray_size - 0.02, self.tray_size - 0.02), color=(0.4, 0.1, 0.1, 1.0))
        self._line: list[LinePart] | None = None
        self._extras: list[int] = []
        self._box_gone = False
        self.robot_body = -1
        self.lost_at_feeder = 0
        self.skipped = 0
        self.skips: list[float] = []

    # -- teaching mode and resets -------------------------------------------------------

    def renew_objects(self) -> None:
        """Remove the line's parts and restored bodies, then renew the box."""
        for body in [p.body for p in self.line if p.body >= 0] + self._extras:
            pb.removeBody(body, physicsClientId=self.client)
        self._line, self._extras = None, []
        self.lost_at_feeder = self.skipped = 0
        self.skips = []
        if self._box_gone:
            self.box = box(self.client, **self._movables["box"])
            self._box_gone = False
            return
        super().renew_objects()

    def named_poses(self) -> dict[str, tuple[float, float, float]]:
        """Positions a task's policies can go to: ``reject`` above the tray (a held box
        is let go with its bottom 4 cm above it), ``safe`` high above the table, clear of
        the belt and the storage."""
        return {
            "reject": (float(self.tray[0]), float(self.tray[1]), 0.11),
            "safe": (0.30, 0.0, 0.35),
        }

    # -- the line -----------------------------------------------------------------------

    def start_line(
        self, schedule: Sequence[tuple[str, int]], *, time: float, robot: int
    ) -> None:
        """Run the line from ``time`` on: part 0 of ``schedule`` (condition, seed) waits
        at the pick spot, part 1 in the infeed pocket, and the feeder sends the others,
        one per takt. ``robot`` is the robot's body (parts it touches are not carried).

        Raises:
            ValueError: an empty schedule, or an unknown condition in it.
        """
        if not schedule:
            raise ValueError("a line needs at least one part")
        for condition, _ in schedule:
            self.check_condition(condition)
        pb.removeBody(self.box, physicsClientId=self.client)
        self._box_gone = True
        self.robot_body = int(robot)
        self._line = [LinePart(k, c, int(s)) for k, (c, s) in enumerate(schedule)]
        self._fed = 0
        self._feed(pocket=0)
        self._feed(pocket=1)
        self._next_takt = time + self.period
        self._index_from: float | None = None
        self._moving: list[tuple[LinePart, np.ndarray, float]] = []

    @property
    def line(self) -> list[LinePart]:
        """The parts of the line (empty in teaching mode)."""
        return list(self._line or [])

    @property
    def current(self) -> LinePart | None:
        """The part the robot works on: the last one taken, else the one at the pick spot."""
        taken = [p for p in self.line if p.where == "taken"]
        if taken:
            return taken[-1]
        return next((p for p in self.line if p.where == "belt" and p.pocket == 0), None)

    def waiting(self) -> LinePart | None:
        """The part at rest at the pick spot while the belt stands, or None."""
        if self._line is None or self._index_from is not None:
            return None
        part = next((p for p in self._line if p.where == "belt" and p.pocket == 0), None)
        return part if part is not None and self._resting(part) else None

    def all_fed(self) -> bool:
        """Whether the feeder has sent every part of the schedule."""
        return self._line is not None and self._fed >= len(self._line)

    def advance(self, time: float, tcp: np.ndarray) -> None:
        """The line's takt: index (unless the curtain is broken), then feed."""
        if self._line is None:
            return
        if self._index_from is None and time >= self._next_takt - 1e-9:
            self._next_takt += self.period
            if self._in_curtain(tcp):
                self.skipped += 1
                self.skips.append(round(time, 2))
                self._feed(pocket=1)  # the infeed pocket is still full: overflow
            else:
                self._index_from = time
                self._moving = [self._start_of(p) for p in self._line if self._on_belt(p)]
        if self._index_from is not None:
            self._index(time)

    def mark_taken(self, part: LinePart) -> None:
        """A run of the robot starts on ``part``: it is the :attr:`current` part until
        judged (the belt carries it on only if it still rests on it, untouched)."""
        part.where = "taken"

    def judge(self, part: LinePart) -> str:
        """What became of ``part`` after the robot's run: one of :data:`OUTCOMES`, or
        ``belt`` if it still rests there; a part sorted, rejected or dropped is taken off
        the table (the storage and the tray are emptied)."""
        if part.where in OUTCOMES:
            return part.where
        if self._resting(part):
            part.where = "belt"
            return "belt"
        size = self._size(part.condition)
        pose = object_pose(self.client, part.body)
        if rests_at(pose, size=size, goal=self._goal(part.condition), tolerance=self.tolerance):
            outcome = "sorted"
        elif self._in_tray(pose):
            outcome = "rejected"
        else:
            outcome = "dropped"
        pb.removeBody(part.body, physicsClientId=self.client)
        part.body, part.where = -1, outcome
        return outcome

    def counts(self) -> dict[str, int]:
        """How many parts ended how, and how many are still to come or on the belt."""
        out = dict.fromkeys(OUTCOMES, 0)
        for part in self.line:
            if part.where in out:
                out[part.where] += 1
        out["unfinished"] = len(self.line) - sum(out.values())
        return out

    # -- the ground truth of the current part -------------------------------------------

    def task(self, condition: str) -> Task:
        part = self.current
        if part is None or part.body < 0:
            return super().task(condition)
        return Task(object_id=part.body, size=self._size(part.condition),
                    goal=self._goal(part.condition), goal_yaw=None)

    def success(self, condition: str) -> bool:
        part = self.current
        if part is None or part.body < 0:
            return super().success(condition)
        pose = object_pose(self.client, part.body)
        return rests_at(pose, size=self._size(part.condition), goal=self._goal(part.condition),
                        tolerance=self.tolerance)

    # -- snapshots ------------------------------------------------------------------------

    def snapshot(self) -> dict[str, Any]:
        """The bodies of the moment; on the line, the current part's condition and seed
        (what a teaching reset needs to place it) and the other parts on the belt."""
        if self._line is None:
            return super().snapshot()
        current = self.current
        bodies = [
            {"condition": part.condition, "current": part is current,
             **_body_state(self.client, part.body)}
            for part in self._line if part.body >= 0
        ]
        out: dict[str, Any] = {"bodies": bodies}
        if current is not None:
            out.update(condition=current.condition, seed=current.seed)
        return out

    def restore(self, snapshot: dict[str, Any]) -> None:
        """Put the bodies of ``snapshot`` back in teaching mode: a line's current part
        is the box (the world was reset with its condition and seed), the other parts
        come back beside it as they were (until the next reset)."""
        for entry in snapshot["bodies"]:
            if "name" in entry:
                super().restore({"bodies": [entry]})
            elif entry["current"]:
                _set_body_state(self.client, self.box, entry)
            else:
                body = self._part_body(entry["condition"])
                _set_body_state(self.client, body, entry)
                self._extras.append(body)

    # -- pieces ---------------------------------------------------------------------------

    def _feed(self, *, pocket: int) -> None:
        """The feeder's next part into ``pocket``, or to the overflow if it is full."""
        assert self._line is not None
        if self._fed >= len(self._line):
            return
        part = self._line[self._fed]
        self._fed += 1
        x = self.pick[0] + pocket * self.pitch
        for other in self._line:
            if other.body < 0 or not self._resting(other):
                continue
            if abs(object_pose(self.client, other.body).position[0] - x) < 0.5 * self.pitch:
                part.where = "lost"
                self.lost_at_feeder += 1
                return
        part.pocket = pocket
        part.body = self._part_body(part.condition)
        dxy, dyaw = jitter(np.random.default_rng(part.seed))
        height = self._size(part.condition)[2]
        xy = np.array([x, self.pick[1]]) + dxy
        self._set_pose(part.body, xy=xy, z=self.conveyor_top + 0.5 * height, yaw=dyaw)

    def _index(self, time: float) -> None:
        """Carry the parts on the belt on; at the end of the index, feed."""
        assert self._index_from is not None
        travelled = min(self.pitch, (time - self._index_from) * self.index_speed)
        done = travelled >= self.pitch - 1e-9
        for part, xy, yaw in self._moving:
            at = xy - np.array([travelled, 0.0])
            height = self._size(part.condition)[2]
            self._set_pose(part.body, xy=at, z=self.conveyor_top + 0.5 * height, yaw=yaw)
            if not done:
                pb.resetBaseVelocity(part.body, [-self.index_speed, 0, 0], [0, 0, 0],
                                     physicsClientId=self.client)
                continue
            part.pocket = round((at[0] - self.pick[0]) / self.pitch)
            part.where = "belt"
            if at[0] < self.belt_end:
                pb.removeBody(part.body, physicsClientId=self.client)
                part.body, part.where = -1, "lost"
        if done:
            self._index_from, self._moving = None, []
            self._feed(pocket=1)

    def _start_of(self, part: LinePart) -> tuple[LinePart, np.ndarray, float]:
        pose = object_pose(self.client, part.body)
        return part, pose.position[:2].copy(), pose.yaw

    def _on_belt(self, part: LinePart) -> bool:
        """Whether the belt carries ``part``: on it, resting, not touching the robot."""
        if part.where not in ("belt", "taken") or part.body < 0 or not self._resting(part):
            return False
        return not pb.getContactPoints(
            bodyA=part.body, bodyB=self.robot_body, physicsClientId=self.client
        )

    def _resting(self, part: LinePart) -> bool:
        if part.body < 0:
            return False
        pose = object_pose(self.client, part.body)
        height = self._size(part.condition)[2]
        low = abs(pose.position[2] - (self.conveyor_top + 0.5 * height)) < 0.01
        return low and abs(pose.position[1] - self.pick[1]) < 0.06 and pose.tilt < 0.2

    def _in_curtain(self, tcp: np.ndarray) -> bool:
        near = math.hypot(tcp[0] - self.pick[0], tcp[1] - self.pick[1]) <= self.curtain_radius
        return near and tcp[2] <= self.conveyor_top + self.curtain_height

    def _in_tray(self, pose: Any) -> bool:
        inside = np.all(np.abs(pose.position[:2] - self.tray) <= 0.5 * self.tray_size)
        return bool(inside) and pose.position[2] < self.tray_top + 0.1

    def _size(self, condition: str) -> np.ndarray:
        return np.array([self.depth, self.widths[condition.split("-")[0]], self.height])

    def _goal(self, condition: str) -> np.ndarray:
        spot = self.spots[condition.split("-")[0]]
        return np.array([spot[0], spot[1], self.storage_top])

    def _part_body(self, condition: str) -> int:
        return box(self.client, size=tuple(self._size(condition)),
                   position=(0.0, 0.0, 1.0), mass=self.masses[condition.split("-")[1]],
                   color=(0.85, 0.55, 0.2, 1.0))


def _body_state(client: int, body: int) -> dict[str, list[float]]:
    position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    linear, angular = pb.getBaseVelocity(body, physicsClientId=client)
    return {"position": list(position), "orientation": list(orientation),
            "linear": list(linear), "angular": list(angular)}


def _set_body_state(client: int, body: int, entry: dict[str, Any]) -> None:
    pb.resetBasePositionAndOrientation(body, entry["position"], entry["orientation"],
                                       physicsClientId=client)
    pb.resetBaseVelocity(body, entry["linear"], entry["angular"], physicsClientId=client)
