"""Outcomes of single runs and the figures over runs, on hand-made records."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.evaluation.metrics import auc_table, outcome, summarise
from cip_bt.evaluation.runs import Record, RunSpec
from cip_bt.sim.faults import FaultSpec

EPS = {"a": np.ones(3)}


def _record(fault: str | None, onset: int | None, ticks: int = 100) -> Record:
    spec = RunSpec(
        tree="t",
        condition="c",
        seed=1,
        fault=FaultSpec(fault, 1.0, 1) if fault else None,
        onset=("a", onset) if onset is not None else None,
    )
    return Record(
        spec=spec,
        actions=["a"] * ticks,
        steps=np.arange(ticks),
        states=np.zeros((ticks, 15)),
        onset_tick=onset,
    )


def _score(over_from: int | None, ticks: int = 100, column: int = 1) -> np.ndarray:
    score = np.full((ticks, 3), 0.5)
    if over_from is not None:
        score[over_from:, column] = 2.0
    return score


def test_a_nominal_run_over_threshold_is_a_false_alarm():
    row = outcome(_record(None, None), _score(40), EPS, 10)
    assert row["alarm"] and row["tick"] == 49 and row["modality"] == "wrench"
    assert "detected" not in row
    quiet = outcome(_record(None, None), _score(None), EPS, 10)
    s = summarise([row, quiet])
    assert s["false_alarm_rate"] == 0.5
    assert s["false_alarms_per_minute"] == pytest.approx(1 / (200 / 50 / 60))


def test_a_fault_is_detected_after_its_onset_with_its_delay_and_modality():
    row = outcome(_record("push", 30), _score(40), EPS, 10)
    assert row["detected"] and not row["false_alarm"]
    assert row["delay_s"] == pytest.approx((49 - 30) / 50)
    assert row["attributed"]  # wrench is one of the push's modalities
    early = outcome(_record("push", 60), _score(40), EPS, 10)
    assert early["false_alarm"] and not early["detected"] and early["delay_s"] is None
    gripper = outcome(_record("ft-drift", 30), _score(40, column=2), EPS, 10)
    assert gripper["detected"] and not gripper["attributed"]
    missed = outcome(_record("push", 30), _score(None), EPS, 10)
    s = summarise([row, early, gripper, missed])
    assert s["detection_rate"] == 0.5 and s["false_alarm_rate"] == 0.25
    assert s["attribution"] == 0.5
    assert s["delay_median_s"] == pytest.approx((49 - 30) / 50)


def test_a_fault_of_the_world_counts_whenever_it_fires():
    # an object displaced before the run: an anomaly before the grasp still detects it
    row = outcome(_record("off-centre", 60), _score(40), EPS, 10)
    assert row["detected"] and row["delay_s"] == pytest.approx((49 - 60) / 50)


def test_a_fault_never_injected_is_left_out():
    row = outcome(_record("slip", None), _score(40), EPS, 10)
    assert not row["injected"] and not row["detected"]
    assert summarise([row])["detection_rate"] is None


def test_auc_separates_faulted_from_nominal_peaks():
    nominal = [outcome(_record(None, None), _score(None), EPS, 10) for _ in range(3)]
    faulted = [outcome(_record("push", 30), _score(40), EPS, 10) for _ in range(2)]
    table = auc_table(nominal, {"push": faulted})
    assert table["push"]["wrench"] == 1.0 and table["push"]["any"] == 1.0
    assert table["push"]["pose"] == 0.5  # the same peaks: no separation
