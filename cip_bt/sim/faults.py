"""Faults injected into a simulated execution, each seeded, with its onset recorded.

A :class:`FaultSpec` (kind, magnitude, seed) makes a :class:`Fault`. Faults of the
world itself (:attr:`Fault.at_reset`: a heavier or lighter object, an object displaced
so that the grasp lands off centre) are applied by :meth:`Fault.prepare` right after
the reset; the others by :meth:`Fault.start` at the onset the caller chooses:

``push``
    An external force on the hand for :data:`PUSH_DURATION` s, horizontal, in a
    seeded direction; magnitude in N.
``slip``
    The fingers' grip weakens to ``1 - magnitude`` of the grasp force: the held object
    slips, or (magnitude 1) drops out of the fingers.
``obstacle``
    A static box of edge ``magnitude`` m appears where the hand will be
    :data:`OBSTACLE_LEAD` s later.
``mass``
    The object is ``magnitude`` times heavier, or (seeded) that many times lighter.
``off-centre``
    The object lies ``magnitude`` m from where it was placed, in a seeded horizontal
    direction.
``ft-drift``
    The wrist sensor's force reading drifts by ``magnitude`` N/s in a seeded direction,
    with white noise of a tenth of that (N) on every force and torque axis.
``unseen-colour``
    The object is of a colour never taught: its chromaticity lies ``magnitude`` from
    its own in a seeded direction, at the same brightness (a part from another batch).
    Only a camera sees it (:attr:`Fault.needs` the vision modality); it shows from the
    first frame.

:meth:`Fault.start` records the simulated time of the onset (:attr:`Fault.onset_time`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pybullet as pb

from cip_bt.sim.scene_base import box
from cip_bt.state import WRENCH

if TYPE_CHECKING:
    from cip_bt.sim.world import World

__all__ = [
    "FAULT_KINDS",
    "MAGNITUDES",
    "OBSTACLE_LEAD",
    "PUSH_DURATION",
    "UNITS",
    "Fault",
    "FaultSpec",
]

PUSH_DURATION = 1.0
"""How long a push lasts [s]: longer than e = 30 steps (0.6 s), or the monitor could not
see it whatever the threshold."""

OBSTACLE_LEAD = 0.5
"""How far ahead on the path an obstacle appears [s of the planned motion]."""

MAGNITUDES: dict[str, tuple[float, float, float]] = {
    "push": (10.0, 20.0, 40.0),
    "slip": (0.9, 0.97, 1.0),
    "obstacle": (0.02, 0.04, 0.06),
    "mass": (2.0, 4.0, 8.0),
    "off-centre": (0.01, 0.02, 0.03),
    "ft-drift": (2.0, 5.0, 10.0),
    "unseen-colour": (0.005, 0.02, 0.08),
}
"""Three magnitudes of each fault kind, smallest first."""

UNITS = {
    "push": "N",
    "slip": "of the grip lost",
    "obstacle": "m edge",
    "mass": "times",
    "off-centre": "m",
    "ft-drift": "N/s",
    "unseen-colour": "in chromaticity",
}
"""The unit of each kind's magnitude."""

FAULT_KINDS: tuple[str, ...] = tuple(MAGNITUDES)
"""The kinds of fault, in the order reports list them."""


@dataclass(frozen=True)
class FaultSpec:
    """What to inject: a kind, its magnitude and the seed of its random draws."""

    kind: str
    magnitude: float
    seed: int

    def __post_init__(self) -> None:
        if self.kind not in MAGNITUDES:
            raise ValueError(f"unknown fault kind {self.kind!r}; kinds: {', '.join(FAULT_KINDS)}")
        if not (math.isfinite(self.magnitude) and self.magnitude > 0):
            raise ValueError(f"a fault's magnitude must be finite and > 0, got {self.magnitude}")

    def make(self) -> Fault:
        """A fresh fault of this kind."""
        return _KINDS[self.kind](self)

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        return {"kind": self.kind, "magnitude": self.magnitude, "seed": self.seed}


class Fault:
    """One fault in one run: prepared after the reset, started at its onset.

    Attributes:
        spec: what it is.
        at_reset: True when the fault is part of the world from the start (applied by
            :meth:`prepare`); False when it begins at :meth:`start`.
        shows_at_once: for a fault of the world, True when a sensor sees it from the
            first tick (a colour), False when it shows once the object is held.
        needs: the modality a robot must sense for the fault to be seen at all (None:
            any robot); runs that lack it are not planned.
        onset_time: the simulated time [s] it began, or None before it did.
    """

    at_reset = False
    shows_at_once = False
    needs: str | None = None

    def __init__(self, spec: FaultSpec) -> None:
        self.spec = spec
        self.rng = np.random.default_rng(spec.seed)
        self.onset_time: float | None = None
        self.world: World | None = None

    def prepare(self, world: World) -> None:
        """Call right after ``world.reset``: a fault of the world applies itself here."""
        self.world = world

    def start(self, world: World, *, upcoming: np.ndarray) -> None:
        """Begin now; ``upcoming`` holds the planned hand positions of the next steps
        (M, 3), one per tick."""
        self.world = world
        self.onset_time = world.time
        self._begin(world, upcoming)

    def _begin(self, world: World, upcoming: np.ndarray) -> None:
        """What the kind does at its onset (nothing, for a fault of the world)."""
        return

    def before_step(self) -> None:
        """Act before one physics step (the robot calls it while the fault is injected)."""
        return

    def clear(self, world: World) -> None:
        """Remove what the fault added to the world (call after the run): a reset renews
        the scene's objects, not the bodies a fault made."""
        world.robot.injected = None

    def alter_sample(self, sample: np.ndarray, time: float) -> None:
        """Change the measured sample in place (the robot calls it after each tick)."""
        return


