"""DTW alignment of trials onto one common time axis (Sect. 4.1).

Every dimension is z-normalised with statistics pooled over all trials, so each
contributes equally to the warping error; an exact multivariate DTW with Euclidean
local cost then matches each trial to a reference trial, and each reference step takes
the mean of the trial samples matched to it. The warped samples are taken from the
original, unnormalised trials, so undoing the normalisation needs no arithmetic.

The DTW is exact (no windows, no coarsening) and vectorised with numpy along the
anti-diagonals of the cost matrix: every cell of one anti-diagonal depends only on the
two before it, so each diagonal is three array operations. It computes the very same
sums, in the same order, as the textbook recursion, and needs no JIT warm-up.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial.distance import cdist

from cip_bt.learning.noise import check_noise_floor
from cip_bt.state import (
    BASE_LAYOUT,
    ORIENTATION,
    STATE_DIM,
    StateLayout,
    check_states,
    layout_of_width,
    quat_continuous,
)
from cip_bt.validation import check_scalar


def check_trials(
    trials: Sequence[np.ndarray],
    *,
    min_steps: int = 1,
    name: str = "trials",
    layout: StateLayout | None = None,
) -> list[np.ndarray]:
    """Validate a non-empty sequence of state series and return float64 copies.

    Quaternions are normalised (see :func:`cip_bt.state.check_states`); inputs are never
    modified. Every series has ``layout``; by default the layout of the first one's width.

    Raises:
        ValueError: an empty sequence, a series not shaped (N, D) of the layout, fewer
            than ``min_steps`` samples, NaN or inf, or a quaternion norm far from 1.
    """
    if isinstance(trials, np.ndarray) and trials.ndim == 2:
        raise ValueError(
            f"{name} must be a sequence of (N, {STATE_DIM}) arrays, got one array of "
            f"shape {trials.shape}; wrap a single trial in a list"
        )
    try:
        count = len(trials)
    except TypeError:
        raise ValueError(
            f"{name} must be a sequence of (N, {STATE_DIM}) arrays, got {type(trials).__name__}"
        ) from None
    if count == 0:
        raise ValueError(f"{name} must contain at least one trial, got an empty sequence")
    if layout is None:
        layout = layout_of_width(np.shape(trials[0])[-1], default=BASE_LAYOUT)
    return [
        check_trial(trial, min_steps=min_steps, name=f"{name}[{i}]", layout=layout)
        for i, trial in enumerate(trials)
    ]


def check_trial(
    trial: np.ndarray,
    *,
    min_steps: int = 1,
    name: str = "trial",
    layout: StateLayout | None = None,
) -> np.ndarray:
    """Validate one state series (N, D) of ``layout`` (by default the layout of its
    width) and return a float64 copy (see check_trials)."""
    shape = np.shape(trial)
    if layout is None:
        layout = layout_of_width(shape[-1] if shape else 0, default=BASE_LAYOUT)
    if len(shape) != 2 or shape[1] != layout.dim:
        which = "" if layout == BASE_LAYOUT else f" (the {layout.describe()} layout)"
        raise ValueError(f"{name} must have shape (N, {layout.dim}){which}, got {shape}")
    return check_states(trial, name=name, min_steps=min_steps, layout=layout)


def dtw_path(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Exact DTW between two multivariate series with Euclidean local cost.

    Steps (1, 1), (1, 0) and (0, 1), each adding the local cost of the cell it enters
    (the symmetric1 pattern). Ties go to the diagonal, then to advancing ``a``.

    Args:
        a: series (n, d).
        b: series (m, d).

    Returns:
        ``(ia, ib, cost)``: the warping path as index arrays of equal length, both
        non-decreasing from (0, 0) to (n - 1, m - 1), and its accumulated cost.
    """
    cost = cdist(a, b)
    acc = _accumulate(cost)
    ia, ib = _backtrack(acc, cost.shape[0], cost.shape[1])
    return ia, ib, float(acc[-1, cost.shape[0]])


def _accumulate(cost: np.ndarray) -> np.ndarray:
    """Accumulated cost stored by anti-diagonals: ``acc[d + 1, i + 1] = D[i, d - i]``.

    Row 0 and column 0 are infinite padding, so the three predecessors of every cell are
    plain shifted slices of the two diagonals before it.
    """
    n, m = cost.shape
    n_diag = n + m - 1
    # skew[d, i] = cost[i, d - i] is flat element d + i (m - 1) of the C-ordered cost: a
    # strided view, no copy. Cells off the matrix alias other memory; the loop reads
    # only rows lo..hi-1 of each diagonal, which are all on it.
    cost = np.ascontiguousarray(cost)
    skew = np.lib.stride_tricks.as_strided(
        cost, shape=(n_diag, n), strides=(cost.itemsize, (m - 1) * cost.itemsize)
    )
    acc = np.full((n_diag + 1, n + 1), np.inf)
    acc[1, 1] = cost[0, 0]
    for d in range(1, n_diag):
        lo = max(0, d - m + 1)
        hi = min(n, d + 1)
        before, before2 = acc[d], acc[d - 1]
        out = acc[d + 1, lo + 1 : hi + 1]
        # Predecessors of D[i, j]: D[i, j-1] = before[i+1], D[i-1, j] = before[i],
        # D[i-1, j-1] = before2[i].
        np.minimum(before[lo:hi], before[lo + 1 : hi + 1], out=out)
        np.minimum(out, before2[lo:hi], out=out)
        np.add(out, skew[d, lo:hi], out=out)
    return acc


