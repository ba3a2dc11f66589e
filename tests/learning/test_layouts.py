"""Models of the vision layout: encoded, thresholded and monitored like the base ones."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.learning import ActionModel, AnomalyMonitor, synthetic
from cip_bt.learning.distance import ExtendedStepDistances, StepDistances
from cip_bt.learning.noise import DEFAULT_NOISE_FLOOR, VISION_NOISE_FLOOR, default_noise_floor
from cip_bt.learning.thresholds import MIN_THRESHOLDS, min_thresholds
from cip_bt.state import BASE_LAYOUT, VISION, VISION_LAYOUT

RED = (0.72, 0.14)
BLUE = (0.13, 0.21)


def colour_trials(colour=RED, seed=0):
    demo, repetition = synthetic.demonstration_and_repetition(synthetic.grasp_and_lift, seed=seed)
    return [
        synthetic.with_colour(demo, colour, seed=seed),
        synthetic.with_colour(repetition, colour, seed=seed + 1),
    ]


@pytest.fixture(scope="module")
def red_model():
    return ActionModel.fit(colour_trials())


@pytest.fixture(scope="module")
def base_model():
    demo, repetition = synthetic.demonstration_and_repetition(synthetic.grasp_and_lift)
    return ActionModel.fit([demo, repetition])


def test_a_vision_model_carries_its_layout_and_names_the_vision_modality(red_model):
    assert red_model.layout == VISION_LAYOUT
    assert red_model.mean.shape[1] == 17 and red_model.cov.shape[1:] == (17, 17)
    assert list(red_model.thresholds) == ["pose", "wrench", "gripper", "vision"]
    assert np.array_equal(red_model.noise_floor, default_noise_floor(VISION_LAYOUT))
    assert np.array_equal(red_model.noise_floor[VISION], VISION_NOISE_FLOOR)
    expected = np.broadcast_to(RED, (red_model.n_steps, 2))
    assert red_model.mean[:, VISION] == pytest.approx(expected, abs=2e-3)
    assert isinstance(red_model.step_distances, ExtendedStepDistances)


def test_the_vision_modality_gets_the_chi_square_floor_of_its_two_dimensions(red_model):
    least = min_thresholds(VISION_LAYOUT)
    assert least["vision"] == pytest.approx(MIN_THRESHOLDS["gripper"])
    assert {k: least[k] for k in MIN_THRESHOLDS} == MIN_THRESHOLDS
    assert red_model.thresholds["vision"] >= least["vision"]


def test_the_base_modalities_of_a_vision_model_are_those_of_its_first_15_dimensions(
    red_model, base_model
):
    # the whitening is block-diagonal: the vision block changes no other distance
    x = red_model.mean[40].copy()
    x[2] += 0.004
    got = red_model.mahalanobis(40, x)
    alone = StepDistances(red_model.mean[:, :15], red_model.whitening[:, :15, :15]).at(40, x[:15])
    assert [got[m] for m in ("pose", "wrench", "gripper")] == list(alone)
    assert got["vision"] == pytest.approx(0.0, abs=1e-9)
    assert isinstance(base_model.step_distances, StepDistances)
    assert base_model.layout == BASE_LAYOUT


def test_series_and_step_distances_agree(red_model):
    rng = np.random.default_rng(3)
    x = red_model.mean + rng.normal(0.0, 1e-3, red_model.mean.shape)
    x[:, 3:7] /= np.linalg.norm(x[:, 3:7], axis=1, keepdims=True)
    series = red_model.mahalanobis_series(x)
    assert series.shape == (red_model.n_steps, 4)
    for t in (0, 100, red_model.n_steps - 1):
        assert list(red_model.mahalanobis(t, x[t]).values()) == pytest.approx(series[t], rel=1e-9)


def test_another_colour_is_a_vision_anomaly_and_nothing_else_moves(red_model):
    blue = synthetic.with_colour(synthetic.grasp_and_lift(seed=7), BLUE, seed=7)
    monitor = AnomalyMonitor(red_model)
    anomaly = None
    for t in range(red_model.n_steps):
        anomaly = monitor.update(t, blue[min(t, len(blue) - 1)])
        if anomaly is not None:
            break
    assert anomaly is not None and anomaly.modality == "vision"
    assert anomaly.t_thresh == 0 and anomaly.t_anomaly == 29
    assert max(anomaly.ratios[m] for m in ("pose", "wrench", "gripper")) < 1.0
    assert anomaly.ratios["vision"] > 50.0


def test_the_same_colour_under_sensor_noise_raises_nothing(red_model):
    again = synthetic.with_colour(synthetic.grasp_and_lift(seed=9), RED, seed=9)
    monitor = AnomalyMonitor(red_model)
    assert all(monitor.update(t, again[t]) is None for t in range(red_model.n_steps))


def test_refine_split_and_arrays_keep_the_layout(red_model):
    refined = red_model.refine(colour_trials(seed=4)[0])
    head, tail = refined.split(60)
    for model in (refined, head, tail):
        assert model.layout == VISION_LAYOUT and "vision" in model.thresholds
    again = ActionModel.from_arrays(tail.to_arrays())
    assert again.layout == VISION_LAYOUT
    assert all(np.array_equal(v, again.to_arrays()[k]) for k, v in tail.to_arrays().items())


@pytest.mark.parametrize(
    ("trials", "options", "message"),
    [
        (lambda: [colour_trials()[0][:, :16]], {}, r"trials\[0\] must have shape \(N, 15\), got"),
        (
            lambda: [colour_trials()[0], colour_trials()[1][:, :15]],
            {},
            r"trials\[1\] must have shape \(N, 17\) \(the vision \(17-D",
        ),
        (colour_trials, {"layout": BASE_LAYOUT}, r"trials\[0\] must have shape \(N, 15\)"),
        (colour_trials, {"noise_floor": DEFAULT_NOISE_FLOOR}, r"shape \(17,\)"),
    ],
)
def test_trials_of_the_wrong_layout_are_refused_by_name(trials, options, message):
    with pytest.raises(ValueError, match=message):
        ActionModel.fit(trials(), **options)


def test_a_sample_of_the_wrong_layout_is_refused(red_model, base_model):
    with pytest.raises(ValueError, match=r"x must have shape \(17,\), got \(15,\)"):
        red_model.mahalanobis(0, red_model.mean[0, :15])
    with pytest.raises(ValueError, match=r"x must have shape \(15,\), got \(17,\)"):
        base_model.mahalanobis(0, red_model.mean[0])
