"""What a study runs: the tasks, the methods, how long CIP users teach, and StudyConfig."""

from __future__ import annotations

from dataclasses import dataclass

from cip_bt.validation import check_scalar

TASKS = ("reorientation", "contact-sorting")
"""Task 1 and task 2 of the paper (Sect. 6.4), as simulated scenes."""
METHODS = ("CIP", "SBP", "UIP")
"""The compared methods (Table 1)."""
CIP_ROUNDS = 6
"""At most this many rounds of both conditions while programming with CIP."""
CIP_CLEAN_ROUNDS = 2
"""CIP users stop teaching after this many rounds in a row without an anomaly."""


@dataclass(frozen=True)
class StudyConfig:
    """What to run.

    Attributes:
        users: how many simulated users.
        executions: executions per condition of every program.
        seed: seeds everything; the same seed gives the same results.
        workers: worker processes; one per core by default.
        tasks: the scenes to program.
        methods: the methods to compare.
    """

    users: int = 21
    executions: int = 5
    seed: int = 0
    workers: int | None = None
    tasks: tuple[str, ...] = TASKS
    methods: tuple[str, ...] = METHODS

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
