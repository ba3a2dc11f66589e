"""What a simulated UIP user sees: cues found in the views alone, and the press timing."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.study.perception import (
    BELIEF_CUES,
    BELIEFS,
    CUES,
    REACTION_TIME,
    ButtonPress,
    CueDetector,
    View,
    later_cue,
)

OBJECT = np.array([0.45, -0.22, 0.01])


def pick_and_place(*, seen_from: int = 10, touch_from: int = 72) -> list[View]:
    """A scripted pick and place at 50 Hz: approach 0-49, rest, close 70-79, lift 80-99,
    carry 100-149, lower 150-179, rest from 180; what differs in sight from
    ``seen_from``, touched from ``touch_from``."""
    views = []
    hand = np.array([0.45, 0.0, 0.30])
    grasp = OBJECT + [0.0, 0.0, 0.002]
    obj, fingers = OBJECT.copy(), 0.08
    for k in range(220):
        if k < 50:
            hand = np.array([0.45, 0.0, 0.30]) + (grasp - [0.45, 0.0, 0.30]) * (k + 1) / 50
        elif 70 <= k < 80:
            fingers = 0.08 - 0.004 * (k - 69)
        elif 80 <= k < 100:
            hand = hand + [0.0, 0.0, 0.003]
        elif 100 <= k < 150:
            hand = hand + [0.0, 0.0084, 0.0]
        elif 150 <= k < 180:
            hand = hand + [0.0, 0.0, -0.0015]
        if k >= 80:
            obj = hand - [0.0, 0.0, 0.002]
        sees, touching = k >= seen_from, k >= touch_from
        views.append(View(k, hand.copy(), fingers, obj.copy(), sees=sees, touching=touching))
    return views


def test_the_cues_come_in_order_at_the_visible_events():
    detector = CueDetector()
    for view in pick_and_place():
        detector.see(view)
    t = detector.times
    assert list(t) == ["seen", "reach", "close", "touch", "lift", "carry", "lower", "set-down"]
    assert (t["seen"], t["touch"]) == (10, 72)
    assert 49 <= t["reach"] <= 51  # the hand stops at the object
    assert t["close"] == 70  # 4 mm narrower than the widest, past the 3 mm a person sees
    assert 80 <= t["lift"] <= 82  # 5 mm off the table
    assert 103 <= t["carry"] <= 105  # 3 cm sideways
    assert 156 <= t["lower"] <= 158  # 1 cm below the highest point
    assert t["set-down"] == 180  # at rest 0.1 s after the lowering ends


def test_cues_are_causal_a_cue_does_not_depend_on_what_comes_after_it():
    views = pick_and_place()
    full = CueDetector()
    for view in views:
        full.see(view)
    cut = CueDetector()
    for view in views[:106]:
        cut.see(view)
    assert cut.times == {k: v for k, v in full.times.items() if v < 106}


def test_a_press_comes_at_the_cue_plus_the_reaction_time_or_where_imposed():
    views = pick_and_place()
    press = ButtonPress(cue="lift", reaction_s=0.45)
    pressed = [v.tick for v in views if press.observe(v)]
    assert pressed[0] == press.detector.times["lift"] + 22  # round(0.45 * 50) = 22
    assert press.record()["cue_tick"] == press.detector.times["lift"]
    imposed = ButtonPress(cue="lift", reaction_s=0.45, at_tick=30)
    assert next(v.tick for v in views if imposed.observe(v)) == 30
    never = ButtonPress(cue="set-down", reaction_s=2.0)
    assert not any(never.observe(v) for v in views[:150])


def test_a_retrying_user_waits_for_the_next_cue_they_saw_after_theirs():
    assert [later_cue(c) for c in CUES[:-1]] == list(CUES[1:])
    assert later_cue("set-down") == "set-down"
    # contact-sorting: the carried block touches the other one after the lowering began
    seen = {"seen": 0, "reach": 40, "close": 60, "lift": 80, "lower": 150, "touch": 160}
    assert later_cue("lift", seen) == "lower" and later_cue("lower", seen) == "touch"
    assert later_cue("touch", seen) == "touch"  # nothing later seen: kept
    assert later_cue("seen", {"seen": 0, "reach": 0, "close": 5}) == "close"
    assert later_cue("carry", seen) == "lower"  # not seen in the check: the usual order


def test_each_belief_presses_at_a_cue_of_its_own():
    assert set(BELIEF_CUES) == set(BELIEFS)
    assert set(BELIEF_CUES.values()) <= set(CUES)
    assert len(set(BELIEF_CUES.values())) == len(BELIEFS)


def test_reaction_times_are_lognormal_around_450_ms():
    rng = np.random.default_rng(0)
    draws = np.array([REACTION_TIME.draw(rng) for _ in range(4000)])
    assert np.median(draws) == pytest.approx(0.45, rel=0.03)
    assert 0.25 < np.quantile(draws, 0.05) < 0.3 and 0.7 < np.quantile(draws, 0.95) < 0.8
    assert draws.min() >= REACTION_TIME.low
