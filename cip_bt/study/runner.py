"""Running the study: one Job per (user, task, method), on worker processes.

Every program runs in its own fresh world; the same study seed gives the same results,
whatever the number of workers.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from cip_bt.study.config import StudyConfig
from cip_bt.study.outputs import write_outputs
from cip_bt.study.population import demonstration_spread
from cip_bt.study.programming import evaluate, program
from cip_bt.study.results import ProgramResult, StudyResult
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
        return SimulatedUser(index=self.user, study_seed=self.config.seed, fixed=self.config.fixed)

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
    """Program ``job.task`` with ``job.method`` as user ``job.user``, then evaluate it."""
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


def _indexed(item: tuple[int, Job]) -> tuple[int, ProgramResult]:
    index, job = item
    return index, run_program(job)


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[ProgramResult]:
    """Run ``jobs`` on ``workers`` processes (one per core by default); results in the
    order of ``jobs``."""
    workers = workers or os.cpu_count() or 1
    say = progress or (lambda text: None)
    results: dict[int, ProgramResult] = {}

    def report(index: int, result: ProgramResult) -> None:
        results[index] = result
        outcome = "success" if result.success else "failed"
        extra = f" ({result.error})" if result.error else ""
        say(
            f"[{len(results):3d}/{len(jobs)}] user {result.user:2d} {result.task:16s} "
            f"{result.method}: {outcome}{extra} ({result.seconds:.0f} s)"
        )

    if workers == 1:
        for index, job in enumerate(jobs):
            report(index, run_program(job))
    else:
        # fork where there is one: workers start at once, and scripts need no main guard;
        # the parent holds no PyBullet connection for them to inherit.
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        with context.Pool(processes=workers) as pool:
            for index, result in pool.imap_unordered(_indexed, enumerate(jobs)):
                report(index, result)
    return [results[i] for i in range(len(jobs))]


def run_study(
    config: StudyConfig,
    *,
    out: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> StudyResult:
    """Run the study; with ``out``, write results.json, report.md, plots and graphs."""
    started = time.perf_counter()
    graphs = Path(out) / "graphs" if out is not None else None
    programs = run_jobs(jobs_for(config, graphs=graphs), workers=config.workers, progress=progress)
    users = [
        SimulatedUser(index=u, study_seed=config.seed, fixed=config.fixed).profile.to_dict()
        for u in range(config.users)
    ]
    result = StudyResult(
        config=config,
        programs=programs,
        seconds=time.perf_counter() - started,
        users=users,
        population=demonstration_spread(programs),
    )
    if out is not None:
        write_outputs(result, Path(out))
    return result


def executions_per_minute(programs: Iterable[ProgramResult], seconds: float) -> float:
    """Task executions (programming and evaluation) per minute of wall time."""
    runs = sum(p.runs for p in programs)
    return runs / seconds * 60.0 if seconds > 0 else math.nan
