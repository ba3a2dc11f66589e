"""The colour-sorting demo: a vision anomaly, a decision on vision, and what tells the
boxes apart (only the camera)."""

from __future__ import annotations

import pytest
import yaml

from cip_bt.demo import PLANS, run_demo
from cip_bt.state import VISION_LAYOUT

pytestmark = pytest.mark.slow

OTHERS = ("pose", "wrench", "gripper")


@pytest.fixture(scope="module")
def colours(tmp_path_factory):
    out = tmp_path_factory.mktemp("colour-sorting")
    return run_demo(out=out, seed=0, echo=None, scene="colour-sorting"), out


def test_the_blue_box_stops_the_robot_on_vision_alone(colours):
    result, _ = colours
    ((anomaly, model),) = result.session.anomalies
    assert anomaly.modality == "vision" and anomaly.action == "s1"
    assert anomaly.t_thresh < result.graph.consecutive  # seen from the first frames
    assert max(anomaly.ratios[m] for m in OTHERS) < 1.0 < anomaly.ratios["vision"]
    assert model.layout == VISION_LAYOUT


def test_the_decision_state_decides_on_vision_and_every_box_is_sorted(colours):
    result, out = colours
    (decision,) = result.graph.decisions
    assert decision.modalities == ("vision",)
    assert [e.condition for e in result.evaluation] == list(PLANS["colour-sorting"].conditions)
    assert all(e.success and e.anomaly is None for e in result.evaluation)
    paths = {e.condition: e.path for e in result.evaluation}
    assert paths["red"] != paths["blue"]
    saved = yaml.safe_load((out / "graph" / "graph.yaml").read_text())
    assert saved["state"]["layout"] == "vision"


def test_no_other_modality_tells_the_boxes_apart(colours):
    result, out = colours
    apart = result.apart
    assert apart is not None
    for condition in ("red", "blue"):
        assert all(apart.held[condition][m] <= 1.0 for m in OTHERS), apart.held[condition]
    assert apart.held["red"]["vision"] <= 1.0 < apart.held["blue"]["vision"]
    assert (out / "plots" / "tells_apart.png").is_file()
    assert (out / "plots" / "camera_views.png").is_file()
    assert set(result.views) == {"red", "blue"}
