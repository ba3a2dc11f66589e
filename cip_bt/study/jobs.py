"""A study's unit of work: one Job per (user, task, method), and run_program, which runs it.

Every program runs in its own fresh world, seeded from the study seed, the user and the
task alone, with its BLAS and OpenMP threads pinned (:func:`~cip_bt.study.machine.pinned`);
so a job gives the same result on whichever worker or process it runs, and in whatever
order. What it computed with is recorded with its result
(:func:`~cip_bt.study.machine.environment`): another machine may round otherwise.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from cip_bt.study.config import StudyConfig
from cip_bt.study.machine import environment, pinned
from cip_bt.study.programming import evaluate, program
from cip_bt.study.results import ProgramResult
from cip_bt.study.users import SimulatedUser, task_key

if TYPE_CHECKING:
    from cip_bt.sim import World


@dataclass(frozen=True)
class Job:
    """One program: a user programs a task with a method, then it is evaluated."""

    user: int
    task: str
    method: str
    config: StudyConfig
    save_graph: str | None = None

    @property
    def simulated_user(self) -> SimulatedUser:
        """The user who programs."""
        return self.config.user(self.user)

    @property
    def user_seed(self) -> int:
        """The user's own seed: their parameters, demonstrations and button presses."""
        return self.simulated_user.seed

    @property
    def task_key(self) -> int:
        """A stable number for the task, to derive seeds from."""
        return task_key(self.task)

    @property
    def session_seed(self) -> int:
        """The placements of a user's sessions on a task; the same for every method."""
        return self.simulated_user.session_seed(self.task)

    def describe(self) -> str:
        """``user  3 reorientation    CIP``, as the progress lines name a job."""
        return f"user {self.user:2d} {self.task:16s} {self.method}"


def study_world(task: str, *, seed: int, spacing: float | None = None) -> World:
    """The world of ``task``; contact-sorting with its targets ``spacing`` apart if given."""
    from cip_bt.sim import make_world
    from cip_bt.sim.config import DEFAULT_ROBOT, load_robot_config
    from cip_bt.sim.scenes import ContactSorting
    from cip_bt.sim.world import World

    if spacing is None or task != ContactSorting.name:
        return make_world(task, seed=seed)
    scene = ContactSorting(spacing=spacing)
    config = load_robot_config(DEFAULT_ROBOT)
    return World(scene, condition=scene.conditions[0], seed=seed, gui=False, config=config)


def run_program(job: Job) -> ProgramResult:
    """Program ``job.task`` with ``job.method`` as user ``job.user``, then evaluate it;
    with pinned threads, its environment recorded."""
    with pinned():
        result = _run_program(job)
        result.environment = environment()  # at the end: every library is loaded then
    return result


def _run_program(job: Job) -> ProgramResult:
    started = time.perf_counter()
    result = ProgramResult(user=job.user, task=job.task, method=job.method, success=False)
    save_graph = Path(job.save_graph) if job.save_graph else None
    config = job.config
    with study_world(job.task, seed=job.session_seed, spacing=config.spacing) as world:
        conditions = list(world.conditions)
        try:
            session = program(
                job.method,
                job.task,
                world,
                job.simulated_user,
                result,
                config,
                save_graph=save_graph,
            )
        except Exception as exc:  # a failed programming step fails the program, not the study
            result.error = f"{type(exc).__name__}: {exc}"
            result.seconds = time.perf_counter() - started
            return result
        result.executions = evaluate(session, conditions, repeats=config.executions)
    result.success = all(e["success"] for e in result.executions)
    result.seconds = time.perf_counter() - started
    return result


def jobs_for(config: StudyConfig, *, graphs: Path | None = None) -> list[Job]:
    """Every (user, task, method) program of the study; CIP graphs are saved in ``graphs``."""
    return [
        Job(
            user=u,
            task=t,
            method=m,
            config=config,
            save_graph=str(graphs / t / f"user{u:02d}") if graphs and m == "CIP" else None,
        )
        for u in range(config.users)
        for t in config.tasks
        for m in config.methods
    ]
