"""The simulated user study of Sect. 6: CIP, SBP and UIP on Reorientation and Contact-sorting.

A population of simulated users (21 by default) programs both tasks with all three
methods. Users differ in their demonstrations (speed, pauses, via points: the scripted
demonstrator's seed) and, for UIP, in when they press the button. Each program is then
executed on both conditions of its task several times (5 by default) with fresh
placements. A program succeeds when every execution reaches the task goal, judged
only by the scene's success check (the paper's binary metric, Sect. 6.5.1).

How each method is programmed:

* **CIP**: the first demonstration on the nominal condition; then executions of both
  conditions, the user answering the robot at every anomaly, until
  :data:`CIP_CLEAN_ROUNDS` rounds in a row of both have no anomaly (at most
  :data:`CIP_ROUNDS` rounds): a user who has seen every condition go right twice in a
  row stops teaching.
* **SBP**: one demonstration (and robot repetition) per condition into the solution pool.
* **UIP**: the first demonstration; then one execution of the other condition during
  which the user presses the button, the decision state goes in there, and the user
  demonstrates the new action from there.

When UIP users press the button: relative to the first step at which the robot could
sense the new condition (``t_sense``, the t_thresh of the anomaly an unseen, monitored
execution raises), drawn per user from a seeded distribution modelled on the paper's
observation (Sect. 6.6.1): in task 1, 13 of 21 participants pressed before the gripper
had closed, in task 2, 16 of 21 before the robot could sense the occupied target. An
early user presses :data:`EARLY_PRESS` steps before ``t_sense``, a late one
:data:`LATE_PRESS` steps after it (uniform ranges).

Nothing here is tuned per task or method: every outcome comes from the mechanisms.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import time
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.records import plain

TASKS = ("reorientation", "contact-sorting")
"""Task 1 and task 2 of the paper (Sect. 6.4), as simulated scenes."""
METHODS = ("CIP", "SBP", "UIP")
"""The compared methods (Table 1)."""
EARLY_FRACTION = {"reorientation": 13 / 21, "contact-sorting": 16 / 21}
"""The share of users who press the UIP button before the robot can sense the change."""
EARLY_PRESS = (5, 75)
"""Steps before t_sense at which an early user presses (uniform, inclusive)."""
LATE_PRESS = (3, 20)
"""Steps after t_sense at which a late user presses (uniform, inclusive)."""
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
        if self.users < 1:
            raise ValueError(f"users must be at least 1, got {self.users}")
        if self.executions < 1:
            raise ValueError(f"executions must be at least 1, got {self.executions}")
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"workers must be at least 1, got {self.workers}")
        unknown = sorted(set(self.methods) - set(METHODS))
        if unknown:
            raise ValueError(f"unknown methods {unknown}; valid: {', '.join(METHODS)}")
        from cip_bt.sim.scenes import SCENES

        unknown = sorted(set(self.tasks) - set(SCENES))
        if unknown:
            raise ValueError(f"unknown tasks {unknown}; valid: {', '.join(SCENES)}")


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
    def user_seed(self) -> int:
        """The user's own seed: their demonstrations and their button press."""
        return self.study_seed * 1000 + self.user

    @property
    def task_key(self) -> int:
        """A stable number for the task, to derive seeds from."""
        return zlib.crc32(self.task.encode()) % 1000

    @property
    def session_seed(self) -> int:
        """The placements of a user's sessions on a task; the same for every method."""
        return self.user_seed * 1000 + self.task_key


@dataclass
class ProgramResult:
    """What one program did.

    Attributes:
        user, task, method: who programmed what how.
        success: every evaluation execution reached the goal.
        executions: the evaluation executions (condition, success, anomaly, path, ...).
        demonstrations: demonstrations the user gave.
        interactions: answers to the robot (CIP), button presses (UIP), none (SBP).
        programming_runs: executions during programming.
        decision_states: id, modality, split step and end-effector position of each.
        details: method-specific figures (UIP's press, SBP's switches).
        seconds: wall time of the program.
        error: why programming stopped early, if it did.
    """

    user: int
    task: str
    method: str
    success: bool
    executions: list[dict[str, Any]] = field(default_factory=list)
    demonstrations: int = 0
    interactions: int = 0
    programming_runs: int = 0
    decision_states: list[dict[str, Any]] = field(default_factory=list)
    details: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    error: str = ""

    @property
    def runs(self) -> int:
        """All task executions of the program: programming and evaluation."""
        return self.programming_runs + len(self.executions)


def press_step(job: Job, t_sense: int, n_steps: int) -> tuple[int, bool]:
    """When a UIP user presses the button, and whether it is early (before t_sense)."""
    rng = np.random.default_rng([job.user_seed, job.task_key])
    early = bool(rng.random() < EARLY_FRACTION.get(job.task, 0.5))
    if early:
        step = t_sense - int(rng.integers(EARLY_PRESS[0], EARLY_PRESS[1] + 1))
    else:
        step = t_sense + int(rng.integers(LATE_PRESS[0], LATE_PRESS[1] + 1))
    return int(min(max(step, 10), n_steps - 10)), early


