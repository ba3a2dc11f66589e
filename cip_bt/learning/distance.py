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

import functools
import math
import operator

import numpy as np

from cip_bt.state import (
    BASE_LAYOUT,
    MODALITIES,
    ORIENTATION,
    QUATERNION_NORM_TOLERANCE,
    STATE_DIM,
    StateLayout,
    layout_of_width,
    quat_align,
)
from cip_bt.validation import check_scalar

__all__ = ["StepDistances", "distances", "step_distances", "whitening_factors"]

_Q0, _Q1 = ORIENTATION.start, ORIENTATION.stop
_P0, _P1, _P2 = tuple(MODALITIES.values())


@functools.cache
def _grouping(layout: StateLayout) -> np.ndarray:
    """(modalities, D): row i sums the squares of modality i's dimensions."""
    grouping = np.zeros((len(layout.modalities), layout.dim))
    for row, part in enumerate(layout.modalities.values()):
        grouping[row, part] = 1.0
    return grouping


def whitening_factors(cov: np.ndarray, *, layout: StateLayout | None = None) -> np.ndarray:
    """Block-diagonal ``W_t`` with ``W_t.T @ W_t`` = inverse of each modality block.

    Args:
        cov: covariances (N, D, D).
        layout: their layout; by default the one of width D.

    Raises:
        ValueError: a modality block is not positive definite.
    """
    layout = layout or layout_of_width(cov.shape[-1], where="cov")
    whitening = np.zeros_like(cov)
    for name, part in layout.modalities.items():
        try:
            lower = np.linalg.cholesky(cov[:, part, part])
        except np.linalg.LinAlgError:
            raise ValueError(f"cov must be positive definite in every {name} block") from None
        whitening[:, part, part] = np.linalg.inv(lower)
    return whitening


def distances(mean: np.ndarray, whitening: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Distances (..., N, M) of series x (..., N, D) on the time axis of ``mean``, one
    column per modality of the layout of width D, in its order; ``x`` is not changed."""
    x = np.array(x, dtype=np.float64, copy=True)
    x[..., ORIENTATION] = quat_align(x[..., ORIENTATION], mean[:, ORIENTATION])
    z = np.matmul(whitening, (x - mean)[..., None])[..., 0]
    return np.sqrt((z * z) @ _grouping(layout_of_width(mean.shape[-1], where="mean")).T)


def step_distances(
    mean: np.ndarray, whitening: np.ndarray, *, layout: StateLayout = BASE_LAYOUT
) -> StepDistances | ExtendedStepDistances:
    """The per-step tables of a model of ``layout``: :class:`StepDistances` for the base
    layout, :class:`ExtendedStepDistances` for a layout with more modalities."""
    if layout == BASE_LAYOUT:
        return StepDistances(mean, whitening)
    return ExtendedStepDistances(mean, whitening, layout)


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
        sample, values = _checked_sample(x, STATE_DIM)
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


def _checked_sample(x: np.ndarray, dim: int) -> tuple[np.ndarray, list[float]]:
    """``x`` as float64 and as floats; ValueError unless it is ``dim`` finite numbers."""
    sample = np.asarray(x, dtype=np.float64)
    if sample.shape != (dim,):
        raise ValueError(f"x must have shape ({dim},), got {sample.shape}")
    values = sample.tolist()
    # One sum catches any NaN or inf; the full check runs only to rule out overflow.
    if not math.isfinite(sum(values)) and not all(map(math.isfinite, values)):
        raise ValueError(f"x must be finite, got {sample}")
    return sample, values


class ExtendedStepDistances:
    """:class:`StepDistances` of a layout with modalities beyond the base ones (vision).

    The whitening is block-diagonal, so the base modalities' distances depend on the
    first 15 dimensions only: they are those of a :class:`StepDistances` of the base
    blocks, the same numbers and the same checks. Each further modality takes its own
    block: a two-dimensional one (the vision layout's chromaticity) in plain floats,
    which costs a third of a numpy product of that size, any other with numpy.

    Args:
        mean: the mean trajectory (N, D).
        whitening: its whitening factors (N, D, D).
        layout: the layout of width D; it must extend the base layout.
    """

    __slots__ = ("_base", "_blocks", "dim", "n_steps")

    def __init__(self, mean: np.ndarray, whitening: np.ndarray, layout: StateLayout) -> None:
        if not layout.extends(BASE_LAYOUT) or mean.shape[-1] != layout.dim:
            raise ValueError(f"mean must be (N, D) of a layout extending the base, got {layout}")
        base = STATE_DIM
        self._base = StepDistances(mean[:, :base], whitening[:, :base, :base])
        further = list(layout.modalities.values())[len(MODALITIES) :]
        # per modality: its slice, then per step its whitening rows and offsets
        self._blocks = [
            (part, [(w.tolist(), (w @ m).tolist()) for w, m in zip(
                whitening[:, part, part], mean[:, part], strict=True
            )])
            for part in further
        ]
        self.dim = layout.dim
        self.n_steps = len(mean)

    def at(self, t: int, x: np.ndarray) -> tuple[float, ...]:
        """The distances per modality (the layout's order) of sample ``x`` at step ``t``
        (errors as :meth:`StepDistances.at`)."""
        sample, _ = _checked_sample(x, self.dim)
        return self.at_finite(t, sample)

    def at_finite(self, t: int, x: np.ndarray) -> tuple[float, ...]:
        """:meth:`at` for a float64 sample known to be finite (see
        :meth:`StepDistances.at_finite`)."""
        distances = list(self._base.at_finite(t, x[:STATE_DIM]))
        for part, steps in self._blocks:
            rows, offsets = steps[t]
            if len(rows) == 2:
                a, b = x[part].tolist()
                (w00, w01), (w10, w11) = rows
                distances.append(math.hypot(w00 * a + w01 * b - offsets[0],
                                            w10 * a + w11 * b - offsets[1]))
            else:
                z = np.asarray(rows).dot(x[part]) - offsets
                distances.append(math.hypot(*z.tolist()))
        return tuple(distances)
