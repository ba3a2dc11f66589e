"""What a study runs: the tasks, the methods, the common budget, and StudyConfig.

Every method's user gets the same :class:`Budget`: at most so many demonstrations and so
many programming executions, and the same stopping rule (``clean_rounds`` rounds in a
row in which every condition is visibly done: the scene's goal reached and the robot
never stopped). Each user also has a patience (a user parameter, the checking rounds
they run at most) within that budget. How each method spends it is its protocol
(:mod:`~cip_bt.study.programming`); ``protocol="paper"`` runs the paper's strict
protocols instead (SBP without checking, UIP with one press and no retry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from cip_bt.validation import check_scalar

if TYPE_CHECKING:
    from cip_bt.study.users import SimulatedUser

TASKS = ("reorientation", "contact-sorting")
"""Task 1 and task 2 of the paper (Sect. 6.4), as simulated scenes."""
METHODS = ("CIP", "SBP", "UIP")
"""The compared methods (Table 1)."""
SWEEP_NAMES = (
    "uip-press",
    "uip-belief",
    "sbp-timeout",
    "sbp-floor",
    "sbp-spacing",
    "turn",
    "cip-e",
    "cip-alpha",
)
"""Every sweep of :data:`~cip_bt.study.sweeps.SWEEPS` by name, for the modules below it."""
PROTOCOLS = ("equal", "paper")
"""``equal``: one budget and stopping rule for every method, each checking as its
protocol allows; ``paper``: CIP with one monitored execution of each other condition,
SBP without checking, UIP with one press and no retry."""


@dataclass(frozen=True)
class Budget:
    """The allowance every user has for one program, whatever the method.

    The demonstrations are as many as the executions: every programming execution may
    end in one (an answer to the robot, a press, a replaced solution), and an SBP user's
    first pool (up to 4 demonstrations of each of 2 solutions) leaves room to replace a
    solution. So the allowance binds CIP and UIP by their executions and patience alone.

    Attributes:
        demonstrations: demonstrations a user gives at most (initial ones included).
        executions: programming executions a user runs at most (checks, runs during
            which the robot asks, runs during which a UIP user presses).
        clean_rounds: a user stops after this many rounds in a row in which every
            condition was visibly done.
    """

    demonstrations: int = 12
    executions: int = 12
    clean_rounds: int = 2

    def __post_init__(self) -> None:
        for name in ("demonstrations", "executions", "clean_rounds"):
            if getattr(self, name) < 1:
                raise ValueError(f"Budget.{name} must be at least 1, got {getattr(self, name)}")


@dataclass(frozen=True)
class StudyConfig:
    """What to run.

    Attributes:
        users: how many simulated users.
        executions: evaluation executions per condition of every program.
        seed: seeds everything; the same seed gives the same results.
        workers: worker processes; one per core by default.
        tasks: the scenes to program.
        methods: the methods to compare.
        protocol: one of :data:`PROTOCOLS`.
        budget: the common allowance.
        threshold_floor: False encodes every action with Eq. 4's raw thresholds, no
            chi-square floor (the floors-off ablation).
        exclude_visited: SBP's pool leaves already executed solutions out of its
            entry-point search (not the paper's pool).
        sbp_noise_floor_scale: SBP's solutions are encoded with the default noise
            floor times this.
        spacing: contact-sorting's distance between its targets [m]; None: 14 cm.
        consecutive: e, the anomaly run length (Sect. 4.2), for every method.
        alpha: where CIP's decision state goes, t_alpha = t_thresh + alpha e (Eq. 5).
        press_offset: impose every UIP press at t_sense plus this [s] (the uip-press
            sweep); None: users press from what they see.
        sight_share: the share of users who believe the robot can tell the conditions
            apart as soon as they can see them (the uip-belief sweep), the other beliefs
            sharing the rest equally; None: every belief alike (1/4).
        sbp_timeout: how long [s] an SBP switch may take to reach its entry state (the
            sbp-timeout sweep); None: the duration of the solution it enters.
        fixed: user parameters set for every user, as (name, value) pairs.
    """

    users: int = 21
    executions: int = 5
    seed: int = 0
    workers: int | None = None
    tasks: tuple[str, ...] = TASKS
    methods: tuple[str, ...] = METHODS
    protocol: str = "equal"
    budget: Budget = field(default_factory=Budget)
    threshold_floor: bool = True
    exclude_visited: bool = False
    sbp_noise_floor_scale: float = 1.0
    spacing: float | None = None
    consecutive: int = 30
    alpha: float = 1.0 / 3.0
    press_offset: float | None = None
    sight_share: float | None = None
    sbp_timeout: float | None = None
    fixed: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        check_scalar(self.users, "users", int, min_val=1)
        check_scalar(self.executions, "executions", int, min_val=1)
        check_scalar(self.seed, "seed", int, min_val=0)
        if self.workers is not None:
            check_scalar(self.workers, "workers", int, min_val=1)
        unknown = sorted(set(self.methods) - set(METHODS))
        if unknown:
            raise ValueError(f"unknown methods {unknown}; valid: {', '.join(METHODS)}")
        from cip_bt.sim.scenes import SCENES  # the scenes load only when a study is set up

        unknown = sorted(set(self.tasks) - set(SCENES))
        if unknown:
            raise ValueError(f"unknown tasks {unknown}; valid: {', '.join(SCENES)}")
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"protocol must be one of {PROTOCOLS}, got {self.protocol!r}")
        if not (math.isfinite(self.sbp_noise_floor_scale) and self.sbp_noise_floor_scale > 0):
            raise ValueError(f"sbp_noise_floor_scale must be > 0, got {self.sbp_noise_floor_scale}")
        if self.consecutive < 1:
            raise ValueError(f"consecutive must be at least 1, got {self.consecutive}")
        if not 0.0 < self.alpha < 1.0:
            raise ValueError(f"alpha must be in (0, 1), got {self.alpha}")
        if self.sight_share is not None and not 0.0 <= self.sight_share <= 1.0:
            raise ValueError(f"sight_share must be in [0, 1], got {self.sight_share}")
        if self.sbp_timeout is not None and not self.sbp_timeout > 0:
            raise ValueError(f"sbp_timeout must be > 0, got {self.sbp_timeout}")
        from cip_bt.study.users import POPULATION

        unknown = sorted({name for name, _ in self.fixed} - set(POPULATION))
        if unknown:
            raise ValueError(f"unknown user parameters {unknown}; valid: {', '.join(POPULATION)}")

    def user(self, index: int) -> SimulatedUser:
        """The study's user ``index``: their seed, fixed parameters and distributions."""
        from cip_bt.study.distributions import Weighted
        from cip_bt.study.perception import BELIEFS
        from cip_bt.study.users import SimulatedUser

        population: tuple[tuple[str, Weighted], ...] = ()
        if self.sight_share is not None:
            rest = (1.0 - self.sight_share) / (len(BELIEFS) - 1)
            weights = tuple(self.sight_share if b == "sight" else rest for b in BELIEFS)
            population = (("belief", Weighted(BELIEFS, weights)),)
        return SimulatedUser(index, self.seed, fixed=self.fixed, population=population)

    def to_dict(self) -> dict[str, Any]:
        """Plain values for results.json."""
        from dataclasses import asdict

        out = asdict(self)
        out["fixed"] = [list(pair) for pair in self.fixed]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> StudyConfig:
        """The configuration of :meth:`to_dict`; keys it does not know are refused."""
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown study settings {unknown}")
        values = dict(data)
        for key in ("tasks", "methods"):
            if key in values:
                values[key] = tuple(values[key])
        if "fixed" in values:
            values["fixed"] = tuple(tuple(pair) for pair in values["fixed"])
        if isinstance(values.get("budget"), dict):
            values["budget"] = Budget(**values["budget"])
        return cls(**values)