def run_program(job: Job) -> ProgramResult:
    """Program ``job.task`` with ``job.method`` as user ``job.user``, then evaluate it."""
    from cip_bt.sim import make_world
    from cip_bt.teaching import ScriptedTeacher

    started = time.perf_counter()
    result = ProgramResult(user=job.user, task=job.task, method=job.method, success=False)
    with make_world(job.task, seed=job.session_seed) as world:
        conditions = list(world.conditions)
        teacher = ScriptedTeacher(seed=job.user_seed)
        try:
            session = _program(job, world, teacher, conditions, result)
        except Exception as exc:  # a failed programming step fails the program, not the study
            result.error = f"{type(exc).__name__}: {exc}"
            result.seconds = time.perf_counter() - started
            return result
        evaluation = session.evaluate(conditions, repeats=job.executions)
    result.executions = [_execution_summary(e) for e in evaluation]
    result.success = all(e.success for e in evaluation)
    result.seconds = time.perf_counter() - started
    return result


def _program(job, world, teacher, conditions, result):
    from cip_bt.teaching import CipSession
    from cip_bt.teaching.cip import SessionError
    from cip_bt.teaching.sbp import SbpSession
    from cip_bt.teaching.uip import UipSession

    nominal, other = conditions[0], conditions[1:]
    if job.method == "SBP":
        session = SbpSession(world, teacher, seed=job.session_seed)
        session.program(conditions)
        result.demonstrations = session.log.count("demonstration")
        return session
    if job.method == "CIP":
        session = CipSession(world, teacher, seed=job.session_seed)
        session.teach(nominal)
        try:
            session.teach_until_clean(
                [*other, nominal], max_rounds=CIP_ROUNDS, clean_rounds=CIP_CLEAN_ROUNDS
            )
        except SessionError as exc:
            result.error = str(exc)
        result.interactions = session.log.count("choice")
    else:
        session = UipSession(world, teacher, seed=job.session_seed)
        session.teach(nominal)
        action = session.graph.action("s1")
        t_sense = session.sense_step(other[0])
        sensed = t_sense is not None
        if t_sense is None:  # nothing to sense: the user's timing has no reference
            t_sense = action.n_steps // 2
        step, early = press_step(job, t_sense, action.n_steps)
        session.press(other[0], step)
        result.interactions = 1
        result.details = {"t_sense": t_sense, "sensed": sensed, "press": step, "early": early}
    result.demonstrations = session.log.count("demonstration")
    result.programming_runs = session.log.count("run")
    result.decision_states = [n.to_dict() for n in session.graph.decisions]
    if job.save_graph:
        session.graph.save(Path(job.save_graph))
    return session


def _execution_summary(execution) -> dict[str, Any]:
    out = {
        "condition": execution.condition,
        "success": bool(execution.success),
        "anomaly": execution.anomaly.modality if execution.anomaly else None,
        "path": execution.path,
    }
    out.update(execution.details)
    return out


# -- statistics (Sect. 6.1.4) -------------------------------------------------------------


def cochrans_q(outcomes: np.ndarray) -> tuple[float, float]:
    """Cochran's Q test on binary outcomes, users x methods; returns (Q, p).

    Q = (k - 1) (k sum_j C_j^2 - N^2) / (k N - sum_i R_i^2) with column totals C_j, row
    totals R_i and grand total N; chi-square with k - 1 degrees of freedom. When every
    user has the same outcome under every method, Q is undefined; (0, 1) is returned.
    """
    from scipy.stats import chi2

    x = np.asarray(outcomes, dtype=float)
    k = x.shape[1]
    rows, cols, total = x.sum(axis=1), x.sum(axis=0), x.sum()
    denominator = k * total - (rows**2).sum()
    if denominator == 0:
        return 0.0, 1.0
    q = (k - 1) * (k * (cols**2).sum() - total**2) / denominator
    return float(q), float(chi2.sf(q, k - 1))


def mcnemar(a: np.ndarray, b: np.ndarray) -> tuple[int, int, float]:
    """Exact McNemar test of paired binary outcomes.

    Returns the counts of users successful only with ``a`` and only with ``b``, and the
    two-sided exact binomial p-value on those discordant pairs.
    """
    from scipy.stats import binomtest

    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    only_a, only_b = int((a & ~b).sum()), int((~a & b).sum())
    n = only_a + only_b
    p = 1.0 if n == 0 else float(binomtest(only_a, n, 0.5).pvalue)
    return only_a, only_b, p


# -- the study -------------------------------------------------------------------------


