"""SBP's entry point (Sect. 2.3): the state of another solution a switch goes to.

Among all steps of all alternative solutions, the entry point is the state nearest to
the current measurement in Mahalanobis distance under the step's full covariance (the
confidence bound of each solution). The inverse Cholesky factors of the covariances
(:func:`full_whitening`) are computed once per solution and reused for every search.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cip_bt.learning import ActionModel
from cip_bt.state import ORIENTATION


def full_whitening(model: ActionModel) -> np.ndarray:
    """Per step the inverse Cholesky factor of the full covariance, shape (N, 15, 15).

    ``||W_t (x - mean_t)||`` is the Mahalanobis distance under ``cov[t]``.
    """
    return np.linalg.inv(np.linalg.cholesky(model.cov))


def full_distances(model: ActionModel, x: np.ndarray, factors: np.ndarray) -> np.ndarray:
    """The Mahalanobis distance (N,) of sample ``x`` to every step of ``model``.

    ``factors`` are the model's :func:`full_whitening`; the quaternion of ``x`` is put
    on the hemisphere of each step's mean first.
    """
    d = np.tile(np.asarray(x, dtype=np.float64), (model.n_steps, 1))
    q = model.mean[:, ORIENTATION]
    flip = np.sum(d[:, ORIENTATION] * q, axis=1) < 0.0
    d[flip, ORIENTATION] *= -1.0
    d -= model.mean
    z = np.matmul(factors, d[..., None])[..., 0]
    return np.sqrt(np.sum(z * z, axis=1))


@dataclass(frozen=True)
class EntryPoint:
    """Where a switch enters: the solution, its step, and the distances there.

    Attributes:
        solution: the index of the solution entered.
        step: the entry step.
        distance: the Mahalanobis distance under the step's full covariance.
        distances: the per-modality distances (block-diagonal), by modality name.
    """

    solution: int
    step: int
    distance: float
    distances: dict[str, float]


def entry_point(
    solutions: Sequence[ActionModel],
    x: np.ndarray,
    *,
    exclude: Sequence[int] = (),
    factors: Sequence[np.ndarray] | None = None,
) -> EntryPoint:
    """The state of all steps of all solutions not in ``exclude`` nearest to ``x``.

    Nearest in Mahalanobis distance under each step's full covariance (Sect. 2.3).

    Args:
        solutions: the solutions of the pool.
        x: the measured state sample (15,).
        exclude: indices of the solutions not to enter.
        factors: the solutions' :func:`full_whitening` (computed here if None).

    Returns:
        The entry point, with its distance and the per-modality distances there.

    Raises:
        ValueError: every solution is excluded.
    """
    best = (-1, -1, math.inf)
    for index, model in enumerate(solutions):
        if index in exclude:
            continue
        own = factors[index] if factors is not None else full_whitening(model)
        distances = full_distances(model, x, own)
        step = int(np.argmin(distances))
        if distances[step] < best[2]:
            best = (index, step, float(distances[step]))
    if best[0] < 0:
        raise ValueError("no solution to switch to")
    per_modality = solutions[best[0]].mahalanobis(best[1], np.asarray(x, dtype=np.float64))
    return EntryPoint(best[0], best[1], best[2], per_modality)
