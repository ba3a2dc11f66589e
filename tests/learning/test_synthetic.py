"""The synthetic demonstrations have the structure the other tests rely on."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt import state
from cip_bt.learning import synthetic


def test_grasp_status_goes_minus_one_zero_one_and_fingers_close_on_the_width():
    trial = synthetic.grasp(seed=1, width=0.03, noise=0.0)
    h = trial[:, state.GRASP_STATUS]
    changes = h[np.r_[True, np.diff(h) != 0]]
    assert changes.tolist() == [-1.0, 0.0, 1.0]
    assert np.flatnonzero(h == 0.0)[0] == 100  # closing starts at 2 s, 50 Hz
    assert trial[0, state.GRIPPER_WIDTH] == pytest.approx(synthetic.OPEN_WIDTH)
    assert trial[-1, state.GRIPPER_WIDTH] == pytest.approx(0.03)


def test_lift_offsets_fz_by_the_weight_while_held():
    light = synthetic.grasp_and_lift(seed=2, load_kg=0.5, noise=0.0)
    heavy = synthetic.grasp_and_lift(seed=2, load_kg=2.0, noise=0.0)
    assert len(light) == 301
    fz = state.FORCE.start + 2
    assert light[:150, fz] == pytest.approx(0.0)  # on the table until the lift at 3 s
    assert light[-50:, fz] == pytest.approx(-0.5 * synthetic.GRAVITY)
    assert heavy[-50:, fz] == pytest.approx(-2.0 * synthetic.GRAVITY)
    assert light[-1, 2] - light[150, 2] == pytest.approx(synthetic.LIFT)


def test_reach_keeps_gripper_and_wrench_constant_without_noise():
    trial = synthetic.reach(noise=0.0)
    assert np.ptp(trial[:, 7:15], axis=0) == pytest.approx(np.zeros(8))
    assert np.ptp(trial[:, 0]) > 0.05


def test_options_change_timing_and_seed_changes_noise_only():
    base = synthetic.grasp_and_lift(seed=3)
    assert np.array_equal(base, synthetic.grasp_and_lift(seed=3))
    other = synthetic.grasp_and_lift(seed=4)
    assert 0.0 < np.abs(other - base)[:, :3].max() < 2e-3
    assert len(synthetic.grasp_and_lift(time_scale=1.5)) == 451
    warped = synthetic.grasp_and_lift(seed=3, warp=0.3)
    assert len(warped) == len(base) and np.abs(warped - base)[:, :3].max() > 0.02
    norms = np.linalg.norm(base[:, state.ORIENTATION], axis=1)
    assert norms == pytest.approx(np.ones(len(base)))


def test_time_warp_keeps_h_discrete_and_ends():
    trial = synthetic.grasp(noise=0.0)
    warped = synthetic.time_warp(trial, n_steps=240, warp=0.4, seed=5)
    assert warped.shape == (240, 15)
    assert set(np.unique(warped[:, state.GRASP_STATUS])) == {-1.0, 0.0, 1.0}
    assert warped[0] == pytest.approx(trial[0])
    assert warped[-1] == pytest.approx(trial[-1])


def test_bad_options_are_rejected():
    with pytest.raises(ValueError, match="warp must be in"):
        synthetic.reach(warp=1.0)
    with pytest.raises(ValueError, match="time_scale"):
        synthetic.reach(time_scale=0.0)
