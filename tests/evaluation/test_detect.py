"""The monitor applied afterwards: it raises what AnomalyMonitor raises, tick for tick."""

from __future__ import annotations

import numpy as np

from cip_bt.evaluation.detect import (
    deviation,
    first_anomaly,
    ratios,
    run_lengths,
    scores,
    segment_starts,
    sustained_peak,
)
from cip_bt.learning import AnomalyMonitor


def test_runs_restart_at_each_action_and_below_threshold():
    over = np.array([1, 1, 0, 1, 1, 1, 1], dtype=bool)[:, None]
    starts = np.array([1, 0, 0, 0, 1, 0, 0], dtype=bool)
    assert run_lengths(over, starts)[:, 0].tolist() == [1, 2, 0, 1, 1, 2, 3]


def test_first_anomaly_picks_the_first_tick_and_the_largest_ratio():
    ratio = np.ones((10, 3)) * 0.5
    ratio[2:6, 1] = 2.0  # wrench over for 4 ticks: fires at tick 4 with e = 3
    ratio[3:6, 2] = 3.0  # gripper over for 3: fires at tick 5
    found = first_anomaly(ratio, segment_starts(["a"] * 10), 3)
    assert (found.tick, found.modality, found.t_thresh) == (4, "wrench", 2)
    ratio[2:6, 2] = 3.0  # now both reach 3 at tick 4: the larger ratio names it
    assert first_anomaly(ratio, segment_starts(["a"] * 10), 3).modality == "gripper"
    # a new action breaks the run: two ticks before it, two after, no run of 3
    assert first_anomaly(ratio, segment_starts(["a"] * 4 + ["b"] * 6), 3) is None
    assert first_anomaly(ratio * 0.1, segment_starts(["a"] * 10), 3) is None


def test_the_sustained_peak_is_the_scale_at_which_the_monitor_stops_firing():
    rng = np.random.default_rng(0)
    ratio = np.abs(rng.normal(0.8, 0.4, size=(200, 3)))
    starts = segment_starts(["a"] * 120 + ["b"] * 80)
    peak = sustained_peak(ratio, starts, 10)
    for column in range(3):
        only = np.zeros_like(ratio)
        only[:, column] = ratio[:, column]
        assert first_anomaly(only / (peak[column] * 0.999), starts, 10) is not None
        assert first_anomaly(only / (peak[column] * 1.001), starts, 10) is None


def test_afterwards_equals_the_monitor_on_a_model(lift_model, lift_trials):
    trial = lift_trials[1][: lift_model.n_steps].copy()
    trial[150:, 7:10] += 3.0  # a force far from the taught one from step 150 on
    steps = np.arange(len(trial))
    models = {"s1": lift_model}
    score = scores(["s1"] * len(trial), steps, trial, models)
    eps = {"s1": np.array([lift_model.thresholds[n] for n in lift_model.layout.modalities])}
    found = first_anomaly(
        ratios(score, ["s1"] * len(trial), eps), segment_starts(["s1"] * len(trial)), 30
    )
    monitor = AnomalyMonitor(lift_model, consecutive=30)
    fired = next(a for t in steps if (a := monitor.update(int(t), trial[t])) is not None)
    assert (found.tick, found.modality, found.t_thresh) == (
        fired.t_anomaly,
        fired.modality,
        fired.t_thresh,
    )


def test_raw_deviation_ignores_the_quaternion_sign():
    mean = np.zeros((2, 15))
    mean[:, 3] = 1.0
    states = mean.copy()
    states[1, 3] = -1.0  # the same rotation
    states[1, 7] = 2.0
    np.testing.assert_allclose(deviation(states, mean), [[0, 0, 0], [0, 2.0, 0]])