def _backtrack(acc: np.ndarray, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    i, j = n - 1, m - 1
    path_i = [i]
    path_j = [j]
    while i > 0 or j > 0:
        if i == 0:
            j -= 1
        elif j == 0:
            i -= 1
        else:
            d = i + j
            diagonal, up, left = acc[d - 1, i], acc[d, i], acc[d, i + 1]
            if diagonal <= up and diagonal <= left:
                i -= 1
                j -= 1
            elif up <= left:
                i -= 1
            else:
                j -= 1
        path_i.append(i)
        path_j.append(j)
    return np.array(path_i[::-1]), np.array(path_j[::-1])


def warp_onto(trial: np.ndarray, ia: np.ndarray, ib: np.ndarray, n_steps: int) -> np.ndarray:
    """Resample ``trial`` onto a reference axis of ``n_steps`` along a DTW path.

    Reference step i takes the mean of the trial samples ``trial[ib]`` matched to it
    (``ia == i``); averaged quaternions are renormalised.
    """
    starts = np.flatnonzero(np.r_[True, ia[1:] != ia[:-1]])
    counts = np.diff(np.r_[starts, len(ia)])
    warped = np.add.reduceat(trial[ib], starts, axis=0) / counts[:, None]
    if len(warped) != n_steps:
        raise ValueError(f"the path covers {len(warped)} reference steps, expected {n_steps}")
    warped[:, ORIENTATION] /= np.linalg.norm(warped[:, ORIENTATION], axis=1, keepdims=True)
    return warped


def _z_scale(series: Sequence[np.ndarray], floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pooled = np.concatenate(series, axis=0)
    return pooled.mean(axis=0), np.maximum(pooled.std(axis=0), floor)


def _continuous(trial: np.ndarray, reference_quaternion: np.ndarray) -> np.ndarray:
    out = trial.copy()
    out[:, ORIENTATION] = quat_continuous(trial[:, ORIENTATION], reference=reference_quaternion)
    return out


def align(
    trials: Sequence[np.ndarray],
    *,
    reference: int = 0,
    std_floor: np.ndarray | None = None,
) -> list[np.ndarray]:
    """Warp every trial onto the time axis of a reference trial.

    Before alignment every trial's quaternions are made continuous and put on the
    hemisphere of the first trial's first quaternion. Each dimension is z-normalised
    with pooled statistics (std at least ``std_floor``), trials are matched to the
    reference by exact multivariate DTW, and reference step i takes the mean of the
    original samples matched to it.

    Args:
        trials: state series (N_i, D) of one layout, at least one.
        reference: index of the trial whose time axis (N = its length) all share.
        std_floor: least standard deviation per dimension used by the normalisation,
            shape (D,); the sensor noise floor of the layout by default.

    Returns:
        One (N, 15) array per trial, in input order; the reference trial is returned
        unchanged apart from quaternion continuity.

    Raises:
        ValueError: bad trials (see :func:`check_trials`) or ``reference`` out of range.
    """
    checked = check_trials(trials)
    floor = check_noise_floor(
        std_floor, name="std_floor", layout=layout_of_width(checked[0].shape[1])
    )
    check_scalar(reference, "reference", int, min_val=0, max_val=len(checked) - 1)
    first_quaternion = checked[0][0, ORIENTATION]
    prepared = [_continuous(trial, first_quaternion) for trial in checked]
    mean, std = _z_scale(prepared, floor)
    target = prepared[reference]
    target_z = (target - mean) / std
    aligned = []
    for index, trial in enumerate(prepared):
        if index == reference:
            aligned.append(target.copy())
            continue
        ia, ib, _ = dtw_path(target_z, (trial - mean) / std)
        aligned.append(warp_onto(trial, ia, ib, len(target)))
    return aligned


def align_to(
    trial: np.ndarray,
    reference: np.ndarray,
    *,
    std_floor: np.ndarray | None = None,
) -> np.ndarray:
    """Warp one new trial onto an existing time axis, given by a reference series.

    Used to refine an action model: ``reference`` is the model's mean trajectory. The
    trial's quaternions are made continuous on the hemisphere of ``reference[0]``; the
    normalisation pools the statistics of both series.

    Args:
        trial: the new state series (M, 15).
        reference: the series (N, 15) that defines the time axis.
        std_floor: least standard deviation per dimension, as in :func:`align`.

    Returns:
        The trial warped onto the reference axis, shape (N, 15).
    """
    target = check_trial(reference, name="reference")
    layout = layout_of_width(target.shape[1])
    checked = check_trial(trial, name="trial", layout=layout)
    floor = check_noise_floor(std_floor, name="std_floor", layout=layout)
    prepared = _continuous(checked, target[0, ORIENTATION])
    mean, std = _z_scale([target, prepared], floor)
    ia, ib, _ = dtw_path((target - mean) / std, (prepared - mean) / std)
    return warp_onto(prepared, ia, ib, len(target))
