"""Encoding aligned trials (Sect. 4.1): time-based GMM, GMR, regularisation, thresholds.

:func:`encode` turns trials already on one time axis into the learned arrays of an
:class:`~cip_bt.learning.ActionModel`: the GMR mean (N, 15) and covariances
(N, 15, 15) with ``diag(noise_floor**2)`` added, unit quaternions on one hemisphere,
the whitening factors and the thresholds (Eqs. 3-4).

Fitting runs BLAS and OpenMP on :data:`FIT_THREADS` thread(s): for problems this small
extra threads only add overhead, and when a simulation or a controller keeps a core busy
they make a fit several times slower (measured: 120 ms on one thread, 200-1800 ms on two
with one core busy).
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Sequence
from typing import Any

import numpy as np
from threadpoolctl import ThreadpoolController

from cip_bt.learning.distance import whitening_factors
from cip_bt.learning.gmm import fit_time_gmm, gmr, n_components_for
from cip_bt.learning.thresholds import DEFAULT_THRESHOLD_RULE, rule_thresholds, thresholds
from cip_bt.state import ORIENTATION, quat_continuous
from cip_bt.validation import check_scalar

__all__ = ["FIT_THREADS", "check_params", "encode", "fit_threads"]

FIT_THREADS: int | None = 1
"""BLAS and OpenMP threads used while fitting and refining; None keeps the defaults."""


@functools.cache
def _thread_controller() -> ThreadpoolController:
    # Built once: finding the loaded BLAS and OpenMP libraries takes about 15 ms.
    return ThreadpoolController()


def fit_threads() -> contextlib.AbstractContextManager:
    """Limit BLAS and OpenMP to FIT_THREADS threads for the duration of a fit."""
    if FIT_THREADS is None:
        return contextlib.nullcontext()
    return _thread_controller().limit(limits=FIT_THREADS)


def encode(
    trials: Sequence[np.ndarray],
    *,
    rate_hz: float,
    components_per_second: float,
    seed: int,
    noise_floor: np.ndarray,
    name: str,
    threshold_rule: str = DEFAULT_THRESHOLD_RULE,
) -> dict[str, Any]:
    """GMM, GMR, regularisation and thresholds for trials already on one time axis.

    ``name`` is the argument the trials came from, for the errors; ``threshold_rule``
    names the rule that makes the thresholds (Eq. 4's raw values are kept beside them
    either way).

    Returns:
        The keyword arguments of the :class:`~cip_bt.learning.ActionModel` constructor.

    Raises:
        ValueError: more components than steps, or an encoding that is not finite or
            not positive definite.
    """
    n_steps = len(trials[0])
    k = n_components_for(n_steps, rate_hz=rate_hz, components_per_second=components_per_second)
    if k > n_steps:
        raise ValueError(
            f"components_per_second={components_per_second} gives {k} components for "
            f"{n_steps} steps; expected at most one component per step"
        )
    mixture = fit_time_gmm(trials, n_components=k, seed=seed, std_floor=noise_floor)
    mean, cov = gmr(mixture, np.arange(n_steps))
    cov += np.diag(noise_floor**2)
    quaternions = mean[:, ORIENTATION]
    quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True)
    mean[:, ORIENTATION] = quat_continuous(quaternions, reference=trials[0][0, ORIENTATION])
    _check_encoding(trials, name, mean=mean, cov=cov)
    try:
        whitening = whitening_factors(cov)
    except ValueError as error:
        raise ValueError(f"{name}: the encoding is unusable: {error}") from None
    raw = thresholds(mean, whitening, trials, floor=False)
    epsilon = rule_thresholds(threshold_rule, mean, whitening, trials)
    _check_encoding(trials, name, whitening=whitening, thresholds=np.array([*epsilon.values()]))
    return {
        "mean": mean,
        "cov": cov,
        "thresholds": epsilon,
        "trials": [np.array(trial, dtype=np.float64) for trial in trials],
        "rate_hz": rate_hz,
        "components_per_second": components_per_second,
        "seed": seed,
        "noise_floor": noise_floor,
        "whitening": whitening,
        "raw_thresholds": raw,
        "threshold_rule": threshold_rule,
    }


def check_params(*, rate_hz: Any, components_per_second: Any, seed: Any) -> dict[str, Any]:
    """The encoding's parameters as float, float and int.

    Raises:
        TypeError: a rate or components per second that is not a number, a seed that is
            not an int.
        ValueError: a rate or components per second that is not finite and > 0, a seed
            outside [0, 2**32).
    """
    for name, value in (("rate_hz", rate_hz), ("components_per_second", components_per_second)):
        check_scalar(value, name, float, min_val=0, include_boundaries="right")
    check_scalar(seed, "seed", int, min_val=0, max_val=2**32, include_boundaries="left")
    return {
        "rate_hz": float(rate_hz),
        "components_per_second": float(components_per_second),
        "seed": int(seed),
    }


def _check_encoding(trials: Sequence[np.ndarray], name: str, **parts: np.ndarray) -> None:
    """Raise ValueError naming ``name`` if a part of an encoding is not finite.

    Finite trials can still overflow: squares of values near 1e155 are infinite.
    """
    for part, values in parts.items():
        if not np.isfinite(values).all():
            largest = max(float(np.abs(trial).max()) for trial in trials)
            raise ValueError(
                f"{name}: the encoding is not finite ({part} holds NaN or inf); the "
                f"largest magnitude in the trials is {largest:.3g}, too large to encode"
            )
