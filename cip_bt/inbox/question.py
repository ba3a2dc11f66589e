"""A question kept in the inbox: an anomaly nobody answered at once, with all it takes to
answer it later.

When the robot stops at an anomaly and nobody is there to answer, its question is kept
as a :class:`Question`: where it stopped (the action, t_thresh, t_anomaly, t_alpha, the
modality and D/epsilon of every modality), the graph revision it was asked at, every
sample the run measured up to the anomaly (from the task's first tick, so that the run
can be replayed through a graph edited since: :mod:`cip_bt.inbox.replay`), the
per-step D/epsilon of the anomalous action, what the robot did meanwhile (the policy,
and the samples it measured after the anomaly), and in simulation a snapshot of the
world at the anomaly (:mod:`cip_bt.sim.snapshot`) to restore before answering.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from cip_bt.learning import ActionModel
from cip_bt.learning.distance import distances
from cip_bt.records import AnomalyRecord, plain

STATUSES = ("open", "answered", "dismissed")
"""A question is open until answered (by its own answer or one given to its group) or
dismissed (its situation is no longer unknown, or a person says so)."""


@dataclass(frozen=True)
class Question:
    """An anomaly kept to be answered later (see the module).

    Attributes:
        id: unique in its inbox (``q1``, ``q2``, ...).
        revision: the graph's revision when the robot asked.
        action: the action whose monitor fired.
        t_thresh: the first step over threshold of the run that fired.
        t_anomaly: the step it fired at (the robot stopped).
        t_alpha: where a decision state would go (Eq. 5).
        modality: the modality that fired.
        ratios: D/epsilon of every modality at ``t_anomaly``.
        start: which start of the action in its run (1 unless a loop ran it again).
        samples: every sample the run measured, from its first tick to the anomaly,
            (K + 1, 15); the action's own are the last ``t_anomaly + 1``.
        after: the samples measured after the anomaly while a policy moved the robot,
            (M, 15); empty when it held.
        ratio_series: D/epsilon per modality of the action's samples, (t_anomaly + 1,
            number of modalities), columns in the order of ``ratios``.
        policy: what the robot did while the question waited: ``hold``, ``retreat``
            or ``reject``.
        asked: when it was asked [s], on the clock of the run's host (a shift's time).
        snapshot: a simulated world at the anomaly, as plain values, or None.
        context: what else the host knows, as plain values (scene, part, condition).
        status: one of :data:`STATUSES`.
        answer: how it was closed, as plain values (choice, revision, by, reason), or
            None while open.
    """

    id: str
    revision: int
    action: str
    t_thresh: int
    t_anomaly: int
    t_alpha: int
    modality: str
    ratios: dict[str, float]
    start: int
    samples: np.ndarray = field(repr=False)
    after: np.ndarray = field(repr=False)
    ratio_series: np.ndarray = field(repr=False)
    policy: str = "hold"
    asked: float = 0.0
    snapshot: dict[str, Any] | None = field(default=None, repr=False)
    context: dict[str, Any] = field(default_factory=dict)
    status: str = "open"
    answer: dict[str, Any] | None = None

    @property
    def action_start(self) -> int:
        """The index in :attr:`samples` where the anomalous action started."""
        return len(self.samples) - (self.t_anomaly + 1)

    @property
    def is_open(self) -> bool:
        """Whether it waits for an answer."""
        return self.status == "open"

    def anomaly(self) -> AnomalyRecord:
        """The anomaly as the guard published it (at the question's revision)."""
        return AnomalyRecord(
            action=self.action,
            t_thresh=self.t_thresh,
            t_anomaly=self.t_anomaly,
            t_alpha=self.t_alpha,
            modality=self.modality,
            ratios=dict(self.ratios),
            measurements=self.samples[self.action_start :].copy(),
        )

    def closed(self, status: str, **answer: Any) -> Question:
        """This question answered or dismissed, with how (plain values)."""
        if status not in STATUSES or status == "open":
            raise ValueError(f"status must be answered or dismissed, got {status!r}")
        return replace(self, status=status, answer=plain(answer))

    def fields(self) -> dict[str, Any]:
        """Every field but the arrays, as plain values (what the inbox's manifest keeps)."""
        return plain({
            "id": self.id, "revision": self.revision, "action": self.action,
            "t_thresh": self.t_thresh, "t_anomaly": self.t_anomaly, "t_alpha": self.t_alpha,
            "modality": self.modality, "ratios": self.ratios, "start": self.start,
            "policy": self.policy, "asked": self.asked, "snapshot": self.snapshot,
            "context": self.context, "status": self.status, "answer": self.answer,
        })

    def describe(self) -> str:
        """One line for a person."""
        where = ", ".join(f"{k} {v}" for k, v in self.context.items() if k in ("part", "condition"))
        where = f" ({where})" if where else ""
        ratios = ", ".join(f"{k} {v:.2f}" for k, v in self.ratios.items())
        return (
            f"{self.id} [{self.status}] {self.modality} anomaly in {self.action} at step "
            f"{self.t_anomaly} (over threshold since {self.t_thresh}), revision "
            f"{self.revision}, {self.asked:.1f} s{where}; robot: {self.policy}; "
            f"D/epsilon {ratios}"
        )


def ratio_series(model: ActionModel, measurements: np.ndarray) -> np.ndarray:
    """D/epsilon per modality of an action's measured samples, step by step."""
    steps = len(measurements)
    d = distances(model.mean[:steps], model.whitening[:steps], measurements)
    eps = np.array([model.thresholds[name] for name in model.thresholds])
    return d / eps


def question_of(
    anomaly: AnomalyRecord,
    *,
    id: str,
    model: ActionModel,
    revision: int,
    samples: np.ndarray,
    start: int = 1,
    after: np.ndarray | None = None,
    policy: str = "hold",
    asked: float = 0.0,
    snapshot: dict[str, Any] | None = None,
    context: dict[str, Any] | None = None,
) -> Question:
    """The question of ``anomaly``, its run's ``samples`` (first tick to the anomaly)
    and the action's ``model`` at ``revision``.

    Raises:
        ValueError: the samples do not end with the anomaly's measurements.
    """
    samples = np.array(samples, dtype=np.float64)
    own = anomaly.measurements
    if len(samples) < len(own) or not np.array_equal(samples[len(samples) - len(own) :], own):
        raise ValueError(
            f"the run's samples ({len(samples)}) must end with the {len(own)} samples "
            f"{anomaly.action} measured up to its anomaly"
        )
    width = samples.shape[1] if samples.ndim == 2 else 0
    return Question(
        id=id, revision=int(revision), action=anomaly.action,
        t_thresh=int(anomaly.t_thresh), t_anomaly=int(anomaly.t_anomaly),
        t_alpha=int(anomaly.t_alpha), modality=anomaly.modality,
        ratios={k: float(v) for k, v in anomaly.ratios.items()}, start=int(start),
        samples=samples,
        after=np.zeros((0, width)) if after is None else np.array(after, dtype=np.float64),
        ratio_series=ratio_series(model, own), policy=policy, asked=float(asked),
        snapshot=plain(snapshot) if snapshot is not None else None,
        context=plain(dict(context or {})),
    )
