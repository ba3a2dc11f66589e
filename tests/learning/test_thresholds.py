"""The threshold rules, each on synthetic data with known distances."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from cip_bt.learning import ActionModel
from cip_bt.learning.thresholds import (
    ACTION_FALSE_ALARM,
    DEFAULT_THRESHOLD_RULE,
    MIN_THRESHOLDS,
    THRESHOLD_RULES,
    rule_thresholds,
)
from cip_bt.state import MODALITIES, STATE_DIM

NAMES = tuple(MODALITIES)


def _identity_series(offsets: dict[str, float], n_steps: int = 50) -> np.ndarray:
    """A mean of zeros with a unit quaternion, and one trial whose largest offset per
    modality is ``offsets`` (one step only), under identity whitening."""
    mean = np.zeros((n_steps, STATE_DIM))
    mean[:, 3] = 1.0
    trial = mean.copy()
    for name, value in offsets.items():
        part = MODALITIES[name]
        # the pose's first coordinate is a position: a plain Euclidean offset
        trial[n_steps // 2, part.start] += value
    return mean, trial


@pytest.fixture()
def synthetic():
    mean, trial = _identity_series({"pose": 2.0, "wrench": 9.0, "gripper": 1.0})
    whitening = np.broadcast_to(np.eye(STATE_DIM), (len(mean), STATE_DIM, STATE_DIM)).copy()
    return mean, whitening, [mean.copy(), trial]


def test_eq4_is_the_largest_training_distance(synthetic):
    eps = rule_thresholds("eq4", *synthetic)
    assert eps == pytest.approx({"pose": 2.0, "wrench": 9.0, "gripper": 1.0})


def test_the_floor_raises_only_what_falls_below_the_chi_square_quantile(synthetic):
    eps = rule_thresholds("eq4-floor", *synthetic)
    assert eps["pose"] == pytest.approx(MIN_THRESHOLDS["pose"])
    assert eps["wrench"] == pytest.approx(9.0)
    assert eps["gripper"] == pytest.approx(MIN_THRESHOLDS["gripper"])
    assert DEFAULT_THRESHOLD_RULE == "eq4-floor"


def test_predictive_inflation_shrinks_as_trials_accumulate(synthetic):
    mean, whitening, trials = synthetic
    floored = rule_thresholds("eq4-floor", *synthetic)
    two = rule_thresholds("predictive", mean, whitening, trials)
    five = rule_thresholds("predictive", mean, whitening, trials + [mean.copy()] * 3)
    for name in NAMES:
        assert two[name] == pytest.approx(floored[name] * math.sqrt(3.0))
        assert five[name] == pytest.approx(floored[name] * math.sqrt(6.0 / 4.0))
    # one trial is treated as two, never divided by zero
    one = rule_thresholds("predictive", mean, whitening, trials[1:])
    assert one["wrench"] == pytest.approx(9.0 * math.sqrt(3.0))


def test_chi2_action_is_the_bonferroni_quantile_of_the_action(synthetic):
    mean, whitening, trials = synthetic
    eps = rule_thresholds("chi2-action", *synthetic)
    level = 1.0 - ACTION_FALSE_ALARM / len(mean)
    assert eps["pose"] == pytest.approx(math.sqrt(chi2.ppf(level, 7)))
    assert eps["gripper"] == pytest.approx(math.sqrt(chi2.ppf(level, 2)))
    assert eps["wrench"] == pytest.approx(9.0)  # the trials still win where they are larger
    longer = rule_thresholds("chi2-action", *_longer(mean, whitening, trials, 10))
    assert longer["pose"] > eps["pose"]  # more steps, more chances: a higher quantile


def _longer(mean, whitening, trials, times):
    return (
        np.concatenate([mean] * times),
        np.concatenate([whitening] * times),
        [np.concatenate([t] * times) for t in trials],
    )


def test_a_sample_of_the_learned_gaussian_rarely_exceeds_chi2_action():
    rng = np.random.default_rng(3)
    n_steps, runs = 200, 400
    mean = np.zeros((n_steps, STATE_DIM))
    mean[:, 3] = 1.0
    whitening = np.broadcast_to(np.eye(STATE_DIM), (n_steps, STATE_DIM, STATE_DIM)).copy()
    eps = rule_thresholds("chi2-action", mean, whitening, [mean.copy()])
    # gripper: two position-like dimensions of unit variance
    samples = rng.standard_normal((runs, n_steps, 2))
    exceeded = (np.linalg.norm(samples, axis=2) > eps["gripper"]).any(axis=1).mean()
    assert exceeded < 3 * ACTION_FALSE_ALARM


def test_unknown_rules_are_refused_by_name(synthetic):
    with pytest.raises(ValueError, match="rule must be one of eq4, eq4-floor"):
        rule_thresholds("max", *synthetic)
    with pytest.raises(TypeError, match="rule must be a str"):
        rule_thresholds(4, *synthetic)


@pytest.mark.parametrize("rule", THRESHOLD_RULES)
def test_a_model_keeps_its_rule_through_refine_split_and_arrays(lift_trials, rule):
    model = ActionModel.fit(list(lift_trials), threshold_rule=rule)
    assert model.threshold_rule == rule
    expected = rule_thresholds(rule, model.mean, model.whitening, model.trials)
    assert dict(model.thresholds) == pytest.approx(expected)
    head, tail = model.split(model.n_steps // 2)
    assert head.threshold_rule == tail.threshold_rule == rule
    again = ActionModel.from_arrays(model.to_arrays())
    assert again.threshold_rule == rule and dict(again.thresholds) == dict(model.thresholds)
    assert model.refine(lift_trials[1]).threshold_rule == rule


def test_the_saved_floor_flag_and_the_rule_must_agree(lift_trials):
    arrays = ActionModel.fit(list(lift_trials)).to_arrays()
    with pytest.raises(ValueError, match=r"arrays\['threshold_rule'\] must be an index"):
        ActionModel.from_arrays({**arrays, "threshold_rule": np.array(99)})
    with pytest.raises(ValueError, match="contradicts"):
        ActionModel.from_arrays({**arrays, "threshold_rule": np.array(0)})
