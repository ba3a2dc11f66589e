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

from cip_bt.study.config import StudyConfig
from cip_bt.study.outputs import write_outputs
from cip_bt.study.programming import evaluate, program
from cip_bt.study.results import ProgramResult, StudyResult
from cip_bt.study.users import SimulatedUser, task_key


@dataclass(frozen=True)
class Job:
    """One program: a user programs a task with a method, then it is evaluated."""

    user: int
    task: str
    method: str
    executions: int
    study_seed: int
    save_graph: str | None = None

    @property
    def simulated_user(self) -> SimulatedUser:
        """The user who programs."""
        return SimulatedUser(index=self.user, study_seed=self.study_seed)

    @property
    def user_seed(self) -> int:
        """The user's own seed: their demonstrations and their button press."""
        return self.simulated_user.seed

    @property
    def task_key(self) -> int:
        """A stable number for the task, to derive seeds from."""
        return task_key(self.task)

    @property
    def session_seed(self) -> int:
        """The placements of a user's sessions on a task; the same for every method."""
        return self.simulated_user.session_seed(self.task)


def run_program(job: Job) -> ProgramResult:
    """Program ``job.task`` with ``job.method`` as user ``job.user``, then evaluate it."""
    from cip_bt.sim import make_world

    started = time.perf_counter()
    result = ProgramResult(user=job.user, task=job.task, method=job.method, success=False)
    save_graph = Path(job.save_graph) if job.save_graph else None
    with make_world(job.task, seed=job.session_seed) as world:
        conditions = list(world.conditions)
        try:
            session = program(
                job.method, job.task, world, job.simulated_user, result, save_graph=save_graph
            )
        except Exception as exc:  # a failed programming step fails the program, not the study
            result.error = f"{type(exc).__name__}: {exc}"
            result.seconds = time.perf_counter() - started
            return result
        result.executions = evaluate(session, conditions, repeats=job.executions)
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
            executions=config.executions,
            study_seed=config.seed,
            save_graph=str(graphs / t / f"user{u:02d}") if graphs and m == "CIP" else None,
        )
        for u in range(config.users)
        for t in config.tasks
        for m in config.methods
    ]


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[ProgramResult]:
    """Run ``jobs`` on ``workers`` processes (one per core by default)."""
    workers = workers or os.cpu_count() or 1
    say = progress or (lambda text: None)
    results: list[ProgramResult] = []

    def report(result: ProgramResult) -> None:
        results.append(result)
        outcome = "success" if result.success else "failed"
        extra = f" ({result.error})" if result.error else ""
        say(
            f"[{len(results):3d}/{len(jobs)}] user {result.user:2d} {result.task:16s} "
            f"{result.method}: {outcome}{extra} ({result.seconds:.0f} s)"
        )

    if workers == 1:
        for job in jobs:
            report(run_program(job))
    else:
        # fork where there is one: workers start at once, and scripts need no main guard;
        # the parent holds no PyBullet connection for them to inherit.
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        with context.Pool(processes=workers) as pool:
            for result in pool.imap_unordered(run_program, jobs):
                report(result)
    return sorted(results, key=lambda p: (p.user, p.task, p.method))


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
    result = StudyResult(config=config, programs=programs, seconds=time.perf_counter() - started)
    if out is not None:
        write_outputs(result, Path(out))
    return result


def executions_per_minute(programs: Iterable[ProgramResult], seconds: float) -> float:
    """Task executions (programming and evaluation) per minute of wall time."""
    runs = sum(p.runs for p in programs)
    return runs / seconds * 60.0 if seconds > 0 else math.nan
