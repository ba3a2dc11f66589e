"""Running the study: its jobs on a backend, with retries and progress; run_study.

:func:`run_campaign` hands the jobs to a :mod:`~cip_bt.study.backends` backend, the
longest first so that the workers finish together, runs a job again when its worker
died, and reports each finished job as a progress line. Results come back in the order
of the jobs, whatever the order they finished in: the same study seed gives the same
results, whatever the backend and the number of workers.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cip_bt.study.backends import Backend, WorkerDied, make_backend, run_all
from cip_bt.study.config import StudyConfig
from cip_bt.study.jobs import Job, jobs_for, run_program, study_world
from cip_bt.study.outputs import write_outputs
from cip_bt.study.population import demonstration_spread
from cip_bt.study.results import ProgramResult, StudyResult

__all__ = [
    "RETRIES",
    "Campaign",
    "Job",
    "campaign_summary",
    "executions_per_minute",
    "jobs_for",
    "run_campaign",
    "run_jobs",
    "run_program",
    "run_study",
    "study_world",
]

RETRIES = 2
"""How many times a job whose worker died runs again before the campaign gives up."""


@dataclass
class Campaign:
    """How a set of jobs ran: their results and the facts of the run.

    Attributes:
        programs: one result per job, in the order of the jobs.
        backend: the backend's name.
        workers: jobs that ran at once.
        retried: one record per job run again after its worker died (job index, user,
            task, method, attempt, reason).
        seconds: wall time.
    """

    programs: list[ProgramResult]
    backend: str
    workers: int
    retried: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """campaign.json: the facts of the run, without the results."""
        return {
            "backend": self.backend,
            "workers": self.workers,
            "jobs": len(self.programs),
            "retried": self.retried,
            "wall_time_s": self.seconds,
        }

    def summary(self) -> str:
        """One line: where the jobs ran, and which ran again (:func:`campaign_summary`)."""
        return campaign_summary(self.to_dict())

    def write(self, out: Path) -> None:
        """``out``/campaign.json."""
        out.mkdir(parents=True, exist_ok=True)
        (out / "campaign.json").write_text(json.dumps(self.to_dict(), indent=2) + "\n")


def campaign_summary(data: dict[str, Any]) -> str:
    """One line from campaign.json: where the jobs ran, and which ran again."""
    head = f"{data['jobs']} jobs on {data['backend']}, {data['workers']} at once"
    retried = data["retried"]
    if not retried:
        return f"{head}; none retried"
    again = "; ".join(
        f"user {r['user']} {r['task']} {r['method']} ({r['reason']})" for r in retried
    )
    return f"{head}; {len(retried)} retried after their worker died: {again}"


# Relative wall time of a job by task and method, from the per-program seconds of the
# default study (docs/study/results.json): CIP asks and is answered, so it runs longer.
# Only the order in which jobs start depends on it, never a result.
_COST = {
    ("contact-sorting", "CIP"): 1.35,
    ("reorientation", "CIP"): 1.2,
    ("contact-sorting", "SBP"): 0.9,
    ("reorientation", "SBP"): 0.85,
    ("contact-sorting", "UIP"): 0.9,
    ("reorientation", "UIP"): 0.75,
}


def expected_cost(job: Job) -> float:
    """A job's expected wall time relative to others (longer ones start first): about
    eight programming executions and demonstrations, then the evaluation's."""
    return _COST.get((job.task, job.method), 1.0) * (8 + 2 * job.config.executions)


def run_campaign(
    jobs: Sequence[Job],
    *,
    backend: Backend | None = None,
    progress: Callable[[str], None] | None = None,
    retries: int = RETRIES,
) -> Campaign:
    """Run ``jobs`` on ``backend`` (worker processes of this machine by default).

    Raises:
        RuntimeError: a job's worker died more than ``retries`` times.
    """
    backend = backend if backend is not None else make_backend("local")
    say = progress or (lambda text: None)
    started = time.perf_counter()
    retried: list[dict[str, Any]] = []
    finished = 0

    def done(index: int, result: ProgramResult) -> None:
        nonlocal finished
        finished += 1
        say(_line(finished, len(jobs), result))

    def retry(index: int, attempt: int, exc: WorkerDied) -> None:
        job = jobs[index]
        record = {"job": index, "user": job.user, "task": job.task}
        retried.append(record | {"method": job.method, "attempt": attempt, "reason": str(exc)})
        say(f"retrying {job.describe()}: {exc}")

    order = sorted(range(len(jobs)), key=lambda i: -expected_cost(jobs[i]))
    programs = run_all(
        jobs, backend=backend, retries=retries, order=order,
        describe=Job.describe, on_done=done, on_retry=retry,
    )
    return Campaign(
        programs=programs,
        backend=backend.name,
        workers=backend.workers,
        retried=retried,
        seconds=time.perf_counter() - started,
    )


def _line(done: int, total: int, result: ProgramResult) -> str:
    outcome = "success" if result.success else "failed"
    extra = f" ({result.error})" if result.error else ""
    return (
        f"[{done:3d}/{total}] user {result.user:2d} {result.task:16s} "
        f"{result.method}: {outcome}{extra} ({result.seconds:.0f} s)"
    )


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[ProgramResult]:
    """Run ``jobs`` on ``workers`` local processes (one per core by default); results in
    the order of ``jobs``."""
    backend = make_backend("local", workers=workers)
    return run_campaign(jobs, backend=backend, progress=progress).programs


def run_study(
    config: StudyConfig,
    *,
    out: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
    backend: Backend | None = None,
) -> StudyResult:
    """Run the study on ``backend`` (``config.workers`` local processes by default); with
    ``out``, write results.json, campaign.json, report.md, plots and graphs."""
    started = time.perf_counter()
    graphs = Path(out) / "graphs" if out is not None else None
    backend = backend if backend is not None else make_backend("local", workers=config.workers)
    campaign = run_campaign(jobs_for(config, graphs=graphs), backend=backend, progress=progress)
    users = [config.user(u).profile.to_dict() for u in range(config.users)]
    result = StudyResult(
        config=config,
        programs=campaign.programs,
        seconds=time.perf_counter() - started,
        users=users,
        population=demonstration_spread(campaign.programs),
        campaign=campaign,
    )
    if out is not None:
        campaign.write(Path(out))
        write_outputs(result, Path(out))
    return result


def executions_per_minute(programs: Iterable[ProgramResult], seconds: float) -> float:
    """Task executions (programming and evaluation) per minute of wall time."""
    runs = sum(p.runs for p in programs)
    return runs / seconds * 60.0 if seconds > 0 else math.nan