@dataclass
class StudyResult:
    """The outcome of a study: per-program results and the analysis."""

    config: StudyConfig
    programs: list[ProgramResult]
    seconds: float

    def outcomes(self, task: str) -> np.ndarray:
        """Binary success, users x methods, for ``task``."""
        index = {(p.user, p.method): p.success for p in self.programs if p.task == task}
        return np.array(
            [[index[(u, m)] for m in self.config.methods] for u in range(self.config.users)]
        )

    def success_rates(self) -> dict[str, dict[str, float]]:
        """Per task, per method, the share of successful programs."""
        return {
            task: dict(
                zip(self.config.methods, self.outcomes(task).mean(axis=0).tolist(), strict=True)
            )
            for task in self.config.tasks
        }

    def tests(self) -> dict[str, Any]:
        """Cochran's Q per task, and McNemar post-hoc tests between each pair of methods."""
        out: dict[str, Any] = {}
        methods = self.config.methods
        for task in self.config.tasks:
            x = self.outcomes(task)
            q, p = cochrans_q(x) if len(methods) > 1 else (0.0, 1.0)
            pairs = {}
            for i in range(len(methods)):
                for j in range(i + 1, len(methods)):
                    only_a, only_b, pm = mcnemar(x[:, i], x[:, j])
                    pairs[f"{methods[i]} vs {methods[j]}"] = {
                        f"only {methods[i]}": only_a,
                        f"only {methods[j]}": only_b,
                        "p": pm,
                    }
            out[task] = {"cochran_q": q, "p": p, "mcnemar": pairs}
        return out

    def decision_state_errors(self) -> dict[str, Any]:
        """Distances of decision states to the ground truth (Sect. 6.5.1, Fig. 15).

        The ground truth of a task is the mean end-effector position of the decision
        states of all successful CIP and UIP programs.
        """
        out: dict[str, Any] = {}
        for task in self.config.tasks:
            good = [
                ds["position"]
                for p in self.programs
                if p.task == task and p.method in ("CIP", "UIP") and p.success
                for ds in p.decision_states
            ]
            truth = np.mean(good, axis=0) if good else None
            per_method = {}
            for method in ("CIP", "UIP"):
                if method not in self.config.methods:
                    continue
                distances = (
                    [
                        float(np.linalg.norm(np.array(ds["position"]) - truth))
                        for p in self.programs
                        if p.task == task and p.method == method
                        for ds in p.decision_states
                    ]
                    if truth is not None
                    else []
                )
                per_method[method] = {
                    "distances_m": distances,
                    "mean_m": float(np.mean(distances)) if distances else None,
                    "median_m": float(np.median(distances)) if distances else None,
                }
            out[task] = {
                "ground_truth": truth.tolist() if truth is not None else None,
                "from_decision_states": len(good),
                "methods": per_method,
            }
        return out

    def effort(self) -> dict[str, dict[str, dict[str, float]]]:
        """Mean demonstrations, interactions and programming runs per task and method."""
        out: dict[str, dict[str, dict[str, float]]] = {}
        for task in self.config.tasks:
            out[task] = {}
            for method in self.config.methods:
                ps = [p for p in self.programs if p.task == task and p.method == method]
                out[task][method] = {
                    "demonstrations": float(np.mean([p.demonstrations for p in ps])),
                    "interactions": float(np.mean([p.interactions for p in ps])),
                    "programming_runs": float(np.mean([p.programming_runs for p in ps])),
                }
        return out

    def table(self) -> str:
        """The success-rate table as text."""
        rates = self.success_rates()
        head = f"{'success rate':22s}" + "".join(f"{m:>8s}" for m in self.config.methods)
        lines = [head]
        for task in self.config.tasks:
            lines.append(
                f"{task:22s}"
                + "".join(f"{100 * rates[task][m]:7.0f}%" for m in self.config.methods)
            )
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """Everything for results.json."""
        return plain(
            {
                "config": asdict(self.config),
                "success_rates": self.success_rates(),
                "tests": self.tests(),
                "decision_state_errors": self.decision_state_errors(),
                "effort": self.effort(),
                "wall_time_s": self.seconds,
                "executions_total": sum(p.runs for p in self.programs),
                "programs": [
                    {**asdict(p), "runs": p.runs}
                    for p in sorted(self.programs, key=lambda p: (p.task, p.method, p.user))
                ],
            }
        )


def jobs_for(config: StudyConfig, *, graphs: Path | None = None) -> list[Job]:
    """Every (user, task, method) program of the study."""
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


def write_outputs(result: StudyResult, out: Path) -> None:
    """results.json, report.md and the plots (like Figs. 14 and 15) into ``out``."""
    from cip_bt.study_report import plot_decision_states, plot_success, report

    out.mkdir(parents=True, exist_ok=True)
    data = result.to_dict()
    (out / "results.json").write_text(json.dumps(data, indent=2) + "\n")
    plot_success(result, out / "success_rates.png")
    plot_decision_states(result, out / "decision_states.png")
    (out / "report.md").write_text(report(result, data))


def executions_per_minute(programs: Iterable[ProgramResult], seconds: float) -> float:
    """Task executions (programming and evaluation) per minute of wall time."""
    runs = sum(p.runs for p in programs)
    return runs / seconds * 60.0 if seconds > 0 else math.nan
