"""Time-based Gaussian mixture and Gaussian mixture regression on time (Sect. 4.1).

The mixture is fitted on ``[n; X]``, the time step n = 0..N-1 stacked with the
15-D samples of every aligned trial, by scikit-learn's EM with k-means initialisation.
EM runs on z-scored columns (pooled statistics, standard deviations floored at the
sensor noise floor) so that metres, newtons and the step index are equally well
conditioned; the learned means and covariances are transformed back to physical units.

The time column is weighted by :data:`TIME_WEIGHT` (its z-score multiplied by the
square root of the state's dimension), so that in k-means time counts as much as the
whole state. With all 16 columns weighted alike, k-means grouped samples by where the
robot was, and a cluster could join the start and the end of a task (both at home):
its linear regression on time then cut across the motion in between, and the mean
left every trial by 2 cm where all of them agreed to half a millimetre. EM itself is
invariant to the scaling; it changes only where k-means starts it.

GMR conditions the mixture on n for all steps and components at once: responsibilities
in the log domain (logsumexp), each component's conditional mean linear in n and its
conditional covariance constant, and the mixture collapsed to one Gaussian per step by
the law of total covariance.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp
from sklearn.mixture import GaussianMixture


@dataclass(frozen=True)
class TimeGMM:
    """A Gaussian mixture over ``[n; x]`` in physical units; column 0 is the time step.

    Attributes:
        weights: mixing weights, shape (K,).
        means: component means, shape (K, 16).
        covariances: component covariances, shape (K, 16, 16).
    """

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray

    @property
    def n_components(self) -> int:
        """The number of components K."""
        return len(self.weights)


def n_components_for(n_steps: int, *, rate_hz: float, components_per_second: float) -> int:
    """One component per ``1 / components_per_second`` seconds of data, at least one."""
    return max(1, int(round(n_steps / rate_hz * components_per_second)))


def time_data(trials: Sequence[np.ndarray]) -> np.ndarray:
    """Stack aligned trials (each (N, 15)) into the EM input ``[n; X]``, shape (M*N, 16)."""
    n_steps = len(trials[0])
    steps = np.arange(n_steps, dtype=np.float64)[:, None]
    return np.concatenate([np.hstack([steps, trial]) for trial in trials], axis=0)


TIME_WEIGHT = float(np.sqrt(15.0))
"""How much more the z-scored time column weighs than one state column in EM's space."""


def standardise(data: np.ndarray, std_floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Column means and scales of ``data`` (M*N, 16) for EM's space.

    The scales are the standard deviations, floored by ``std_floor`` (15,) for the state
    columns and at one step for the time column, whose scale is then divided by
    :data:`TIME_WEIGHT`.
    """
    floor = np.concatenate([[1.0], std_floor])
    scale = np.maximum(data.std(axis=0), floor)
    scale[0] /= TIME_WEIGHT
    return data.mean(axis=0), scale


def fit_time_gmm(
    trials: Sequence[np.ndarray],
    *,
    n_components: int,
    seed: int,
    std_floor: np.ndarray,
) -> TimeGMM:
    """Fit a time-based GMM by EM (k-means initialisation) on aligned trials.

    Args:
        trials: aligned trials, each (N, 15), all of one length.
        n_components: the number of components K.
        seed: the random state of the k-means initialisation.
        std_floor: least standard deviation per state dimension, shape (15,).

    Returns:
        The mixture in physical units.
    """
    data = time_data(trials)
    centre, scale = standardise(data, std_floor)
    gmm = GaussianMixture(
        n_components=n_components,
        covariance_type="full",
        init_params="kmeans",
        random_state=seed,
    )
    gmm.fit((data - centre) / scale)
    return TimeGMM(
        weights=gmm.weights_.copy(),
        means=gmm.means_ * scale + centre,
        covariances=gmm.covariances_ * np.outer(scale, scale),
    )


def gmr(mixture: TimeGMM, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Condition the mixture on time: mean and covariance of x given n, per step.

    Args:
        mixture: a mixture over ``[n; x]``.
        steps: the time steps to condition on, shape (T,).

    Returns:
        ``(mean, cov)`` of shapes (T, 15) and (T, 15, 15).
    """
    steps = np.asarray(steps, dtype=np.float64)
    mu_t = mixture.means[:, 0]
    mu_x = mixture.means[:, 1:]
    var_t = mixture.covariances[:, 0, 0]
    cov_xt = mixture.covariances[:, 1:, 0]
    cov_xx = mixture.covariances[:, 1:, 1:]

    offset = steps[:, None] - mu_t[None, :]
    log_resp = (
        np.log(mixture.weights)[None, :]
        - 0.5 * np.log(2.0 * np.pi * var_t)[None, :]
        - 0.5 * offset**2 / var_t[None, :]
    )
    resp = np.exp(log_resp - logsumexp(log_resp, axis=1, keepdims=True))

    gain = cov_xt / var_t[:, None]
    cond_cov = cov_xx - gain[:, :, None] * cov_xt[:, None, :]
    cond_mean = mu_x[None, :, :] + offset[:, :, None] * gain[None, :, :]
    mean = np.einsum("tk,tkd->td", resp, cond_mean)

    # Law of total covariance, spread about the mixture mean to avoid cancellation.
    spread = cond_mean - mean[:, None, :]
    cov = np.tensordot(resp, cond_cov, axes=(1, 0))
    cov += np.matmul(spread.transpose(0, 2, 1) * resp[:, None, :], spread)
    cov = 0.5 * (cov + cov.transpose(0, 2, 1))
    return mean, cov

