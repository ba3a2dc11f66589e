"""The study's CIP with an inbox in place of an attending user (``cip-bt study --cip-inbox``).

Each simulated user programs each task twice, within the same budget and stopping rule
(:mod:`~cip_bt.study.budget`): once with live CIP (the study's own protocol: the user
answers the robot at every anomaly) and once with **CIP-inbox**: the user gives the
first demonstration and walks away; in each round the robot runs every condition,
holding at an anomaly and keeping the question (:class:`~cip_bt.inbox.QuestionKeeper`,
with a snapshot of the world); at the end of the round the user comes back and answers
the inbox (:func:`~cip_bt.teaching.later.clear_inbox`: one answer per situation, the
world restored from the snapshot, each answered situation checked by running it
again). Both programs are evaluated alike (:func:`~cip_bt.study.programming.evaluate`).

The comparison says, per task and method, how many programs succeeded, and on average
how many answers (interactions) and demonstrations programming needed, with the
programming executions, and for CIP-inbox the questions asked and the check runs.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cip_bt.study.budget import BudgetedTeacher, checking_rounds, graph_session_options, rounds_for
from cip_bt.study.config import StudyConfig
from cip_bt.study.jobs import Job, run_program, study_world
from cip_bt.study.programming import evaluate, first_trials
from cip_bt.study.results import ProgramResult

if TYPE_CHECKING:
    from cip_bt.study.backends import Backend

METHOD = "CIP-inbox"
"""The variant's name beside the study's ``CIP``."""
COMPARED = ("CIP", METHOD)


def program_cip_inbox(world: Any, teacher: Any, user: Any, result: Any,
                      config: StudyConfig, conditions: list[str]) -> Any:
    """CIP-inbox's protocol (see the module); returns the session."""
    from cip_bt.inbox import Inbox, QuestionKeeper
    from cip_bt.sim.snapshot import take_snapshot
    from cip_bt.teaching import CipSession
    from cip_bt.teaching.later import clear_inbox

    session = CipSession(world, teacher, **graph_session_options(world, user, config))
    graph = session.teach(conditions[0])
    result.series = {conditions[0]: first_trials(graph.action("s1").model)}
    inbox = Inbox(graph.name)
    order = [*conditions[1:], conditions[0]]
    clearing = {"answers": 0, "checks": 0, "asked": 0}

    def run(condition: str) -> dict[str, Any]:
        assert session.tree is not None
        keeper = QuestionKeeper(inbox, session.tree, snapshot=lambda: take_snapshot(world))
        keeper.begin()
        execution = session.run(condition, learn=False, watch=keeper.after_tick)
        asked = keeper.finish(condition=condition)
        clearing["asked"] += asked is not None
        if condition == order[-1] and inbox.open():  # the user comes back at the round's end
            done = clear_inbox(session, inbox)
            clearing["answers"] += len(done.answers)
            clearing["checks"] += done.checks
        clean = execution.anomaly is None and execution.fault is None and execution.success
        return {"kind": "run", "clean": bool(clean), "success": bool(execution.success),
                "asked": asked.id if asked else None}

    result.rounds = checking_rounds(
        run, order, rounds=rounds_for(user, config, conditions),
        clean_rounds=config.budget.clean_rounds, executions=config.budget.executions,
    )
    result.programming_runs = result.rounds["executions"]
    result.interactions = clearing["answers"]
    result.details = dict(clearing, inbox=inbox.counts())
    return session


def run_inbox_program(job: Job) -> ProgramResult:
    """A job of the comparison: CIP-inbox programmed and evaluated here, CIP as the
    study runs it (:func:`~cip_bt.study.jobs.run_program`)."""
    if job.method != METHOD:
        return run_program(job)
    from cip_bt.teaching import ScriptedTeacher

    started = time.perf_counter()
    result = ProgramResult(user=job.user, task=job.task, method=job.method, success=False)
    user, config = job.simulated_user, job.config
    teacher = BudgetedTeacher(ScriptedTeacher(seed=user.seed, manner=user.profile.manner()),
                              limit=config.budget.demonstrations)
    with study_world(job.task, seed=job.session_seed, spacing=config.spacing) as world:
        conditions = list(world.conditions)
        try:
            session = program_cip_inbox(world, teacher, user, result, config, conditions)
        except Exception as exc:  # a failed programming step fails the program, not the run
            result.error = f"{type(exc).__name__}: {exc}"
            result.seconds = time.perf_counter() - started
            return result
        result.demonstrations = teacher.given
        result.decision_states = [n.to_dict() for n in session.graph.decisions]
        result.executions = evaluate(session, conditions, repeats=config.executions)
    result.success = all(e["success"] for e in result.executions)
    result.seconds = time.perf_counter() - started
    return result


