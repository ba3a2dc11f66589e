"""What a detector did on each recorded run, and the figures over many runs.

Per run (:func:`outcome`): a nominal run or a held-out demonstration either raised an
anomaly (a false alarm) or not. A faulted run raised one before the fault began (a
false alarm: the monitor would have stopped the run there, and the fault never came),
raised one after (a detection, with its delay from the onset and its modality), or
none (a miss). Faults of the world (an object heavier, lighter or displaced) are there
from the reset: every anomaly detects them, and the delay is counted from the tick
where the graph plans to hold the object, so it can be negative.

Over runs (:func:`summarise`): detection rate, false alarms per run and per minute,
delay median and 90th percentile, attribution accuracy (the modality that fired is one
the fault acts on, :data:`FAULT_MODALITIES`), and per modality the ROC's AUC of the
sustained peak of D / epsilon against the nominal runs. A run has a peak per modality
of its tree's layout (pose, wrench, gripper, and vision for a tree taught with a
camera): a modality its tree does not sense counts in no share and no AUC.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from sklearn.metrics import roc_auc_score, roc_curve

from cip_bt.evaluation.detect import (
    NAMES,
    first_anomaly,
    ratios,
    segment_starts,
    sustained_peak,
)
from cip_bt.evaluation.runs import Record
from cip_bt.state import CONTROL_RATE_HZ

__all__ = ["FAULT_MODALITIES", "auc_table", "outcome", "summarise"]

FAULT_MODALITIES: dict[str, tuple[str, ...]] = {
    "push": ("pose", "wrench"),
    "slip": ("gripper", "wrench"),
    "obstacle": ("wrench", "pose"),
    "mass": ("wrench",),
    "off-centre": ("wrench", "gripper"),
    "ft-drift": ("wrench",),
    "unseen-colour": ("vision",),
}
"""The modalities each fault acts on first: an anomaly in one of them names it right."""


def outcome(
    record: Record, score: np.ndarray, eps: Mapping[str, np.ndarray], consecutive: int
) -> dict[str, Any]:
    """What the detector (thresholds ``eps`` per action, run length ``consecutive``)
    did on ``record``, whose per-tick scores are ``score`` (T, 3)."""
    starts = segment_starts(record.actions)
    ratio = ratios(score, record.actions, eps)
    found = first_anomaly(ratio, starts, consecutive)
    spec = record.spec
    out: dict[str, Any] = {
        "peak": sustained_peak(ratio, starts, consecutive).tolist(),
        "minutes": record.ticks / CONTROL_RATE_HZ / 60.0,
        "alarm": found is not None,
        "modality": found.modality if found else None,
        "tick": found.tick if found else None,
    }
    if spec.fault is None:
        return out
    at_reset = spec.fault.make().at_reset
    onset = record.onset_tick
    early = found is not None and not at_reset and onset is not None and found.tick < onset
    out["injected"] = onset is not None
    out["false_alarm"] = early
    detected = found is not None and onset is not None and not early
    out["detected"] = detected
    out["delay_s"] = None
    out["attributed"] = False
    if detected:
        assert found is not None and onset is not None  # narrowed by detected
        out["delay_s"] = (found.tick - onset) / CONTROL_RATE_HZ
        out["attributed"] = found.modality in FAULT_MODALITIES[spec.fault.kind]
    return out


def _quantile(values: Sequence[float], q: float) -> float | None:
    return float(np.quantile(values, q)) if values else None


def summarise(outcomes: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Rates over outcomes of one kind of run (nominal, held-out, or one fault)."""
    rows = list(outcomes)
    n = len(rows)
    if n == 0:
        return {"runs": 0}
    alarms = sum(r["alarm"] for r in rows)
    minutes = sum(r["minutes"] for r in rows)
    out: dict[str, Any] = {"runs": n}
    if "detected" not in rows[0]:
        out["false_alarm_rate"] = alarms / n
        out["false_alarms_per_minute"] = alarms / minutes if minutes else None
        out["by_modality"] = {
            m: sum(r["modality"] == m for r in rows) / n
            for i, m in enumerate(NAMES)
            if any(len(r["peak"]) > i for r in rows)
        }
        return out
    injected = [r for r in rows if r["injected"]]
    detected = [r for r in injected if r["detected"]]
    early = sum(r["false_alarm"] for r in injected)
    delays = [r["delay_s"] for r in detected]
    out.update(
        injected=len(injected),
        detection_rate=len(detected) / len(injected) if injected else None,
        false_alarm_rate=early / len(injected) if injected else None,
        false_alarms_per_minute=early / minutes if minutes else None,
        delay_median_s=_quantile(delays, 0.5),
        delay_p90_s=_quantile(delays, 0.9),
        attribution=sum(r["attributed"] for r in detected) / len(detected) if detected else None,
    )
    return out


def auc_table(
    nominal: Sequence[dict[str, Any]], faulted: Mapping[str, Sequence[dict[str, Any]]]
) -> dict[str, dict[str, float | None]]:
    """Per fault kind, per modality (and ``any``, the largest of them) the AUC of the
    sustained peak of D / epsilon, faulted runs against nominal runs; None for a
    modality no run of the kind senses."""
    table: dict[str, dict[str, float | None]] = {}
    for kind, rows in faulted.items():
        table[kind] = {}
        for column, name in enumerate([*NAMES, "any"]):
            negatives, positives = _scored(nominal, rows, column)
            table[kind][name] = _auc(negatives, positives)
    return table


def _scored(
    nominal: Sequence[dict[str, Any]], faulted: Sequence[dict[str, Any]], column: int
) -> tuple[list[float], list[float]]:
    """The peaks of one column (``len(NAMES)``: any) of the runs that sense it."""
    negatives = [p for p in (_peak(r, column) for r in nominal) if p is not None]
    positives = [
        p
        for p in (_peak(r, column) for r in faulted if r.get("injected", True))
        if p is not None
    ]
    return negatives, positives


def roc_points(
    nominal: Sequence[dict[str, Any]], faulted: Sequence[dict[str, Any]], column: int
) -> tuple[np.ndarray, np.ndarray]:
    """False and true positive rates of the ROC of one modality (``len(NAMES)``: any)."""
    negatives, positives = _scored(nominal, faulted, column)
    labels = [0] * len(negatives) + [1] * len(positives)
    fpr, tpr, _ = roc_curve(labels, negatives + positives)
    return fpr, tpr


def _peak(row: dict[str, Any], column: int) -> float | None:
    peak = row["peak"]
    if column == len(NAMES):
        return float(max(peak))
    return float(peak[column]) if column < len(peak) else None


def _auc(negatives: list[float], positives: list[float]) -> float | None:
    if not negatives or not positives:
        return None
    labels = [0] * len(negatives) + [1] * len(positives)
    return float(roc_auc_score(labels, negatives + positives))
