"""Tests of the state layout and the quaternion helpers."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt import state


def sample(**overrides) -> np.ndarray:
    x = np.zeros(state.STATE_DIM)
    x[state.ORIENTATION] = [1.0, 0.0, 0.0, 0.0]
    x[state.GRASP_STATUS] = state.NO_OBJECT
    for key, value in overrides.items():
        x[state.DIMENSION_NAMES.index(key)] = value
    return x


def test_modalities_cover_every_dimension_once():
    covered = np.concatenate([np.arange(15)[s] for s in state.MODALITIES.values()])
    assert sorted(covered.tolist()) == list(range(state.STATE_DIM))
    assert state.modality_of(9) == "wrench"
    assert state.modality_of(14) == "gripper"
    assert state.modality_of(3) == "pose"


def test_check_states_normalises_quaternion_without_touching_input():
    x = sample()
    x[state.ORIENTATION] = [1.02, 0.0, 0.0, 0.0]
    out = state.check_states(x)
    assert out[3] == pytest.approx(1.0)
    assert x[3] == pytest.approx(1.02)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (np.zeros((4, 14)), r"shape \(15,\) or \(N, 15\)"),
        (np.full((4, 15), np.nan), "NaN or inf"),
        (np.zeros((4, 15)), "quaternion of norm 0.000"),
    ],
)
def test_check_states_rejects_bad_input(value, message):
    with pytest.raises(ValueError, match=message):
        state.check_states(value, name="trial")


def test_check_states_names_argument_and_minimum():
    with pytest.raises(ValueError, match="demo must have at least 5 samples, got 2"):
        state.check_states(np.tile(sample(), (2, 1)), name="demo", min_steps=5)


def test_check_modality():
    assert state.check_modality("pose") == "pose"
    with pytest.raises(ValueError, match="modality must be one of"):
        state.check_modality("vision")


def test_quat_align_and_continuous():
    q = state.quat_normalize(np.array([0.9, 0.1, 0.3, 0.2]))
    assert np.allclose(state.quat_align(-q, q), q)
    series = np.array([q, -q, q, -q])
    out = state.quat_continuous(series)
    assert np.allclose(out, np.tile(q, (4, 1)))
    out = state.quat_continuous(series, reference=-q)
    assert np.allclose(out, np.tile(-q, (4, 1)))


def test_quat_slerp_midpoint_and_short_way():
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    q1 = state.quat_from_axis_angle([0, 0, 1], np.pi / 2)
    mid = state.quat_slerp(q0, q1, 0.5)
    assert state.quat_angle(mid, q0) == pytest.approx(np.pi / 4)
    assert state.quat_angle(mid, q1) == pytest.approx(np.pi / 4)
    # -q1 is the same rotation: slerp takes the short way.
    assert np.allclose(state.quat_slerp(q0, -q1, 0.5), mid)
    ends = state.quat_slerp(q0, q1, np.array([0.0, 1.0]))
    assert np.allclose(ends, [q0, q1])


def test_quat_product_matches_matrix_product():
    a = state.quat_from_axis_angle([1, 2, 3], 0.7)
    b = state.quat_from_axis_angle([-1, 0, 2], 1.9)
    ab = state.quat_multiply(a, b)
    assert np.allclose(
        state.quat_to_matrix(ab), state.quat_to_matrix(a) @ state.quat_to_matrix(b)
    )
    assert np.allclose(state.quat_multiply(a, state.quat_conjugate(a)), [1, 0, 0, 0])


def test_pybullet_order_round_trip():
    q = state.quat_from_axis_angle([0, 1, 0], 0.3)
    assert np.allclose(state.quat_from_xyzw(state.quat_to_xyzw(q)), q)
    assert state.quat_to_xyzw(q)[3] == pytest.approx(q[0])


def test_held_steps_are_those_with_h_above_one_half():
    h = [state.NO_OBJECT, state.MOVING, 0.4, 0.5, 0.51, state.HOLDING, 0.2, state.NO_OBJECT]
    series = np.stack([sample(h=value) for value in h])
    assert state.held_steps(series).tolist() == [4, 5]
    assert state.held_steps(series[:2]).tolist() == []