@dataclass
class InboxComparison:
    """Live CIP against CIP-inbox, program by program.

    Attributes:
        config: the study's settings (users, tasks, budget, seed).
        programs: every program of both methods.
        seconds: wall time.
    """

    config: StudyConfig
    programs: list[ProgramResult] = field(default_factory=list)
    seconds: float = 0.0

    def figures(self) -> dict[str, dict[str, dict[str, float]]]:
        """Per task and method: programs, successes, and the means of answers,
        demonstrations, programming executions, questions asked and check runs."""
        out: dict[str, dict[str, dict[str, float]]] = {}
        for task in self.config.tasks:
            for method in COMPARED:
                mine = [p for p in self.programs if p.task == task and p.method == method]
                n = max(1, len(mine))
                out.setdefault(task, {})[method] = {
                    "programs": len(mine),
                    "successes": sum(p.success for p in mine),
                    "answers": sum(p.interactions for p in mine) / n,
                    "demonstrations": sum(p.demonstrations for p in mine) / n,
                    "programming_runs": sum(p.programming_runs for p in mine) / n,
                    "questions": sum(p.details.get("asked", 0) for p in mine) / n,
                    "checks": sum(p.details.get("checks", 0) for p in mine) / n,
                }
        return out

    def table(self) -> str:
        """The figures as text, the methods side by side."""
        rows = [("programs that succeed", "successes", "{:.0f}"),
                ("answers (mean)", "answers", "{:.1f}"),
                ("demonstrations (mean)", "demonstrations", "{:.1f}"),
                ("programming runs (mean)", "programming_runs", "{:.1f}"),
                ("questions kept (mean)", "questions", "{:.1f}"),
                ("check runs (mean)", "checks", "{:.1f}")]
        lines = []
        for task, methods in self.figures().items():
            lines.append(f"{task:28s}" + "".join(f"{m:>12s}" for m in methods))
            for label, key, shape in rows:
                values = [shape.format(methods[m][key]) for m in methods]
                if key == "successes":
                    values = [f"{v} of {methods[m]['programs']}" for v, m in
                              zip(values, methods, strict=True)]
                lines.append(f"  {label:26s}" + "".join(f"{v:>12s}" for v in values))
        return "\n".join(lines)


def run_inbox_comparison(
    config: StudyConfig,
    *,
    backend: Backend | None = None,
    progress: Callable[[str], None] | None = None,
    out: str | Path | None = None,
) -> InboxComparison:
    """Every user programs every task with live CIP and with CIP-inbox (see the module);
    with ``out``, ``inbox_variant.json`` holds the programs and the figures."""
    import json

    from cip_bt.atomic import write_atomically
    from cip_bt.records import plain
    from cip_bt.study.backends import make_backend
    from cip_bt.study.runner import run_campaign

    started = time.perf_counter()
    backend = backend or make_backend("local", workers=config.workers,
                                      program=run_inbox_program)
    jobs = [Job(user=u, task=t, method=m, config=config)
            for u in range(config.users) for t in config.tasks for m in COMPARED]
    campaign = run_campaign(jobs, backend=backend, progress=progress)
    comparison = InboxComparison(config, campaign.programs, time.perf_counter() - started)
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        document = {"config": config.to_dict(), "figures": comparison.figures(),
                    "programs": [p.to_dict() for p in comparison.programs],
                    "wall_time_s": comparison.seconds}
        write_atomically(folder / "inbox_variant.json",
                         (json.dumps(plain(document), indent=2) + "\n").encode())
    return comparison
