"""DTW alignment: exactness, warping back, quaternion hemispheres, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt import state
from cip_bt.learning import align, align_to, dtw_path, synthetic


def textbook_dtw(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The O(nm) recursion cell by cell, Euclidean local cost, padded with inf."""
    n, m = len(a), len(b)
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            cost = np.sqrt(np.sum((a[i - 1] - b[j - 1]) ** 2))
            acc[i, j] = cost + min(acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1])
    return acc


@pytest.mark.parametrize(
    ("n", "m"), [(23, 31), (31, 23), (1, 9), (9, 1), (17, 17), (1, 1), (2, 40)]
)
def test_dtw_equals_textbook_recursion_and_path_is_optimal(n, m):
    rng = np.random.default_rng(n * 100 + m)
    a = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    b = np.cumsum(rng.normal(size=(m, 3)), axis=0)
    ia, ib, cost = dtw_path(a, b)
    acc = textbook_dtw(a, b)
    assert cost == acc[n, m]  # same sums in the same order: bitwise equal
    assert (ia[0], ib[0], ia[-1], ib[-1]) == (0, 0, n - 1, m - 1)
    steps = np.stack([np.diff(ia), np.diff(ib)], axis=1)
    assert set(map(tuple, steps)) <= {(0, 1), (1, 0), (1, 1)}
    path_cost = np.sum(np.sqrt(np.sum((a[ia] - b[ib]) ** 2, axis=1)))
    assert path_cost == pytest.approx(cost, rel=1e-12)


def test_time_warped_copy_is_aligned_back_onto_the_original():
    original = synthetic.grasp_and_lift(seed=3, noise=0.0)
    warped = synthetic.time_warp(original, n_steps=360, warp=0.5, seed=4)
    # Resampled to the original length without warping back, they differ by cm.
    naive = np.array(
        [np.interp(np.linspace(0, 1, 301), np.linspace(0, 1, 360), warped[:, d]) for d in range(3)]
    ).T
    assert np.abs(naive - original[:, :3]).max() > 0.05

    reference, back = align([original, warped])
    assert np.allclose(reference, original, rtol=0.0, atol=1e-15)
    assert back.shape == original.shape
    assert np.abs(back[:, :3] - original[:, :3]).max() < 3e-3
    assert np.abs(back[:, 9] - original[:, 9]).max() < 0.5  # f_z, 4.9 N step at the lift
    assert np.array_equal(back[:, state.GRASP_STATUS], original[:, state.GRASP_STATUS])


def test_reference_sets_the_time_axis():
    short = synthetic.grasp(seed=0)
    long = synthetic.grasp(seed=1, time_scale=1.3)
    assert [len(t) for t in align([short, long])] == [len(short)] * 2
    assert [len(t) for t in align([short, long], reference=1)] == [len(long)] * 2
    assert np.allclose(align([short, long], reference=1)[1], long, rtol=0.0, atol=1e-15)


def test_quaternions_are_made_continuous_on_the_first_hemisphere():
    first = synthetic.grasp(seed=0)
    second = synthetic.grasp(seed=1, time_scale=1.1)
    flipped = second.copy()
    flipped[::2, state.ORIENTATION] *= -1.0  # a sensor that reports q or -q at random
    flipped[:, state.ORIENTATION] *= -1.0
    plain = align([first, second])[1]
    out = align([first, flipped])[1]
    assert np.allclose(out, plain, atol=1e-12)
    assert np.all(np.sum(out[:, state.ORIENTATION] * first[0, state.ORIENTATION], axis=1) > 0.9)


def test_align_to_warps_onto_an_existing_axis():
    axis = synthetic.grasp_and_lift(seed=0, noise=0.0)
    trial = synthetic.time_warp(axis, n_steps=330, warp=0.3, seed=9)
    trial[:, state.ORIENTATION] *= -1.0
    out = align_to(trial, axis)
    assert out.shape == axis.shape
    assert np.abs(out[:, :3] - axis[:, :3]).max() < 3e-3
    assert np.sum(out[:, state.ORIENTATION] * axis[:, state.ORIENTATION], axis=1).min() > 0.99


def test_constant_dimensions_do_not_break_alignment():
    a = synthetic.reach(seed=0, noise=0.0)
    b = synthetic.reach(seed=1, noise=0.0, time_scale=1.2)
    out = align([a, b])[1]
    assert np.isfinite(out).all()
    assert np.array_equal(out[:, 7:15], a[:, 7:15])


@pytest.mark.parametrize(
    ("trials", "kwargs", "message"),
    [
        ([], {}, "trials must contain at least one trial"),
        (np.zeros((40, 15)), {}, r"sequence of \(N, 15\) arrays, got one array"),
        ([np.zeros((40, 14))], {}, r"trials\[0\] must have shape \(N, 15\), got \(40, 14\)"),
        ("grasp", {"reference": 2}, r"reference must be in \[0, 1\], got 2"),
        ("grasp", {"reference": -1}, r"reference must be in \[0, 1\], got -1"),
        ("grasp", {"std_floor": np.zeros(15)}, "std_floor must be finite and > 0"),
    ],
)
def test_bad_input_is_rejected(trials, kwargs, message):
    if isinstance(trials, str):
        trials = [synthetic.grasp(seed=0), synthetic.grasp(seed=1)]
    with pytest.raises(ValueError, match=message):
        align(trials, **kwargs)


@pytest.mark.parametrize("reference", [0.0, "0", True])
def test_a_reference_that_is_no_int_is_a_type_error(reference):
    trials = [synthetic.grasp(seed=0), synthetic.grasp(seed=1)]
    with pytest.raises(TypeError, match="reference must be an int, got"):
        align(trials, reference=reference)


def test_nan_sample_is_named():
    trial = synthetic.grasp(seed=0)
    bad = trial.copy()
    bad[7, 9] = np.nan
    with pytest.raises(ValueError, match=r"trials\[1\] contains NaN or inf \(first at step 7"):
        align([trial, bad])
    assert np.isnan(bad[7, 9])  # the caller's array is left as it was
