"""What a study found: one ProgramResult per program, and StudyResult, their analysis.

A :class:`StudyResult` gives the success rates with their 95 % Wilson intervals,
Cochran's Q and McNemar tests with Holm-adjusted p-values (Sect. 6.1.4), the distances of
decision states to the ground truth (Sect. 6.5.1), the effort per method and how often
the chi-square floor rather than Eq. 4 set a threshold; it also keeps each user's
parameters and the spread of their demonstrations. :meth:`StudyResult.to_dict` is
results.json and :meth:`StudyResult.from_dict` reads it back.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from cip_bt.records import plain
from cip_bt.study.config import StudyConfig
from cip_bt.study.statistics import cochrans_q, holm, mcnemar, wilson


@dataclass
class ProgramResult:
    """What one program did.

    Attributes:
        user, task, method: who programmed what how.
        success: every evaluation execution reached the goal.
        executions: the evaluation executions (condition, success, anomaly, path, and
            for SBP its switches in the dict form of
            :class:`~cip_bt.teaching.sbp.switches.Switch`).
        demonstrations: demonstrations the user gave.
        interactions: answers to the robot (CIP), button presses (UIP), none (SBP).
        programming_runs: executions during programming.
        decision_states: id, modality, split step and end-effector position of each.
        details: method-specific figures (UIP's presses).
        seconds: wall time of the program.
        error: why programming failed, if it did.
        rounds: the programming rounds the user ran, the executions used and why they
            stopped (:func:`~cip_bt.study.budget.checking_rounds`).
        thresholds: every action's thresholds, Eq. 4's raw value and the one used.
        environment: what the worker computed with
            (:func:`~cip_bt.study.machine.environment`).
        series: the first demonstration and its repetition (not in results.json; the
            study computes the spread of users' demonstrations from them).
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
    rounds: dict[str, Any] = field(default_factory=dict)
    thresholds: list[dict[str, Any]] = field(default_factory=list)
    environment: dict[str, Any] = field(default_factory=dict)
    series: dict[str, np.ndarray] = field(default_factory=dict, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """Plain values for results.json (without the series)."""
        return {
            **{f.name: getattr(self, f.name) for f in fields(self) if f.name != "series"},
            "runs": self.runs,
        }

    @property
    def runs(self) -> int:
        """All task executions of the program: programming and evaluation."""
        return self.programming_runs + len(self.executions)


def first_press(program: ProgramResult) -> dict[str, Any] | None:
    """The first press a UIP user made, or None."""
    made = [r for r in program.details.get("presses", []) if r.get("pressed")]
    return made[0] if made else None


def before_close(press: Mapping[str, Any]) -> bool:
    """Was the press before the fingers were seen to start closing?"""
    close = press.get("cue_ticks", {}).get("close")
    return close is None or press["tick"] < close


@dataclass
class StudyResult:
    """The outcome of a study: per-program results and the analysis.

    Attributes:
        config: what ran.
        programs: one result per (user, task, method).
        seconds: wall time.
        users: each user's parameters (:class:`~cip_bt.study.users.UserProfile` dicts).
        population: the spread of the users' demonstrations
            (:func:`~cip_bt.study.population.demonstration_spread`).
        campaign: how the jobs ran (a :class:`~cip_bt.study.runner.Campaign`: backend,
            workers, retried jobs); written to campaign.json, not part of results.json,
            which is the same whatever ran the jobs.
    """

    config: StudyConfig
    programs: list[ProgramResult]
    seconds: float
    users: list[dict[str, Any]] = field(default_factory=list)
    population: dict[str, Any] = field(default_factory=dict)
    campaign: Any = field(default=None, compare=False, repr=False)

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

    def successes(self) -> dict[str, dict[str, dict[str, Any]]]:
        """Per task, per method: successful programs, programs, rate and 95 % Wilson CI."""
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for task in self.config.tasks:
            x = self.outcomes(task)
            out[task] = {}
            for j, method in enumerate(self.config.methods):
                k, n = int(x[:, j].sum()), len(x)
                out[task][method] = {
                    "successes": k,
                    "programs": n,
                    "rate": k / n,
                    "ci95": list(wilson(k, n)),
                }
        return out

    def tests(self) -> dict[str, Any]:
        """Cochran's Q per task, and McNemar post-hoc tests between each pair of methods,
        their p-values Holm-adjusted over the pairs of the task."""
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
            for pair, adjusted in zip(pairs, holm([v["p"] for v in pairs.values()]), strict=True):
                pairs[pair]["p_holm"] = adjusted
            out[task] = {"cochran_q": q, "p": p, "mcnemar": pairs}
        return out

    def floor_decisions(self) -> dict[str, dict[str, dict[str, int]]]:
        """Per method and modality: thresholds, and how many the chi-square floor set.

        The floor decides when it lies above Eq. 4's raw value (the largest Mahalanobis
        distance of the training samples).
        """
        out: dict[str, dict[str, dict[str, int]]] = {}
        for program in self.programs:
            per = out.setdefault(program.method, {})
            for record in program.thresholds:
                for modality, raw in record["raw"].items():
                    entry = per.setdefault(modality, {"thresholds": 0, "floor": 0})
                    entry["thresholds"] += 1
                    entry["floor"] += int(record["used"][modality] > raw * (1 + 1e-12))
        return out

    def decision_state_errors(self) -> dict[str, Any]:
        """Distances of decision states to the ground truth (Sect. 6.5.1, Fig. 15).

        The ground truth of a task is where the robot could first sense its condition:
        the median hand position at t_sense of the UIP users' first presses (each
        measured on the placement the user watched). The paper takes the mean decision
        state of the successful programs; here UIP users who press late succeed with
        decision states anywhere after t_sense, which would pull such a mean along the
        task. Without UIP runs it is the paper's, over the successful CIP programs.
        """
        out: dict[str, Any] = {}
        for task in self.config.tasks:
            good = [
                r["t_sense_position"]
                for p in self.programs
                if p.task == task and p.method == "UIP"
                for r in p.details.get("presses", [])[:1]
                if r.get("t_sense_position")
            ]
            source = "t_sense"
            if not good:
                good = [
                    ds["position"]
                    for p in self.programs
                    if p.task == task and p.method == "CIP" and p.success
                    for ds in p.decision_states
                ]
                source = "successful CIP decision states"
            truth = np.median(good, axis=0) if source == "t_sense" and good else None
            if truth is None and good:
                truth = np.mean(good, axis=0)
            per_method = {}
            for method in ("CIP", "UIP"):
                if method in self.config.methods:
                    per_method[method] = self._distances(task, method, truth)
            out[task] = {
                "ground_truth": truth.tolist() if truth is not None else None,
                "from": source,
                "from_count": len(good),
                "methods": per_method,
            }
        return out

    def _distances(self, task: str, method: str, truth: np.ndarray | None) -> dict[str, Any]:
        """The decision states' distances [m] to ``truth``, with their mean and median."""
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
        return {
            "distances_m": distances,
            "mean_m": float(np.mean(distances)) if distances else None,
            "median_m": float(np.median(distances)) if distances else None,
        }

    def effort(self) -> dict[str, dict[str, dict[str, Any]]]:
        """Mean demonstrations, interactions and programming runs per task and method,
        and why the users stopped programming (counts)."""
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for task in self.config.tasks:
            out[task] = {}
            for method in self.config.methods:
                ps = [p for p in self.programs if p.task == task and p.method == method]
                stopped: dict[str, int] = {}
                for p in ps:
                    reason = p.rounds.get("stopped", "error" if p.error else "?")
                    stopped[reason] = stopped.get(reason, 0) + 1
                out[task][method] = {
                    "demonstrations": float(np.mean([p.demonstrations for p in ps])),
                    "interactions": float(np.mean([p.interactions for p in ps])),
                    "programming_runs": float(np.mean([p.programming_runs for p in ps])),
                    "stopped": dict(sorted(stopped.items())),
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
                "config": self.config.to_dict(),
                "success_rates": self.success_rates(),
                "successes": self.successes(),
                "tests": self.tests(),
                "decision_state_errors": self.decision_state_errors(),
                "effort": self.effort(),
                "floor_decisions": self.floor_decisions(),
                "users": self.users,
                "population": self.population,
                "wall_time_s": self.seconds,
                "executions_total": sum(p.runs for p in self.programs),
                **_shared_environments(
                    [
                        p.to_dict()
                        for p in sorted(self.programs, key=lambda p: (p.task, p.method, p.user))
                    ]
                ),
            }
        )

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> StudyResult:
        """The result :meth:`to_dict` wrote (results.json); the analysis is recomputed.

        ValueError names a missing part.
        """
        for key in ("config", "programs", "wall_time_s"):
            if key not in data:
                raise ValueError(f"study results need {key!r}; got {sorted(data)}")
        names = [f.name for f in fields(ProgramResult) if f.name != "series"]
        shared = list(data.get("environments", []))
        programs = [
            ProgramResult(**{k: p[k] for k in names if k in p}) for p in data["programs"]
        ]
        for program in programs:
            if isinstance(program.environment, int):
                program.environment = dict(shared[program.environment])
        programs.sort(key=lambda p: (p.user, p.task, p.method))
        return cls(
            config=StudyConfig.from_dict(dict(data["config"])),
            programs=programs,
            seconds=data["wall_time_s"],
            users=list(data.get("users", [])),
            population=dict(data.get("population", {})),
        )


def _shared_environments(programs: list[dict[str, Any]]) -> dict[str, Any]:
    """results.json keeps each distinct worker environment once, under ``environments``;
    a program names its own by its index there."""
    import json

    shared: list[dict[str, Any]] = []
    keys: list[str] = []
    for program in programs:
        key = json.dumps(program.get("environment", {}), sort_keys=True)
        if key not in keys:
            keys.append(key)
            shared.append(program.get("environment", {}))
        program["environment"] = keys.index(key)
    return {"environments": shared, "programs": programs}
