"""AnomalyMonitor: runs over threshold, the firing modality, latching, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt import state
from cip_bt.learning import Anomaly, AnomalyMonitor

FZ = state.FORCE.start + 2


def offset_fz(model, *, start: int, steps: int, sigmas: float) -> np.ndarray:
    """A training trial with f_z pushed ``sigmas`` marginal std out over [start, start+steps)."""
    trial = model.trials[1].copy()
    window = slice(start, start + steps)
    trial[window, FZ] += sigmas * model.std[window, FZ]
    return trial


def run(monitor: AnomalyMonitor, trial: np.ndarray) -> list[Anomaly | None]:
    return [monitor.update(t, x) for t, x in enumerate(trial)]


@pytest.mark.parametrize("k", [40, 120, 200])
def test_force_offset_held_for_40_steps_fires_wrench_near_its_start(lift_model, k):
    trial = offset_fz(lift_model, start=k, steps=40, sigmas=5.0)
    monitor = AnomalyMonitor(lift_model)
    results = run(monitor, trial)
    anomaly = monitor.anomaly
    assert anomaly is not None and anomaly.modality == "wrench"
    assert abs(anomaly.t_thresh - k) <= 3
    assert anomaly.t_anomaly == anomaly.t_thresh + 29
    assert all(r is None for r in results[: anomaly.t_anomaly])
    assert anomaly.ratios["wrench"] > 1.0 > max(anomaly.ratios["pose"], anomaly.ratios["gripper"])
    expected = lift_model.mahalanobis(anomaly.t_anomaly, trial[anomaly.t_anomaly])
    for name, ratio in anomaly.ratios.items():
        assert ratio == pytest.approx(expected[name] / lift_model.thresholds[name], rel=1e-12)


@pytest.mark.parametrize("k", [40, 120, 200])
def test_the_same_offset_for_20_steps_does_not_fire(lift_model, k):
    trial = offset_fz(lift_model, start=k, steps=20, sigmas=5.0)
    monitor = AnomalyMonitor(lift_model)
    assert all(r is None for r in run(monitor, trial))
    assert monitor.anomaly is None


def test_run_length_is_a_parameter(lift_model):
    trial = offset_fz(lift_model, start=100, steps=20, sigmas=5.0)
    monitor = AnomalyMonitor(lift_model, consecutive=10)
    run(monitor, trial)
    assert monitor.anomaly is not None
    assert monitor.anomaly.t_anomaly == monitor.anomaly.t_thresh + 9


def test_fires_once_latches_and_reset_clears(lift_model):
    trial = offset_fz(lift_model, start=100, steps=60, sigmas=8.0)
    monitor = AnomalyMonitor(lift_model)
    results = run(monitor, trial)
    fired = monitor.anomaly
    assert fired is not None
    assert all(r is fired for r in results[fired.t_anomaly :])  # latched, same record
    assert monitor.update(0, trial[0]) is fired
    monitor.reset()
    assert monitor.anomaly is None and set(monitor.runs.values()) == {0}
    assert run(monitor, trial)[fired.t_anomaly] == fired  # an equal record again


def test_largest_ratio_wins_when_several_fire_together(lift_model):
    trial = offset_fz(lift_model, start=200, steps=40, sigmas=6.0)
    trial[200:240, state.GRIPPER_WIDTH] += 0.02  # held still: 20 floors, more than the force
    monitor = AnomalyMonitor(lift_model)
    run(monitor, trial)
    anomaly = monitor.anomaly
    assert anomaly.modality == "gripper"
    assert anomaly.ratios["gripper"] > anomaly.ratios["wrench"] > 1.0


def test_only_consecutive_steps_count(lift_model):
    trial = offset_fz(lift_model, start=100, steps=60, sigmas=5.0)
    trial[125] = lift_model.trials[1][125]  # one nominal step breaks the run
    monitor = AnomalyMonitor(lift_model)
    run(monitor, trial)
    assert monitor.anomaly.t_thresh == 126


def test_ratios_and_runs_report_the_last_step(lift_model):
    monitor = AnomalyMonitor(lift_model)
    trial = offset_fz(lift_model, start=0, steps=5, sigmas=5.0)
    for t in range(5):
        monitor.update(t, trial[t])
    assert monitor.runs == {"pose": 0, "wrench": 5, "gripper": 0}
    assert monitor.ratios["wrench"] > 1.0


def test_anomaly_to_dict():
    anomaly = Anomaly(t_thresh=3, t_anomaly=32, modality="wrench", ratios={"wrench": 2.5})
    assert anomaly.to_dict() == {
        "t_thresh": 3, "t_anomaly": 32, "modality": "wrench", "ratios": {"wrench": 2.5}
    }
    with pytest.raises(AttributeError):
        anomaly.modality = "pose"


@pytest.mark.parametrize(
    ("t", "x", "message"),
    [
        (-1, None, r"t must be in \[0, 300\], got -1"),
        (301, None, r"t must be in \[0, 300\], got 301"),
        (1.0, None, "t must be an int, got float 1.0"),
        (True, None, "t must be an int, got bool True"),
        (0, np.zeros(14), r"x must have shape \(15,\), got \(14,\)"),
        (0, "nan", "x must be finite"),
        (0, "inf", "x must be finite"),
        (0, "norm", "quaternion of norm 0.500"),
    ],
)
def test_bad_input_raises_and_changes_nothing(lift_model, t, x, message):
    monitor = AnomalyMonitor(lift_model)
    trial = offset_fz(lift_model, start=0, steps=10, sigmas=5.0)
    for step in range(10):
        monitor.update(step, trial[step])
    runs = monitor.runs
    sample = trial[10].copy()
    if isinstance(x, str):
        if x == "norm":
            sample[state.ORIENTATION] *= 0.5
        else:
            sample[FZ] = np.nan if x == "nan" else np.inf
        x = sample
    elif x is None:
        x = sample
    error = TypeError if message.startswith("t must be an int") else ValueError
    with pytest.raises(error, match=message):
        monitor.update(t, x)
    assert monitor.runs == runs and monitor.anomaly is None


@pytest.mark.parametrize("consecutive", [0, -3])
def test_bad_run_length_is_rejected(lift_model, consecutive):
    with pytest.raises(ValueError, match=f"consecutive must be >= 1, got {consecutive}"):
        AnomalyMonitor(lift_model, consecutive=consecutive)


@pytest.mark.parametrize("consecutive", [2.5, True, "30", None])
def test_run_length_of_a_wrong_type_is_a_type_error(lift_model, consecutive):
    with pytest.raises(TypeError, match="consecutive must be an int, got"):
        AnomalyMonitor(lift_model, consecutive=consecutive)
