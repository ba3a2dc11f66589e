"""check_scalar, and TypeError for a wrong type, ValueError for a bad value, wherever a
scalar argument is checked."""

from __future__ import annotations

import numbers

import numpy as np
import pytest

from cip_bt.behaviours import TrackAction
from cip_bt.graph import split_step
from cip_bt.learning import AnomalyMonitor, align, synthetic
from cip_bt.progress import format_progress
from cip_bt.robot import GripperRule
from cip_bt.state import modality_of
from cip_bt.study import StudyConfig
from cip_bt.teaching.sbp import SolutionPool
from cip_bt.testing import FakeRobot
from cip_bt.validation import check_scalar


@pytest.mark.parametrize(
    ("value", "kind"),
    [(3, int), (np.int64(3), int), (np.uint8(3), numbers.Integral), (2.5, float), (3, float)]
    + [(np.float32(0.5), float), (np.int32(1), numbers.Real), ("a", str), (True, bool)],
)
def test_accepted_values_come_back_unchanged(value, kind):
    assert check_scalar(value, "x", kind) is value


@pytest.mark.parametrize(
    ("value", "kind", "message"),
    [
        (True, int, "x must be an int, got bool True"),
        (np.bool_(False), float, "x must be a number, got bool"),
        (1.0, int, "x must be an int, got float 1.0"),
        ("1", float, "x must be a number, got str '1'"),
        (None, (int, str), "x must be an int or a str, got NoneType None"),
        ([1] * 40, int, r"x must be an int, got list \[1, 1, .*\.\.\.$"),
    ],
)
def test_a_wrong_type_is_a_type_error_naming_the_argument(value, kind, message):
    with pytest.raises(TypeError, match=message):
        check_scalar(value, "x", kind)


@pytest.mark.parametrize(
    ("value", "bounds", "message"),
    [
        (0, {"min_val": 1}, "x must be >= 1, got 0"),
        (0.0, {"min_val": 0, "include_boundaries": "right"}, "x must be > 0, got 0.0"),
        (5, {"max_val": 4}, "x must be <= 4, got 5"),
        (4, {"max_val": 4, "include_boundaries": "left"}, "x must be < 4, got 4"),
        (1.0, {"min_val": 0, "max_val": 1, "include_boundaries": "neither"}, r"in \(0, 1\)"),
        (-1, {"min_val": 0, "max_val": 9}, r"x must be in \[0, 9\], got -1"),
        (float("nan"), {}, "x must be finite, got nan"),
        (float("-inf"), {"max_val": 0}, "x must be finite, got -inf"),
        (float("nan"), {"min_val": 0, "finite": False}, "x must be >= 0, got nan"),
    ],
)
def test_a_bad_value_is_a_value_error_naming_the_argument(value, bounds, message):
    with pytest.raises(ValueError, match=message):
        check_scalar(value, "x", float, **bounds)


def test_bounds_are_inclusive_by_default_and_infinity_can_be_allowed():
    assert check_scalar(1, "x", int, min_val=1, max_val=1) == 1
    assert check_scalar(float("inf"), "x", float, min_val=0, finite=False) == float("inf")
    with pytest.raises(ValueError, match="include_boundaries must be one of"):
        check_scalar(1, "x", int, include_boundaries="all")


def _track(s1_model, **kwargs):
    return TrackAction("t", model=s1_model, robot=FakeRobot(s1_model.mean[0]), **kwargs)


def _pool(s1_model, **kwargs):
    return SolutionPool("p", solutions=[s1_model], robot=FakeRobot(s1_model.mean[0]), **kwargs)


CALLS = {
    "split_step alpha": lambda m, v: split_step(10, consecutive=30, alpha=v),
    "split_step consecutive": lambda m, v: split_step(10, consecutive=v, alpha=0.3),
    "split_step t_thresh": lambda m, v: split_step(v, consecutive=30, alpha=0.3),
    "GripperRule threshold": lambda m, v: GripperRule(threshold=v),
    "AnomalyMonitor consecutive": lambda m, v: AnomalyMonitor(m, consecutive=v),
    "TrackAction start_step": lambda m, v: _track(m, start_step=v),
    "SolutionPool max_switches": lambda m, v: _pool(m, max_switches=v),
    "ActionModel.split t": lambda m, v: m.split(v),
    "ActionModel.mahalanobis t": lambda m, v: m.mahalanobis(v, m.mean[0]),
    "align reference": lambda m, v: align(list(m.trials), reference=v),
    "synthetic warp": lambda m, v: synthetic.reach(warp=v),
    "format_progress elapsed": lambda m, v: format_progress(1, 2, v),
    "modality_of index": lambda m, v: modality_of(v),
    "StudyConfig users": lambda m, v: StudyConfig(users=v),
}
"""Each call site with an argument to check."""

BAD = {
    "split_step alpha": (1.0, "0.3", "alpha"),
    "split_step consecutive": (0, 30.0, "consecutive"),
    "split_step t_thresh": (None, 10.0, "t_thresh"),
    "GripperRule threshold": (1.5, "0.5", "threshold"),
    "AnomalyMonitor consecutive": (0, 2.5, "consecutive"),
    "TrackAction start_step": (10**6, 1.5, "start_step"),
    "SolutionPool max_switches": (-1, 2.0, "max_switches"),
    "ActionModel.split t": (0, 1.5, "t"),
    "ActionModel.mahalanobis t": (-1, True, "t"),
    "align reference": (5, 0.0, "reference"),
    "synthetic warp": (1.0, "0.1", "warp"),
    "format_progress elapsed": (-1.0, "1", "elapsed"),
    "modality_of index": (15, 1.0, "index"),
    "StudyConfig users": (0, 2.5, "users"),
}
"""Per call site: a bad value, a value of a wrong type, and the argument's name."""


@pytest.mark.parametrize("call", sorted(CALLS))
def test_every_checked_argument_tells_a_bad_value_from_a_wrong_type(s1_model, call):
    bad_value, wrong_type, name = BAD[call]
    if bad_value is None:  # t_thresh has no range: only its type is checked
        assert CALLS[call](s1_model, 10) >= 10
    else:
        with pytest.raises(ValueError, match=rf"^{name} must be .*, got {bad_value!r}"):
            CALLS[call](s1_model, bad_value)
    with pytest.raises(TypeError, match=rf"^{name} must be an? \w+, got"):
        CALLS[call](s1_model, wrong_type)
