"""Mahalanobis distances per modality to a mean trajectory (Eq. 2).

A model's per-step covariances are turned once into block-diagonal whitening factors
(:func:`whitening_factors`): ``whitening[t]`` holds, per modality block, the inverse of
the Cholesky factor ``L`` of that block of ``cov[t]``, so the distance of modality i is
``D_M(i, t) = ||whitening[t] @ (x - mean[t])||`` over the block's rows.

:func:`distances` computes them for whole series at once (thresholds, analysis);
:class:`StepDistances` for one sample at one step, as the monitor does at every
control step. Before either, a sample's quaternion is put on the hemisphere of the
mean's (q and -q are one orientation).
"""

from __future__ import annotations

import math
import operator

import numpy as np

from cip_bt.state import (
    MODALITIES,
    ORIENTATION,
    QUATERNION_NORM_TOLERANCE,
    STATE_DIM,
    quat_align,
)
from cip_bt.validation import check_scalar

__all__ = ["StepDistances", "distances", "whitening_factors"]

_GROUPING = np.zeros((len(MODALITIES), STATE_DIM))
for _row, _part in enumerate(MODALITIES.values()):
    _GROUPING[_row, _part] = 1.0
_Q0, _Q1 = ORIENTATION.start, ORIENTATION.stop
_P0, _P1, _P2 = tuple(MODALITIES.values())


def whitening_factors(cov: np.ndarray) -> np.ndarray:
    """Block-diagonal ``W_t`` with ``W_t.T @ W_t`` = inverse of each modality block.

    Args:
        cov: covariances (N, 15, 15).

    Raises:
        ValueError: a modality block is not positive definite.
    """
    whitening = np.zeros_like(cov)
    for name, part in MODALITIES.items():
        try:
            lower = np.linalg.cholesky(cov[:, part, part])
        except np.linalg.LinAlgError:
            raise ValueError(f"cov must be positive definite in every {name} block") from None
        whitening[:, part, part] = np.linalg.inv(lower)
    return whitening


def distances(mean: np.ndarray, whitening: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Distances (..., N, 3) of series x (..., N, 15) on the time axis of ``mean``.

    Columns in ``MODALITIES`` order; ``x`` is not changed.
    """
    x = np.array(x, dtype=np.float64, copy=True)
    x[..., ORIENTATION] = quat_align(x[..., ORIENTATION], mean[:, ORIENTATION])
    z = np.matmul(whitening, (x - mean)[..., None])[..., 0]
    return np.sqrt((z * z) @ _GROUPING.T)


class StepDistances:
    """The distances of one sample at one step, from tables built once.

    Per step it keeps the whitening ``W_t``, the offset ``W_t mean_t`` and the mean
    quaternion, so a distance is one matrix-vector product and one subtraction, then a
    hypot per modality. The model's arrays are read-only, so the tables never go stale.

    Args:
        mean: the mean trajectory (N, 15).
        whitening: its whitening factors (N, 15, 15), see :func:`whitening_factors`.
    """

    __slots__ = ("_mean_q", "_offset", "_whitening", "n_steps")

    def __init__(self, mean: np.ndarray, whitening: np.ndarray) -> None:
        whitening = np.ascontiguousarray(whitening)
        offset = np.einsum("nij,nj->ni", whitening, mean)
        self.n_steps = len(mean)
        self._whitening = list(whitening)
        self._offset = list(offset)
        self._mean_q = [tuple(q) for q in mean[:, _Q0:_Q1].tolist()]

    def at(self, t: int, x: np.ndarray) -> tuple[float, float, float]:
        """The distances per modality (``MODALITIES`` order) of sample ``x`` at step ``t``.

        Plain floats serve the checks and the hemisphere flip; the sample is copied
        only when its quaternion must be flipped or rescaled.

        Raises:
            TypeError: ``t`` is not an int.
            ValueError: ``t`` out of [0, N), or ``x`` not 15 finite numbers with a unit
                quaternion.
        """
        step = self._step(t)
        sample = np.asarray(x, dtype=np.float64)
        if sample.shape != (STATE_DIM,):
            raise ValueError(f"x must have shape ({STATE_DIM},), got {sample.shape}")
        values = sample.tolist()
        # One sum catches any NaN or inf; the full check runs only to rule out overflow.
        if not math.isfinite(sum(values)) and not all(map(math.isfinite, values)):
            raise ValueError(f"x must be finite, got {sample}")
        return self._of(step, sample, values[_Q0:_Q1])

    def at_finite(self, t: int, x: np.ndarray) -> tuple[float, float, float]:
        """:meth:`at` for a sample already known to be a float64 array of 15 finite
        numbers, such as a robot's sample that the behaviours' checks passed: the same
        distances without checking that again. The step and the quaternion's norm are
        still checked (ValueError, TypeError as for :meth:`at`)."""
        return self._of(self._step(t), x, x[_Q0:_Q1].tolist())

    def _of(
        self, step: int, sample: np.ndarray, quaternion: list[float]
    ) -> tuple[float, float, float]:
        qw, qx, qy, qz = quaternion
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise ValueError(
                f"x has a quaternion of norm {norm:.3f}; expected a unit quaternion "
                f"(norm within {QUATERNION_NORM_TOLERANCE} of 1)"
            )
        mw, mx, my, mz = self._mean_q[step]
        sign = 1.0 if qw * mw + qx * mx + qy * my + qz * mz >= 0.0 else -1.0
        # Rescaling a quaternion that is unit to rounding changes nothing that matters;
        # a flip alone is exact, so q and -q give identical distances.
        scale = sign if abs(norm - 1.0) <= 1e-12 else sign / norm
        if scale != 1.0:
            sample = sample.copy()
            sample[_Q0:_Q1] *= scale
        z = (self._whitening[step].dot(sample) - self._offset[step]).tolist()
        return math.hypot(*z[_P0]), math.hypot(*z[_P1]), math.hypot(*z[_P2])

    def _step(self, t: int) -> int:
        if type(t) is int and 0 <= t < self.n_steps:  # the monitor's case, checked fast
            return t
        check_scalar(t, "t", int, min_val=0, max_val=self.n_steps - 1)
        return operator.index(t)
