"""The simulated users: every parameter a user has, drawn from a named distribution.

Each user of a study draws a :class:`UserProfile` once, from :data:`POPULATION`; the same
user programs both tasks with every method (the paired design of Sect. 6.1). Each
parameter has a stream of its own (seeded by the user's seed and the parameter's name),
so adding a parameter changes no other. A study can fix a parameter for every user
(``StudyConfig.fixed``, e.g. the turn strategy in the ``turn`` sweep).

======================= ================================ ==========================================
parameter               distribution                     reasoning
======================= ================================ ==========================================
speed                   lognormal, median 1, sigma 0.2,  people guide a robot at their own pace;
                        within [0.6, 1.6]                speed is a positive factor, log-symmetric
pause_max               uniform 0.15-0.8 s               the longest pause between phases (a pause
                                                         is drawn from 0.05 s to it)
via_scale               uniform 0.5-4                    via points scatter 2-16 mm around the
                                                         demonstrator's (4 mm at 1)
approach_azimuth        uniform over the circle          no direction is preferred
approach_offset         uniform 0-6 cm                   0 comes straight down; 6 cm is a clearly
                                                         slanted final approach
approach_height         uniform 5-15 cm                  where the descent to the grasp starts
grasp_depth             uniform 3-12 mm                  below the top; the fingertips' clearance
                                                         above the table caps it for the 2 cm block
grasp_along             uniform -0.35..0.35              fraction of half the object's extent along
                                                         the finger pads: off-centre, never at the
                                                         end (the block must not slip)
turn                    uniform over lift, carry, place  when the block is turned (reorientation)
path                    uniform over direct, via-other   by way of the other target
                                                         (contact-sorting)
tremor                  uniform 0-0.8 mm RMS             8-12 Hz physiological tremor of a hand
                                                         guiding the arm; its inertia damps it
patience                uniform over 3..6 rounds         checking rounds a user runs at most,
                                                         within the common budget
belief                  sight, touch, lift, place:       when a UIP user believes the robot can
                        1/4 each                         tell the conditions apart, so presses
                                                         (:mod:`~cip_bt.study.perception`); no
                                                         data say what people believe: uniform,
                                                         the least informative choice. A study may
                                                         set the share of ``sight``
                                                         (``StudyConfig.sight_share``, the
                                                         uip-belief sweep); the other beliefs
                                                         share the rest equally
eye_azimuth             uniform -120..120 deg            where a user stands to watch, around the
                                                         workspace (:mod:`~cip_bt.study.sight`):
                                                         anywhere but behind the robot (180 deg)
eye_distance            uniform 0.9-1.4 m                a step back from the table's edge, which
                                                         lies 0.45-0.7 m from the workspace
eye_height              uniform 0.4-1 m                  above the table top: seated (about 0.45 m
                                                         above a 0.75 m table) to standing (0.95 m)
solution_demonstrations uniform over 2..4                how many times an SBP user demonstrates
                                                         each solution: several (the paper's SBP),
                                                         a handful at most; no data say how many
======================= ================================ ==========================================

The reaction time of each button press is drawn per press
(:data:`~cip_bt.study.perception.REACTION_TIME`). Nothing here depends on the task or the
method, and nothing carries a result the paper observed.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from cip_bt.sim.manner import PATHS, TURNS, Manner
from cip_bt.study.distributions import Choice, Distribution, LogNormal, Uniform, Weighted
from cip_bt.study.perception import BELIEFS
from cip_bt.study.sight import Viewpoint


def task_key(task: str) -> int:
    """A stable number for a task, to derive seeds from."""
    return zlib.crc32(task.encode()) % 1000


POPULATION: dict[str, Distribution] = {
    "speed": LogNormal(median=1.0, sigma=0.2, low=0.6, high=1.6),
    "pause_max": Uniform(0.15, 0.8),
    "via_scale": Uniform(0.5, 4.0),
    "approach_azimuth": Uniform(-math.pi, math.pi),
    "approach_offset": Uniform(0.0, 0.06),
    "approach_height": Uniform(0.05, 0.15),
    "grasp_depth": Uniform(0.003, 0.012),
    "grasp_along": Uniform(-0.35, 0.35),
    "turn": Choice(TURNS),
    "path": Choice(PATHS),
    "tremor": Uniform(0.0, 0.0008),
    "patience": Choice((3, 4, 5, 6)),
    "belief": Weighted(BELIEFS, (1 / len(BELIEFS),) * len(BELIEFS)),
    "eye_azimuth": Uniform(-2 * math.pi / 3, 2 * math.pi / 3),
    "eye_distance": Uniform(0.9, 1.4),
    "eye_height": Uniform(0.4, 1.0),
    "solution_demonstrations": Choice((2, 3, 4)),
}
"""The named distribution of every user parameter (the table in the module docs)."""


@dataclass(frozen=True)
class UserProfile:
    """One user's parameters, as drawn from :data:`POPULATION` (units in its table)."""

    speed: float
    pause_max: float
    via_scale: float
    approach_azimuth: float
    approach_offset: float
    approach_height: float
    grasp_depth: float
    grasp_along: float
    turn: str
    path: str
    tremor: float
    patience: int
    belief: str
    eye_azimuth: float
    eye_distance: float
    eye_height: float
    solution_demonstrations: int

    @classmethod
    def draw(
        cls,
        seed: int,
        *,
        fixed: Mapping[str, Any] | None = None,
        population: Mapping[str, Distribution] | None = None,
    ) -> UserProfile:
        """The profile of the user with ``seed``; ``fixed`` sets parameters for everyone,
        ``population`` draws some from other distributions than :data:`POPULATION`'s.

        Raises:
            ValueError: ``fixed`` or ``population`` names a parameter that does not exist.
        """
        fixed = dict(fixed or {})
        drawn = {**POPULATION, **(population or {})}
        unknown = sorted((set(fixed) | set(drawn)) - set(POPULATION))
        if unknown:
            raise ValueError(f"unknown user parameters {unknown}; valid: {', '.join(POPULATION)}")
        values: dict[str, Any] = {}  # str, int and float fields
        for name, distribution in drawn.items():
            rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
            values[name] = fixed[name] if name in fixed else distribution.draw(rng)
        return cls(**values)

    @property
    def viewpoint(self) -> Viewpoint:
        """Where the user watches from."""
        return Viewpoint(self.eye_azimuth, self.eye_distance, self.eye_height)

    def manner(self) -> Manner:
        """How this user demonstrates (the demonstrator's :class:`Manner`)."""
        return Manner(
            speed=self.speed,
            pauses=(0.05, self.pause_max),
            via_scale=self.via_scale,
            approach_azimuth=self.approach_azimuth,
            approach_offset=self.approach_offset,
            approach_height=self.approach_height,
            grasp_depth=self.grasp_depth,
            grasp_along=self.grasp_along,
            turn=self.turn,
            path=self.path,
            tremor=self.tremor,
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain values for results.json."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> UserProfile:
        """The profile of :meth:`to_dict`; ValueError names a missing field."""
        missing = [f.name for f in fields(cls) if f.name not in data]
        if missing:
            raise ValueError(f"a user profile needs {missing}; got {sorted(data)}")
        return cls(**{f.name: data[f.name] for f in fields(cls)})


@dataclass(frozen=True)
class SimulatedUser:
    """One simulated user of a study.

    Attributes:
        index: the user's number in the study, from 0.
        study_seed: the seed of the study.
        fixed: parameters set for every user, as (name, value) pairs.
        population: parameters drawn from other distributions than
            :data:`POPULATION`'s, as (name, distribution) pairs.
    """

    index: int
    study_seed: int
    fixed: tuple[tuple[str, Any], ...] = ()
    population: tuple[tuple[str, Distribution], ...] = ()

    @property
    def seed(self) -> int:
        """The user's own seed: their profile, demonstrations and presses."""
        return self.study_seed * 1000 + self.index

    @property
    def profile(self) -> UserProfile:
        """The user's parameters."""
        return UserProfile.draw(self.seed, fixed=dict(self.fixed), population=dict(self.population))

    def session_seed(self, task: str) -> int:
        """The placements of the user's sessions on ``task``; the same for every method."""
        return self.seed * 1000 + task_key(task)

    def press_rng(self, task: str, press: int) -> np.random.Generator:
        """The generator of the user's ``press``-th button press on ``task``."""
        return np.random.default_rng([self.seed, task_key(task), press])


def profiles_table(profiles: Sequence[UserProfile]) -> dict[str, dict[str, float]]:
    """Per numeric parameter, the min, median and max over ``profiles``."""
    out = {}
    for f in fields(UserProfile):
        values = [getattr(p, f.name) for p in profiles]
        if values and all(isinstance(v, (int, float)) for v in values):
            out[f.name] = {
                "min": float(np.min(values)),
                "median": float(np.median(values)),
                "max": float(np.max(values)),
            }
    return out
