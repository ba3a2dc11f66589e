"""Time-based GMM and GMR against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from cip_bt.learning import DEFAULT_NOISE_FLOOR, TimeGMM, fit_time_gmm, gmr
from cip_bt.learning.gmm import n_components_for, time_data


def conditional_gaussian(mixture: TimeGMM, t: float) -> tuple[np.ndarray, np.ndarray]:
    """p(x | n = t) of a mixture, collapsed to one Gaussian, written out per component."""
    weights, means, covs = [], [], []
    for w, mu, sigma in zip(mixture.weights, mixture.means, mixture.covariances, strict=True):
        s_tt, s_xt, s_xx = sigma[0, 0], sigma[1:, 0], sigma[1:, 1:]
        weights.append(w * norm.pdf(t, loc=mu[0], scale=np.sqrt(s_tt)))
        means.append(mu[1:] + np.linalg.solve([[s_tt]], [t - mu[0]])[0] * s_xt)
        covs.append(s_xx - np.outer(s_xt, s_xt) / s_tt)
    weights = np.array(weights) / np.sum(weights)
    mean = sum(w * m for w, m in zip(weights, means, strict=True))
    second = sum(w * (c + np.outer(m, m)) for w, c, m in zip(weights, covs, means, strict=True))
    return mean, second - np.outer(mean, mean)


def random_mixture(seed: int, k: int = 4, n_steps: int = 200) -> TimeGMM:
    rng = np.random.default_rng(seed)
    means = np.column_stack([np.linspace(0, n_steps, k), rng.normal(size=(k, 15))])
    factors = rng.normal(size=(k, 16, 16)) * 0.3
    covs = factors @ factors.transpose(0, 2, 1) + np.eye(16) * 0.1
    covs[:, 0, :] *= 20.0  # time spreads over tens of steps
    covs[:, :, 0] *= 20.0
    return TimeGMM(weights=rng.dirichlet(np.ones(k)), means=means, covariances=covs)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gmr_matches_conditional_gaussian(seed):
    mixture = random_mixture(seed)
    steps = np.arange(0, 200, 7)
    mean, cov = gmr(mixture, steps)
    assert mean.shape == (len(steps), 15) and cov.shape == (len(steps), 15, 15)
    for i, t in enumerate(steps):
        expected_mean, expected_cov = conditional_gaussian(mixture, t)
        assert mean[i] == pytest.approx(expected_mean, rel=1e-9, abs=1e-10)
        assert cov[i] == pytest.approx(expected_cov, rel=1e-9, abs=1e-10)


def test_gmr_stays_finite_far_from_every_component():
    mixture = random_mixture(3)
    mean, cov = gmr(mixture, np.array([-5000.0, 1e5]))  # densities underflow to 0 in linear form
    assert np.isfinite(mean).all() and np.isfinite(cov).all()
    # So far out, one component has all the responsibility: the one with the best log-density.
    t = 1e5
    var_t = mixture.covariances[:, 0, 0]
    log_density = np.log(mixture.weights) + norm.logpdf(t, mixture.means[:, 0], np.sqrt(var_t))
    assert np.sort(log_density)[-1] - np.sort(log_density)[-2] > 100.0
    assert np.all(np.exp(log_density) == 0.0)  # in the linear domain every density is 0
    winner = int(np.argmax(log_density))
    assert mean[1] == pytest.approx(conditional_gaussian_limit(mixture, winner, t), rel=1e-9)


def conditional_gaussian_limit(mixture: TimeGMM, k: int, t: float) -> np.ndarray:
    mu, sigma = mixture.means[k], mixture.covariances[k]
    return mu[1:] + sigma[1:, 0] / sigma[0, 0] * (t - mu[0])


def test_one_component_is_the_sample_mean_and_covariance_in_physical_units(lift_model):
    trials = lift_model.trials
    mixture = fit_time_gmm(trials, n_components=1, seed=0, std_floor=DEFAULT_NOISE_FLOOR)
    data = time_data(trials)
    assert mixture.weights == pytest.approx([1.0])
    assert mixture.means[0] == pytest.approx(data.mean(axis=0), rel=1e-9, abs=1e-12)
    # EM adds reg_covar = 1e-6 to the z-scored diagonal: 1e-6 * scale**2 in physical units.
    scale = np.maximum(data.std(axis=0), np.r_[1.0, DEFAULT_NOISE_FLOOR])
    expected = np.cov(data.T, bias=True) + np.diag(1e-6 * scale**2)
    assert mixture.covariances[0] == pytest.approx(expected, rel=1e-6, abs=1e-12)


def test_components_per_second():
    assert n_components_for(500, rate_hz=50.0, components_per_second=1.0) == 10
    assert n_components_for(301, rate_hz=50.0, components_per_second=1.0) == 6
    assert n_components_for(20, rate_hz=50.0, components_per_second=1.0) == 1
    assert n_components_for(500, rate_hz=50.0, components_per_second=0.5) == 5
