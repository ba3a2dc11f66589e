"""Tests of the gripper rule that turns a target's (g, h) into gripper commands."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.robot import GripperRule
from cip_bt.state import GRASP_STATUS, GRIPPER_WIDTH, STATE_DIM


def target(g: float, h: float) -> np.ndarray:
    x = np.zeros(STATE_DIM)
    x[GRIPPER_WIDTH] = g
    x[GRASP_STATUS] = h
    return x


def test_grasp_then_release_follows_direction_of_h():
    rule = GripperRule()
    # A smooth learned mean of h: -1 -> 1 (grasp) and back to -1 (release).
    hs = np.concatenate([np.linspace(-1, 1, 21), np.linspace(1, -1, 21)])
    closed = [rule.update(target(0.05, h)).close for h in hs]
    # Closes as soon as h leaves -1 by more than the threshold ...
    assert closed[:5] == [False] * 5
    assert closed[6] is True
    # ... and stays closed through h = 0 while rising, until h falls below 0.5.
    assert all(closed[6:27])
    assert closed[27] is False
    assert not any(closed[27:])


def test_first_target_decides_and_reset_forgets():
    rule = GripperRule()
    assert rule.update(target(0.02, 1.0)).close is True
    assert rule.update(target(0.02, 0.0)).close is False
    rule.reset()
    assert rule.update(target(0.02, 0.0)).close is True


def test_open_width_follows_target():
    rule = GripperRule()
    assert rule.update(target(0.06, -1.0)).width == pytest.approx(0.06)
    assert rule.update(target(0.07, -1.0)).width == pytest.approx(0.07)


def test_threshold_is_validated():
    with pytest.raises(ValueError, match="threshold must be in"):
        GripperRule(threshold=1.5)


def test_fingers_that_closed_on_nothing_open_again_and_stay_open():
    """A missed grasp and a back-off, as a sensor measures it: h -1 (open), 0 (closing),
    -1 (closed on nothing), 0 (opening), -1 (open again)."""
    rule = GripperRule()
    closing = [(0.08 - 0.004 * k, 0.0) for k in range(19)]  # 8 cm down to 0.8 cm
    empty = [(0.004, -1.0)] * 5
    opening = [(0.004 + 0.002 * k, 0.0) for k in range(1, 39)]  # back up to 8 cm
    script = [(0.08, -1.0), *closing, *empty, *opening, (0.08, -1.0)]
    commands = [rule.update(target(g, h)) for g, h in script]
    closed = [c.close for c in commands]
    assert closed[0] is False and all(closed[1:20])  # the grasp closes
    assert not any(closed[20:])  # back to "no object": open, and opening stays open
    assert [c.width for c in commands[-3:]] == pytest.approx([0.078, 0.08, 0.08])


def test_a_slow_rise_of_h_out_of_no_object_still_closes():
    rule = GripperRule()
    rule.update(target(0.05, -1.0))
    step = GripperRule.OPENING_STEP
    assert rule.update(target(0.05 + 0.5 * step, -0.4)).close is True  # no opening
    rule.reset()
    rule.update(target(0.05, -1.0))
    assert rule.update(target(0.05 + 2 * step, -0.4)).close is False  # opening