def _horizontal(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0.0, 2.0 * math.pi)
    return np.array([math.cos(angle), math.sin(angle), 0.0])


class _Push(Fault):
    def _begin(self, world: World, upcoming: np.ndarray) -> None:
        robot = world.robot
        self._force = (self.spec.magnitude * _horizontal(self.rng)).tolist()
        self._left = round(PUSH_DURATION / robot.config.time_step)
        self._link = robot.config.sensor_joint
        robot.injected = self

    def before_step(self) -> None:
        if self._left <= 0:
            return
        self._left -= 1
        robot = self.world.robot  # type: ignore[union-attr]
        where = pb.getLinkState(robot.body, self._link, physicsClientId=robot.client)[0]
        pb.applyExternalForce(
            robot.body,
            self._link,
            self._force,
            where,
            pb.WORLD_FRAME,
            physicsClientId=robot.client,
        )


class _Slip(Fault):
    def _begin(self, world: World, upcoming: np.ndarray) -> None:
        # The fingers keep their closing command (the gripper drives them again only
        # when the command changes), with less force: friction holds less.
        gripper = world.robot.gripper
        force = gripper.params.grasp_force * max(0.0, 1.0 - self.spec.magnitude)
        for joint in gripper.joints:
            pb.setJointMotorControl2(
                gripper.body,
                joint,
                pb.POSITION_CONTROL,
                targetPosition=0.0,
                force=force,
                maxVelocity=gripper.params.finger_speed,
                physicsClientId=world.client,
            )


class _Obstacle(Fault):
    def _begin(self, world: World, upcoming: np.ndarray) -> None:
        ahead = round(OBSTACLE_LEAD * (1.0 / world.period))
        where = np.asarray(upcoming)[min(ahead, len(upcoming) - 1)]
        edge = self.spec.magnitude
        self.body: int | None = box(
            world.client,
            size=(edge, edge, edge),
            position=(float(where[0]), float(where[1]), float(where[2])),
            mass=0.0,
            color=(0.8, 0.1, 0.1, 1.0),
        )

    def clear(self, world: World) -> None:
        super().clear(world)
        if getattr(self, "body", None) is not None:
            pb.removeBody(self.body, physicsClientId=world.client)
            self.body = None


class _Mass(Fault):
    at_reset = True

    def prepare(self, world: World) -> None:
        super().prepare(world)
        body = world.task().object_id
        mass = pb.getDynamicsInfo(body, -1, physicsClientId=world.client)[0]
        heavier = bool(self.rng.integers(2))
        factor = self.spec.magnitude if heavier else 1.0 / self.spec.magnitude
        self.factor = factor
        pb.changeDynamics(body, -1, mass=mass * factor, physicsClientId=world.client)


class _OffCentre(Fault):
    at_reset = True

    def prepare(self, world: World) -> None:
        super().prepare(world)
        body = world.task().object_id
        position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=world.client)
        moved = np.asarray(position) + self.spec.magnitude * _horizontal(self.rng)
        pb.resetBasePositionAndOrientation(
            body, moved.tolist(), orientation, physicsClientId=world.client
        )


class _FtDrift(Fault):
    def _begin(self, world: World, upcoming: np.ndarray) -> None:
        direction = self.rng.standard_normal(3)
        self._rate = self.spec.magnitude * direction / np.linalg.norm(direction)
        self._noise = self.spec.magnitude / 10.0
        world.robot.injected = self

    def alter_sample(self, sample: np.ndarray, time: float) -> None:
        elapsed = time - (self.onset_time or 0.0)
        wrench = sample[WRENCH]
        wrench[:3] += self._rate * elapsed
        wrench += self.rng.normal(0.0, self._noise, size=6)
        sample[WRENCH] = wrench


class _UnseenColour(Fault):
    at_reset = True
    shows_at_once = True
    needs = "vision"

    def prepare(self, world: World) -> None:
        super().prepare(world)
        body = world.task().object_id
        rgba = pb.getVisualShapeData(body, physicsClientId=world.client)[0][7]
        self.colour = shifted_colour(np.asarray(rgba[:3]), self.spec.magnitude, self.rng)
        pb.changeVisualShape(
            body, -1, rgbaColor=(*self.colour.tolist(), rgba[3]), physicsClientId=world.client
        )
        if world.camera is not None:
            world.camera.refresh()  # a part of that colour from the start


def shifted_colour(rgb: np.ndarray, distance: float, rng: np.random.Generator) -> np.ndarray:
    """A colour of the brightness (channel sum) of ``rgb`` whose chromaticity lies
    ``distance`` from its own in a direction drawn from ``rng``; directions that would
    leave the colours a surface can have are drawn again.

    Raises:
        ValueError: no direction found (a distance too large for this colour).
    """
    total = float(np.sum(rgb))
    chroma = np.asarray(rgb, dtype=np.float64) / total
    for _ in range(100):
        angle = rng.uniform(0.0, 2.0 * math.pi)
        cr, cg = chroma[:2] + distance * np.array([math.cos(angle), math.sin(angle)])
        new = total * np.array([cr, cg, 1.0 - cr - cg])
        if (new >= 0.0).all() and (new <= 1.0).all():
            return new
    raise ValueError(f"no colour lies {distance} in chromaticity from {rgb.tolist()}")


_KINDS: dict[str, type[Fault]] = {
    "push": _Push,
    "slip": _Slip,
    "obstacle": _Obstacle,
    "mass": _Mass,
    "off-centre": _OffCentre,
    "ft-drift": _FtDrift,
    "unseen-colour": _UnseenColour,
}
