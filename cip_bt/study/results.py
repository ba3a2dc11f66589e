"""What a study found: one ProgramResult per program, and StudyResult, their analysis.

A :class:`StudyResult` gives the success rates, Cochran's Q and McNemar tests
(Sect. 6.1.4), the distances of decision states to the ground truth (Sect. 6.5.1) and the
effort per method; :meth:`StudyResult.to_dict` is results.json and
:meth:`StudyResult.from_dict` reads it back.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from cip_bt.records import plain
from cip_bt.study.config import StudyConfig
from cip_bt.study.statistics import cochrans_q, mcnemar


@dataclass
class ProgramResult:
    """What one program did.

    Attributes:
        user, task, method: who programmed what how.
        success: every evaluation execution reached the goal.
        executions: the evaluation executions (condition, success, anomaly, path, and
            for SBP its switches in :class:`~cip_bt.study.switches.Switch`'s dict form).
        demonstrations: demonstrations the user gave.
        interactions: answers to the robot (CIP), button presses (UIP), none (SBP).
        programming_runs: executions during programming.
        decision_states: id, modality, split step and end-effector position of each.
        details: method-specific figures (UIP's press).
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
                if method in self.config.methods:
                    per_method[method] = self._distances(task, method, truth)
            out[task] = {
                "ground_truth": truth.tolist() if truth is not None else None,
                "from_decision_states": len(good),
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

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> StudyResult:
        """The result :meth:`to_dict` wrote (results.json); the analysis is recomputed.

        ValueError names a missing part.
        """
        for key in ("config", "programs", "wall_time_s"):
            if key not in data:
                raise ValueError(f"study results need {key!r}; got {sorted(data)}")
        config = dict(data["config"])
        for key in ("tasks", "methods"):
            if key in config:
                config[key] = tuple(config[key])
        names = [f.name for f in fields(ProgramResult)]
        programs = [ProgramResult(**{k: p[k] for k in names if k in p}) for p in data["programs"]]
        programs.sort(key=lambda p: (p.user, p.task, p.method))
        return cls(config=StudyConfig(**config), programs=programs, seconds=data["wall_time_s"])
