"""The probabilistic model of one action (Sect. 4.1-4.2).

:meth:`ActionModel.fit` aligns the trials of an action (a demonstration and its robot
repetition, later refinements) by DTW onto the time axis of the first trial, fits a
time-based GMM with one component per second, and reproduces by GMR the mean trajectory
``mean`` (N, 15) and covariances ``cov`` (N, 15, 15) that the robot tracks and is
monitored in. Each modality's anomaly threshold epsilon is the largest Mahalanobis
distance of any training sample to the mean (Eqs. 3-4).

Regularisation, so that constant dimensions (h = -1 all along, a force that never
changes) never make a covariance singular or a distance infinite:

* ``diag(noise_floor**2)`` is added to every ``Sigma_t`` after GMR (see
  :mod:`cip_bt.learning.noise` for the default sensor-resolution floors);
* z-normalisation before DTW and EM divides by at least the noise floor, and EM adds
  scikit-learn's ``reg_covar`` (1e-6) in the z-scored space;
* a threshold is never below the modality's :data:`MIN_THRESHOLDS`: a modality in
  which all trials agree exactly would otherwise get epsilon = 0, and sensor noise
  alone would fire. Eq. 4's own value is kept beside it (``raw_thresholds``), and
  ``threshold_floor=False`` (a rule that refine and split keep) uses it alone.

Fitting runs BLAS and OpenMP on :data:`FIT_THREADS` thread(s): for problems this small
extra threads only add overhead, and when a simulation or a controller keeps a core busy
they make a fit several times slower (measured: 120 ms on one thread, 200-1800 ms on two
with one core busy).

The per-step whitening factors used by the monitor are computed once, at fit time:
``whitening[t]`` is block-diagonal with, per modality block, the inverse of the Cholesky
factor ``L`` of that block of ``cov[t]``, so ``D_M = ||whitening[t] @ (x - mean[t])||``
restricted to the block's rows.
"""

from __future__ import annotations

import contextlib
import functools
import math
import operator
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.stats import chi2
from threadpoolctl import ThreadpoolController

from cip_bt.learning.align import align, align_to, check_trial, check_trials
from cip_bt.learning.gmm import fit_time_gmm, gmr, n_components_for
from cip_bt.learning.monitor import DEFAULT_CONSECUTIVE
from cip_bt.learning.noise import check_noise_floor
from cip_bt.state import (
    MODALITIES,
    ORIENTATION,
    QUATERNION_NORM_TOLERANCE,
    STATE_DIM,
    check_states,
    quat_continuous,
)

MIN_THRESHOLD_PROBABILITY = 1e-3
"""The chance per step that a sample of the learned distribution itself exceeds the least
threshold of its modality."""

MIN_THRESHOLDS: dict[str, float] = {
    name: float(math.sqrt(chi2.ppf(1.0 - MIN_THRESHOLD_PROBABILITY, part.stop - part.start)))
    for name, part in MODALITIES.items()
}
"""The least anomaly threshold epsilon of each modality, in Mahalanobis units.

For a sample of the learned Gaussian the squared distance of a modality with k
dimensions follows a chi-square law with k degrees of freedom; these are its
``1 - MIN_THRESHOLD_PROBABILITY`` quantiles (pose 4.93, wrench 4.70, gripper 3.72).
Eq. 4 takes the largest distance of the training trials; with two nearly identical
trials that maximum can fall below what the model's own spread produces, and sensor
noise alone would then fire. The floor grows with the number of dimensions because a
seven-dimensional pose deviates further than a two-dimensional gripper by chance."""

FIT_THREADS: int | None = 1
"""BLAS and OpenMP threads used while fitting and refining; None keeps the defaults."""

FORMAT_VERSION = 1
"""Version of the :meth:`ActionModel.to_arrays` layout."""

_NAMES = tuple(MODALITIES)
_GROUPING = np.zeros((len(MODALITIES), STATE_DIM))
for _row, _part in enumerate(MODALITIES.values()):
    _GROUPING[_row, _part] = 1.0
