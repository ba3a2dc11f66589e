"""The demo's plots of actions and anomalies, on a synthetic grasp (no simulation)."""

from __future__ import annotations

import pytest
from matplotlib.image import imread

from cip_bt.demo import plot_action, plot_execution
from cip_bt.learning import ActionModel
from cip_bt.learning.synthetic import demonstration_and_repetition, grasp
from cip_bt.records import AnomalyRecord


@pytest.fixture(scope="module")
def model():
    return ActionModel.fit(list(demonstration_and_repetition(grasp)))


def test_an_action_plot_has_a_row_per_dimension(model, tmp_path):
    one = imread(plot_action(model, tmp_path / "one.png", dimensions=("z",)))
    three = imread(plot_action(model, tmp_path / "a" / "three.png"))  # folders are made
    assert three.shape[0] > 2 * one.shape[0] and three.shape[1] == one.shape[1]


def test_an_anomaly_plot_adds_the_distance_ratios(model, tmp_path):
    measured = model.mean[:121].copy()
    measured[90:, 13] -= 0.02  # the fingers close further from step 90
    anomaly = AnomalyRecord("s1", 90, 120, 100, "gripper", {"gripper": 1.4}, measured)
    action = imread(plot_action(model, tmp_path / "action.png"))
    execution = imread(plot_execution(model, anomaly, tmp_path / "anomaly.png"))
    assert execution.shape[0] > action.shape[0]


def test_an_unknown_dimension_is_named(model, tmp_path):
    with pytest.raises(ValueError, match=r"got \['q'\]"):
        plot_action(model, tmp_path / "x.png", dimensions=("z", "q"))
    assert not (tmp_path / "x.png").exists()
