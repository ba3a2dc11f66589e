"""The simulated user study of Sect. 6: CIP, SBP and UIP on Reorientation and Contact-sorting.

A population of simulated users (21 by default) programs both tasks with all three
methods within one budget (:mod:`~cip_bt.study.config`, :mod:`~cip_bt.study.programming`).
Each program is then executed on both conditions of its task several times (5 by
default) with fresh placements. A program succeeds when every execution reaches the task
goal, judged only by the scene's success check (the paper's binary metric, Sect. 6.5.1).

* :mod:`~cip_bt.study.config`: what to run (:class:`StudyConfig`, :class:`Budget`);
* :mod:`~cip_bt.study.users`, :mod:`~cip_bt.study.distributions`: every user parameter,
  drawn from a named distribution;
* :mod:`~cip_bt.study.perception`: what a UIP user sees, and when they press;
* :mod:`~cip_bt.study.budget`, :mod:`~cip_bt.study.programming`,
  :mod:`~cip_bt.study.pressing`: each method's protocol within the common budget, and
  the evaluation;
* :mod:`~cip_bt.study.jobs`: one job per program (:class:`Job`, :func:`run_program`);
  :mod:`~cip_bt.study.backends`: where jobs run (worker processes, a Ray cluster);
  :mod:`~cip_bt.study.runner`: a campaign of jobs, retries, progress (:func:`run_study`);
  :mod:`~cip_bt.study.sweeps`: one setting varied (:func:`run_sweep`);
* :mod:`~cip_bt.study.statistics`, :mod:`~cip_bt.study.results`,
  :mod:`~cip_bt.study.population`: the analysis;
* :mod:`~cip_bt.study.report` (with ``report_*``), :mod:`~cip_bt.study.plots`,
  :mod:`~cip_bt.study.outputs`: report.md, the figures, and the files a study writes.

The methods themselves (their sessions, SBP's pool and switches, UIP's split at a press)
are in :mod:`cip_bt.teaching`; the study simulates the people who use them.

Nothing is set per task or method, and no constant that runs a study carries a result
the paper observed: the paper's findings appear in the report, as the comparison.
"""

from cip_bt.study.backends import BACKENDS, Backend, WorkerDied, make_backend
from cip_bt.study.config import METHODS, PROTOCOLS, TASKS, Budget, StudyConfig
from cip_bt.study.jobs import Job, jobs_for, run_program
from cip_bt.study.outputs import rewrite_report, write_outputs
from cip_bt.study.perception import CUES, REACTION_TIME, ButtonPress, CueDetector
from cip_bt.study.report import folder_report, report
from cip_bt.study.results import ProgramResult, StudyResult
from cip_bt.study.runner import (
    Campaign,
    executions_per_minute,
    run_campaign,
    run_jobs,
    run_study,
)
from cip_bt.study.statistics import cochrans_q, mcnemar
from cip_bt.study.sweeps import SWEEPS, run_sweep
from cip_bt.study.users import POPULATION, SimulatedUser, UserProfile

__all__ = [
    "BACKENDS",
    "CUES",
    "POPULATION",
    "REACTION_TIME",
    "SWEEPS",
    "METHODS",
    "PROTOCOLS",
    "TASKS",
    "Backend",
    "Budget",
    "ButtonPress",
    "Campaign",
    "CueDetector",
    "Job",
    "ProgramResult",
    "SimulatedUser",
    "StudyConfig",
    "StudyResult",
    "UserProfile",
    "WorkerDied",
    "cochrans_q",
    "executions_per_minute",
    "folder_report",
    "jobs_for",
    "make_backend",
    "mcnemar",
    "report",
    "rewrite_report",
    "run_campaign",
    "run_jobs",
    "run_program",
    "run_study",
    "run_sweep",
    "write_outputs",
]