_Q0, _Q1 = ORIENTATION.start, ORIENTATION.stop
_PARTS = tuple(MODALITIES.values())
_P0, _P1, _P2 = _PARTS


class ActionModel:
    """Mean trajectory, covariances and anomaly thresholds of one action.

    Build one with :meth:`fit` (or :meth:`refine`, :meth:`split`, :meth:`from_arrays`);
    the constructor only stores learned arrays.

    Attributes:
        mean: mean trajectory, shape (N, 15); quaternions unit and on one hemisphere.
        cov: covariances, shape (N, 15, 15), noise floor included.
        thresholds: anomaly threshold epsilon per modality name.
        n_steps: N, the number of time steps.
        trials: the aligned training trials, each (N, 15).
        rate_hz: sample rate of the trials.
        components_per_second: GMM components per second of data.
        seed: random state of the k-means initialisation of EM.
        noise_floor: per-dimension sensor-resolution standard deviation, shape (15,).
        whitening: per-step block-diagonal whitening matrices, shape (N, 15, 15).
        raw_thresholds: Eq. 4's value per modality, the largest Mahalanobis distance of
            any training sample, before the floor.
        threshold_floor: whether :data:`MIN_THRESHOLDS` bounds the thresholds from below
            (kept by :meth:`refine` and :meth:`split`).
    """

    def __init__(
        self,
        *,
        mean: np.ndarray,
        cov: np.ndarray,
        thresholds: Mapping[str, float],
        trials: Sequence[np.ndarray],
        rate_hz: float,
        components_per_second: float,
        seed: int,
        noise_floor: np.ndarray,
        whitening: np.ndarray,
        raw_thresholds: Mapping[str, float] | None = None,
        threshold_floor: bool = True,
    ) -> None:
        self.mean = mean
        self.cov = cov
        self.thresholds = dict(thresholds)
        self.n_steps = len(mean)
        self.trials = list(trials)
        self.rate_hz = rate_hz
        self.components_per_second = components_per_second
        self.seed = seed
        self.noise_floor = noise_floor
        self.whitening = whitening
        self._raw_thresholds = None if raw_thresholds is None else dict(raw_thresholds)
        self.threshold_floor = bool(threshold_floor)

    @property
    def raw_thresholds(self) -> dict[str, float]:
        """Eq. 4's value per modality before the floor (computed from the trials if it
        was not given)."""
        if self._raw_thresholds is None:
            self._raw_thresholds = _thresholds(self.mean, self.whitening, self.trials, floor=False)
        return self._raw_thresholds

    def __repr__(self) -> str:
        eps = ", ".join(f"{name}={value:.3g}" for name, value in self.thresholds.items())
        return (
            f"ActionModel(n_steps={self.n_steps}, trials={len(self.trials)}, "
            f"thresholds=({eps}))"
        )

    @property
    def std(self) -> np.ndarray:
        """Per-dimension standard deviation sqrt(diag(cov[t])), shape (N, 15)."""
        return np.sqrt(np.diagonal(self.cov, axis1=1, axis2=2))

    @classmethod
    def fit(
        cls,
        trials: Sequence[np.ndarray],
        *,
        rate_hz: float = 50.0,
        components_per_second: float = 1.0,
        seed: int = 0,
        noise_floor: np.ndarray | None = None,
        threshold_floor: bool = True,
    ) -> ActionModel:
        """Encode the trials of an action.

        Args:
            trials: state series (N_i, 15); the first sets the time axis. Each needs at
                least ``consecutive + 1`` (31) samples and one second of data.
            rate_hz: their sample rate.
            components_per_second: GMM components per second of the first trial
                (k = max(1, round(N / rate_hz * components_per_second))).
            seed: random state of the k-means initialisation of EM.
            noise_floor: per-dimension sensor-resolution std (15,); by default
                :data:`cip_bt.learning.noise.DEFAULT_NOISE_FLOOR`.
            threshold_floor: False sets every threshold to Eq. 4's value alone, without
                the floor :data:`MIN_THRESHOLDS`.

        Raises:
            TypeError: ``threshold_floor`` not a bool.
            ValueError: bad parameters or trials (see the argument descriptions), or
                trials whose encoding is not finite (values so large that the mean,
                covariances or thresholds overflow); the message names the argument.
        """
        params = _check_params(
            rate_hz=rate_hz, components_per_second=components_per_second, seed=seed
        )
        if not isinstance(threshold_floor, bool):
            raise TypeError(f"threshold_floor must be a bool, got {threshold_floor!r}")
        floor = check_noise_floor(noise_floor)
        checked = check_trials(trials, min_steps=min_trial_steps(params["rate_hz"]))
        with _fit_threads():
            aligned = align(checked, std_floor=floor)
            return _encode(
                aligned, noise_floor=floor, name="trials", threshold_floor=threshold_floor, **params
            )

    def refine(self, trial: np.ndarray) -> ActionModel:
        """Return a new model that also encodes ``trial``; this model is unchanged.

        The trial is aligned by DTW onto this model's time axis (against its mean),
        added to the aligned trials, and everything is encoded again with this model's
        parameters: mean, covariances and thresholds all change.

        The trial must cover the whole action: after an anomaly, prefix the samples
        measured before it to the refining series (Sect. 4.3).

        Raises:
            ValueError: a bad trial (shape, values, or shorter than
                :func:`min_trial_steps`), or one whose encoding is not finite.
        """
        checked = check_trial(trial, min_steps=min_trial_steps(self.rate_hz), name="trial")
        with _fit_threads():
            warped = align_to(checked, self.mean, std_floor=self.noise_floor)
            return _encode(
                [*self.trials, warped],
                rate_hz=self.rate_hz,
                components_per_second=self.components_per_second,
                seed=self.seed,
                noise_floor=self.noise_floor,
                name="trial",
                threshold_floor=self.threshold_floor,
            )

    def split(self, t: int) -> tuple[ActionModel, ActionModel]:
        """Split at step ``t`` into a head covering [0, t) and a tail covering [t, N).

        Mean, covariances and trials are sliced (the same trajectory, no refit); each
        part's thresholds are recomputed from its own slices of the trials.

        Raises:
            ValueError: ``t`` not an int in (0, N).
        """
        t = _check_index(t, name="t", low=1, high=self.n_steps - 1)
        return self._part(0, t), self._part(t, self.n_steps)

    def mahalanobis(self, t: int, x: np.ndarray) -> dict[str, float]:
        """Mahalanobis distance (Eq. 2) of sample ``x`` to the mean at step ``t``.

        The quaternion of ``x`` is normalised and flipped onto the hemisphere of
        ``mean[t]`` first.

        Returns:
            Distance per modality name.

        Raises:
            ValueError: ``t`` out of [0, N), or ``x`` not a valid (15,) sample.
        """
        return dict(zip(_NAMES, self._distances_at(t, x), strict=True))

    def mahalanobis_series(self, x: np.ndarray) -> np.ndarray:
        """Mahalanobis distances of a whole series on this model's time axis.

        Args:
            x: samples (N, 15), one per step.

        Returns:
            Distances (N, 3), columns in ``MODALITIES`` order.
        """
        series = check_trial(x, name="x")
        if len(series) != self.n_steps:
            raise ValueError(f"x must have {self.n_steps} samples, got {len(series)}")
        return _distances(self.mean, self.whitening, series)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every array and scalar needed to rebuild this model, for ``np.savez``.

        Scalars are 0-d arrays; thresholds (and Eq. 4's raw values) a vector in
        ``MODALITIES`` order; the floor rule 1 or 0; trials one (M, N, 15) array. Loads
        back with ``allow_pickle=False``.
        """
        return {
            "version": np.array(FORMAT_VERSION),
            "mean": self.mean.copy(),
            "cov": self.cov.copy(),
            "thresholds": np.array([self.thresholds[name] for name in _NAMES]),
            "trials": np.stack(self.trials),
            "rate_hz": np.array(float(self.rate_hz)),
            "components_per_second": np.array(float(self.components_per_second)),
            "seed": np.array(int(self.seed)),
            "noise_floor": self.noise_floor.copy(),
            "raw_thresholds": np.array([self.raw_thresholds[name] for name in _NAMES]),
            "threshold_floor": np.array(int(self.threshold_floor)),
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> ActionModel:
        """Rebuild a model saved by :meth:`to_arrays`; unknown keys are ignored.

        Arrays saved before ``raw_thresholds`` and ``threshold_floor`` existed load too:
        the raw values are computed again from the trials (as they were at fit time),
        and the floor rule is the one they were made with.

        Raises:
            ValueError: a key missing or an array of the wrong shape or values; the
                message names the key and the expected shape.
        """
        return _from_arrays(arrays)

    def _part(self, start: int, stop: int) -> ActionModel:
        mean = self.mean[start:stop].copy()
        whitening = self.whitening[start:stop].copy()
        trials = [trial[start:stop].copy() for trial in self.trials]
        return ActionModel(
            mean=mean,
            cov=self.cov[start:stop].copy(),
            thresholds=_thresholds(mean, whitening, trials, floor=self.threshold_floor),
            trials=trials,
            rate_hz=self.rate_hz,
            components_per_second=self.components_per_second,
            seed=self.seed,
            noise_floor=self.noise_floor.copy(),
            whitening=whitening,
            raw_thresholds=_thresholds(mean, whitening, trials, floor=False),
            threshold_floor=self.threshold_floor,
        )

    @functools.cached_property
    def _step_tables(self) -> tuple[list[np.ndarray], list[np.ndarray], list[tuple[float, ...]]]:
        """Per step the whitening ``W_t``, the offset ``W_t mean_t`` and the mean quaternion.

        With the offset precomputed a distance is one matrix-vector product and one
        subtraction, then a hypot per modality.
        """
        whitening = np.ascontiguousarray(self.whitening)
        offset = np.einsum("nij,nj->ni", whitening, self.mean)
        return list(whitening), list(offset), [tuple(q) for q in self.mean[:, _Q0:_Q1].tolist()]

    def _distances_at(self, t: int, x: np.ndarray) -> tuple[float, float, float]:
        """Validate step and sample and return the distances per modality.

        The fast path shared by :meth:`mahalanobis` and the monitor: plain floats for
        the checks and the hemisphere flip; the sample is copied only when its
        quaternion must be flipped or rescaled.
        """
        step = _check_index(t, name="t", low=0, high=self.n_steps - 1)
        sample = np.asarray(x, dtype=np.float64)
        if sample.shape != (STATE_DIM,):
            raise ValueError(f"x must have shape ({STATE_DIM},), got {sample.shape}")
        values = sample.tolist()
        # One sum catches any NaN or inf; the full check runs only to rule out overflow.
        if not math.isfinite(sum(values)) and not all(map(math.isfinite, values)):
            raise ValueError(f"x must be finite, got {sample}")
        qw, qx, qy, qz = values[_Q0:_Q1]
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise ValueError(
                f"x has a quaternion of norm {norm:.3f}; expected a unit quaternion "
                f"(norm within {QUATERNION_NORM_TOLERANCE} of 1)"
            )
        whitening, offset, mean_q = self._step_tables
        mw, mx, my, mz = mean_q[step]
        sign = 1.0 if qw * mw + qx * mx + qy * my + qz * mz >= 0.0 else -1.0
        # Rescaling a quaternion that is unit to rounding changes nothing that matters;
        # a flip alone is exact, so q and -q give identical distances.
        scale = sign if abs(norm - 1.0) <= 1e-12 else sign / norm
        if scale != 1.0:
            sample = sample.copy()
            sample[_Q0:_Q1] *= scale
        z = (whitening[step].dot(sample) - offset[step]).tolist()
        return math.hypot(*z[_P0]), math.hypot(*z[_P1]), math.hypot(*z[_P2])


@functools.cache
def _thread_controller() -> ThreadpoolController:
    # Built once: finding the loaded BLAS and OpenMP libraries takes about 15 ms.
    return ThreadpoolController()


def _fit_threads() -> contextlib.AbstractContextManager:
    """Limit BLAS and OpenMP to FIT_THREADS threads for the duration of a fit."""
    if FIT_THREADS is None:
        return contextlib.nullcontext()
    return _thread_controller().limit(limits=FIT_THREADS)


def min_trial_steps(rate_hz: float) -> int:
    """The fewest samples a trial needs: one second, and one more than the monitor's run."""
    return max(DEFAULT_CONSECUTIVE + 1, math.ceil(rate_hz))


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
            raise ValueError(
                f"cov must be positive definite in every {name} block"
            ) from None
        whitening[:, part, part] = np.linalg.inv(lower)
    return whitening


def _distances(mean: np.ndarray, whitening: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Distances (..., N, 3) of series x (..., N, 15) on the model's axis."""
    x = np.array(x, dtype=np.float64, copy=True)
    dots = np.sum(x[..., _Q0:_Q1] * mean[:, _Q0:_Q1], axis=-1, keepdims=True)
    x[..., _Q0:_Q1] *= np.where(dots < 0.0, -1.0, 1.0)
    z = np.matmul(whitening, (x - mean)[..., None])[..., 0]
    return np.sqrt((z * z) @ _GROUPING.T)


def _thresholds(
    mean: np.ndarray, whitening: np.ndarray, trials: Sequence[np.ndarray], *, floor: bool = True
) -> dict[str, float]:
    """Eqs. 3-4: per modality the largest distance over all steps of all trials, never
    below :data:`MIN_THRESHOLDS` when ``floor``."""
    largest = _distances(mean, whitening, np.stack(trials)).max(axis=(0, 1))
    return {
        name: max(float(value), MIN_THRESHOLDS[name]) if floor else float(value)
        for name, value in zip(_NAMES, largest, strict=True)
    }


def _encode(
    trials: Sequence[np.ndarray],
    *,
    rate_hz: float,
    components_per_second: float,
    seed: int,
    noise_floor: np.ndarray,
    name: str,
    threshold_floor: bool = True,
) -> ActionModel:
    """GMM, GMR, regularisation and thresholds for trials already on one time axis.

    ``name`` is the argument the trials came from, for the errors.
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
    raw = _thresholds(mean, whitening, trials, floor=False)
    thresholds = _thresholds(mean, whitening, trials, floor=threshold_floor)
    _check_encoding(trials, name, whitening=whitening, thresholds=np.array([*thresholds.values()]))
    return ActionModel(
        mean=mean,
        cov=cov,
        thresholds=thresholds,
        trials=[np.array(trial, dtype=np.float64) for trial in trials],
        rate_hz=rate_hz,
        components_per_second=components_per_second,
        seed=seed,
        noise_floor=noise_floor,
        whitening=whitening,
        raw_thresholds=raw,
        threshold_floor=threshold_floor,
    )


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


def _check_params(*, rate_hz: float, components_per_second: float, seed: int) -> dict:
    for name, value in (("rate_hz", rate_hz), ("components_per_second", components_per_second)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an int in [0, 2**32), got {seed!r}")
    if not 0 <= seed < 2**32:
        raise ValueError(f"seed must be an int in [0, 2**32), got {seed}")
    return {
        "rate_hz": float(rate_hz),
        "components_per_second": float(components_per_second),
        "seed": int(seed),
    }


def _check_index(t: int, *, name: str, low: int, high: int) -> int:
    """Return ``t`` as an int if ``low <= t <= high``, else raise ValueError."""
    try:
        index = operator.index(t)
    except TypeError:
        raise ValueError(f"{name} must be an int in [{low}, {high}], got {t!r}") from None
    if not low <= index <= high:
        raise ValueError(f"{name} must be an int in [{low}, {high}], got {index}")
    return index


_SHAPES = {
    "version": "()",
    "mean": "(N, 15)",
    "cov": "(N, 15, 15)",
    "thresholds": f"({len(_NAMES)},) in order {_NAMES}",
    "trials": "(M, N, 15)",
    "rate_hz": "()",
    "components_per_second": "()",
    "seed": "()",
    "noise_floor": f"({STATE_DIM},)",
}


def _from_arrays(arrays: Mapping[str, np.ndarray]) -> ActionModel:
    missing = [key for key in _SHAPES if key not in arrays]
    if missing:
        key = missing[0]
        raise ValueError(f"arrays is missing key {key!r} (expected shape {_SHAPES[key]})")
    got = {key: np.asarray(arrays[key]) for key in _SHAPES}

    def bad(key: str, why: str = "") -> ValueError:
        detail = why or f"got shape {got[key].shape}"
        return ValueError(f"arrays[{key!r}] must have shape {_SHAPES[key]}; {detail}")

    for key in ("version", "rate_hz", "components_per_second", "seed"):
        if got[key].shape != ():
            raise bad(key)
    if int(got["version"]) != FORMAT_VERSION:
        raise ValueError(
            f"arrays['version'] must be {FORMAT_VERSION}, got {got['version'].item()!r}"
        )
    mean = got["mean"]
    if mean.ndim != 2 or mean.shape[1] != STATE_DIM or len(mean) < 1:
        raise bad("mean")
    n = len(mean)
    if got["cov"].shape != (n, STATE_DIM, STATE_DIM):
        raise bad("cov", f"N = {n} from 'mean', got shape {got['cov'].shape}")
    trials = got["trials"]
    if trials.ndim != 3 or trials.shape[1:] != (n, STATE_DIM) or len(trials) < 1:
        raise bad("trials", f"N = {n} from 'mean', got shape {trials.shape}")
    if got["thresholds"].shape != (len(_NAMES),):
        raise bad("thresholds")
    for key in ("cov", "thresholds", "noise_floor"):
        if not np.isfinite(got[key]).all():
            raise bad(key, "got NaN or inf")
    if not (got["thresholds"] > 0).all():
        raise bad("thresholds", f"every threshold must be > 0, got {got['thresholds']}")
    floor = check_noise_floor(got["noise_floor"], name="arrays['noise_floor']")
    # Validate only: renormalising quaternions could change the last bit of saved data.
    check_states(mean, name="arrays['mean']")
    for i, trial in enumerate(trials):
        check_states(trial, name=f"arrays['trials'][{i}]")
    trial_list = [np.array(trial, dtype=np.float64) for trial in trials]
    params = _check_params(
        rate_hz=got["rate_hz"].item(),
        components_per_second=got["components_per_second"].item(),
        seed=got["seed"].item(),
    )
    cov = np.array(got["cov"], dtype=np.float64)
    try:
        whitening = whitening_factors(cov)
    except ValueError as error:
        raise ValueError(f"arrays['cov']: {error}") from None
    raw, rule = _threshold_rule(arrays)
    return ActionModel(
        mean=np.array(mean, dtype=np.float64),
        cov=cov,
        thresholds=dict(zip(_NAMES, got["thresholds"].astype(np.float64).tolist(), strict=True)),
        trials=trial_list,
        noise_floor=floor,
        whitening=whitening,
        raw_thresholds=raw,
        threshold_floor=rule,
        **params,
    )


def _threshold_rule(arrays: Mapping[str, np.ndarray]) -> tuple[dict[str, float] | None, bool]:
    """The saved raw thresholds (None: compute them) and floor rule (True if not saved)."""
    raw = None
    if "raw_thresholds" in arrays:
        values = np.asarray(arrays["raw_thresholds"])
        if values.shape != (len(_NAMES),) or not np.isfinite(values).all() or (values < 0).any():
            raise ValueError(
                f"arrays['raw_thresholds'] must have shape ({len(_NAMES)},) in order {_NAMES}, "
                f"finite and >= 0; got {values!r}"
            )
        raw = dict(zip(_NAMES, values.astype(np.float64).tolist(), strict=True))
    rule = True
    if "threshold_floor" in arrays:
        flag = np.asarray(arrays["threshold_floor"])
        if flag.shape != () or flag.item() not in (0, 1):
            raise ValueError(f"arrays['threshold_floor'] must be 0 or 1, got {flag!r}")
        rule = bool(flag.item())
    return raw, rule
