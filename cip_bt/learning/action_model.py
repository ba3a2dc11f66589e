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
  ``threshold_rule="eq4"`` (a rule that refine and split keep, like every rule) uses
  it alone.

The per-step whitening factors used by the monitor are computed once, at fit time
(:mod:`cip_bt.learning.distance`). A model is immutable: its arrays are read-only and
its attributes cannot be set, so the per-step distance tables it caches
(:attr:`ActionModel.step_distances`) never go stale; fitting, refining and splitting
make new models.

The steps live beside this module: :mod:`~cip_bt.learning.encoding` (GMM, GMR,
regularisation; :data:`~cip_bt.learning.encoding.FIT_THREADS`),
:mod:`~cip_bt.learning.thresholds` (Eqs. 3-4, the least thresholds, e),
:mod:`~cip_bt.learning.distance` (Eq. 2) and :mod:`~cip_bt.learning.model_arrays`
(:meth:`ActionModel.to_arrays` and back).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from cip_bt.learning.align import align, align_to, check_trial, check_trials
from cip_bt.learning.distance import (
    ExtendedStepDistances,
    StepDistances,
    distances,
    step_distances,
)
from cip_bt.learning.encoding import check_params, encode, fit_threads
from cip_bt.learning.model_arrays import FORMAT_VERSION, read_arrays
from cip_bt.learning.noise import check_noise_floor
from cip_bt.learning.thresholds import (
    DEFAULT_CONSECUTIVE,
    DEFAULT_THRESHOLD_RULE,
    MIN_THRESHOLD_PROBABILITY,
    MIN_THRESHOLDS,
    THRESHOLD_RULES,
    check_rule,
    rule_thresholds,
    thresholds,
)
from cip_bt.state import BASE_LAYOUT, CONTROL_RATE_HZ, StateLayout, layout_of_width
from cip_bt.validation import check_scalar

__all__ = [
    "FORMAT_VERSION",
    "MIN_THRESHOLDS",
    "MIN_THRESHOLD_PROBABILITY",
    "ActionModel",
    "min_trial_steps",
]

class ActionModel:
    """Mean trajectory, covariances and anomaly thresholds of one action.

    Build one with :meth:`fit` (or :meth:`refine`, :meth:`split`, :meth:`from_arrays`);
    the constructor only stores read-only copies of learned arrays. A model is
    immutable: its arrays cannot be written to and its attributes cannot be set. The
    thresholds are :attr:`thresholds`, Eq. 4's values before the floor
    :attr:`raw_thresholds` (both read-only mappings).

    Its samples have :attr:`layout`'s D dimensions: 15 (pose, wrench, gripper) in the
    base layout, 17 with a camera's feature (vision); thresholds and distances name the
    layout's modalities, in its order.

    Attributes:
        mean: mean trajectory, shape (N, D); quaternions unit and on one hemisphere.
        cov: covariances, shape (N, D, D), noise floor included.
        n_steps: N, the number of time steps.
        trials: the aligned training trials, each (N, D), as a tuple.
        rate_hz: sample rate of the trials.
        components_per_second: GMM components per second of data.
        seed: random state of the k-means initialisation of EM.
        noise_floor: per-dimension sensor-resolution standard deviation, shape (D,).
        whitening: per-step block-diagonal whitening matrices, shape (N, D, D).
        layout: the :class:`~cip_bt.state.StateLayout` of its samples (that of D).
        threshold_rule: the name of the rule that made the thresholds (one of
            :data:`~cip_bt.learning.thresholds.THRESHOLD_RULES`; kept by :meth:`refine`
            and :meth:`split`).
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
        threshold_rule: str = DEFAULT_THRESHOLD_RULE,
    ) -> None:
        self.mean = _read_only(mean)
        self.cov = _read_only(cov)
        self._thresholds = dict(thresholds)
        self.n_steps = len(mean)
        self.trials = tuple(_read_only(trial) for trial in trials)
        self.rate_hz = rate_hz
        self.components_per_second = components_per_second
        self.seed = seed
        self.noise_floor = _read_only(noise_floor)
        self.whitening = _read_only(whitening)
        self._raw_given = None if raw_thresholds is None else dict(raw_thresholds)
        self.threshold_rule = check_rule(threshold_rule)
        # The graph's checks name a width no layout has; the base layout stands in for it.
        width = self.mean.shape[-1] if self.mean.ndim else 0
        self.layout = layout_of_width(width, default=BASE_LAYOUT)
        self._frozen = True

    def __setattr__(self, name: str, value: Any) -> None:
        if getattr(self, "_frozen", False):
            raise AttributeError(
                f"an ActionModel cannot be changed ({name}); fit, refine and split make new models"
            )
        object.__setattr__(self, name, value)

    def __reduce__(self) -> tuple[Any, ...]:
        # Copies and pickles are built by the constructor: read-only again.
        return (_rebuild, (self._arguments(),))

    @property
    def thresholds(self) -> Mapping[str, float]:
        """Anomaly threshold epsilon per modality name, read-only."""
        return MappingProxyType(self._thresholds)

    @functools.cached_property
    def raw_thresholds(self) -> Mapping[str, float]:
        """Eq. 4's value per modality before the floor, read-only (computed from the
        trials when the model was not given it)."""
        raw = self._raw_given
        if raw is None:
            raw = thresholds(self.mean, self.whitening, self.trials, floor=False)
        return MappingProxyType(dict(raw))

    @functools.cached_property
    def step_distances(self) -> StepDistances | ExtendedStepDistances:
        """The per-step distance tables the monitor evaluates (built on first use)."""
        return step_distances(self.mean, self.whitening, layout=self.layout)

    def __repr__(self) -> str:
        eps = ", ".join(f"{name}={value:.3g}" for name, value in self.thresholds.items())
        return f"ActionModel(n_steps={self.n_steps}, trials={len(self.trials)}, thresholds=({eps}))"

    @property
    def std(self) -> np.ndarray:
        """Per-dimension standard deviation sqrt(diag(cov[t])), shape (N, D)."""
        return np.sqrt(np.diagonal(self.cov, axis1=1, axis2=2))

    @classmethod
    def fit(
        cls,
        trials: Sequence[np.ndarray],
        *,
        rate_hz: float = CONTROL_RATE_HZ,
        components_per_second: float = 1.0,
        seed: int = 0,
        noise_floor: np.ndarray | None = None,
        threshold_rule: str = DEFAULT_THRESHOLD_RULE,
        layout: StateLayout | None = None,
    ) -> ActionModel:
        """Encode the trials of an action.

        Args:
            trials: state series (N_i, D) of one layout; the first sets the time axis.
                Each needs at least ``consecutive + 1`` (31) samples and one second of
                data.
            rate_hz: their sample rate.
            components_per_second: GMM components per second of the first trial
                (k = max(1, round(N / rate_hz * components_per_second))).
            seed: random state of the k-means initialisation of EM.
            noise_floor: per-dimension sensor-resolution std (D,); by default the
                layout's (:func:`~cip_bt.learning.noise.default_noise_floor`).
            threshold_rule: the rule that makes the thresholds, by name (one of
                :data:`~cip_bt.learning.thresholds.THRESHOLD_RULES`): ``eq4-floor``
                (Eq. 4, never below :data:`MIN_THRESHOLDS`) by default, ``eq4`` for
                Eq. 4's value alone.
            layout: the trials' :class:`~cip_bt.state.StateLayout`; by default the one
                of the first trial's width (15: base, 17: vision).

        Raises:
            TypeError: ``threshold_rule`` not a str.
            ValueError: bad parameters or trials (see the argument descriptions), or
                trials whose encoding is not finite (values so large that the mean,
                covariances or thresholds overflow); the message names the argument.
        """
        params = check_params(
            rate_hz=rate_hz, components_per_second=components_per_second, seed=seed
        )
        rule = check_rule(threshold_rule)
        checked = check_trials(
            trials, min_steps=min_trial_steps(params["rate_hz"]), layout=layout
        )
        floor = check_noise_floor(noise_floor, layout=layout_of_width(checked[0].shape[1]))
        with fit_threads():
            aligned = align(checked, std_floor=floor)
            encoded = encode(
                aligned, noise_floor=floor, name="trials", threshold_rule=rule, **params
            )
            return cls(**encoded)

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
        checked = check_trial(
            trial, min_steps=min_trial_steps(self.rate_hz), name="trial", layout=self.layout
        )
        with fit_threads():
            warped = align_to(checked, self.mean, std_floor=self.noise_floor)
            encoded = encode(
                [*self.trials, warped],
                rate_hz=self.rate_hz,
                components_per_second=self.components_per_second,
                seed=self.seed,
                noise_floor=self.noise_floor,
                name="trial",
                threshold_rule=self.threshold_rule,
            )
        return ActionModel(**encoded)

    def split(self, t: int) -> tuple[ActionModel, ActionModel]:
        """Split at step ``t`` into a head covering [0, t) and a tail covering [t, N).

        Mean, covariances and trials are sliced (the same trajectory, no refit); each
        part's thresholds are recomputed from its own slices of the trials.

        Raises:
            TypeError: ``t`` not an int.
            ValueError: ``t`` not in (0, N).
        """
        check_scalar(t, "t", int, min_val=1, max_val=self.n_steps - 1)
        t = int(t)
        return self._part(0, t), self._part(t, self.n_steps)

    def mahalanobis(self, t: int, x: np.ndarray) -> dict[str, float]:
        """Mahalanobis distance (Eq. 2) of sample ``x`` to the mean at step ``t``.

        The quaternion of ``x`` is normalised and flipped onto the hemisphere of
        ``mean[t]`` first.

        Returns:
            Distance per modality name.

        Raises:
            TypeError: ``t`` not an int.
            ValueError: ``t`` out of [0, N), or ``x`` not a valid (D,) sample.
        """
        return dict(zip(self.layout.modalities, self.step_distances.at(t, x), strict=True))

    def mahalanobis_series(self, x: np.ndarray) -> np.ndarray:
        """Mahalanobis distances of a whole series on this model's time axis.

        Args:
            x: samples (N, D), one per step.

        Returns:
            Distances (N, M), one column per modality of the layout, in its order.
        """
        series = check_trial(x, name="x", layout=self.layout)
        if len(series) != self.n_steps:
            raise ValueError(f"x must have {self.n_steps} samples, got {len(series)}")
        return distances(self.mean, self.whitening, series)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every array and scalar needed to rebuild this model, for ``np.savez``.

        Scalars are 0-d arrays; thresholds (and Eq. 4's raw values) a vector in the
        order of the layout's modalities; the threshold rule its index in ``THRESHOLD_RULES``, and
        whether the rule has the floor as 1 or 0 (``threshold_floor``, what arrays
        saved before the rule had a name tell); trials one (M, N, D) array. Loads back
        with ``allow_pickle=False``.
        """
        names = self.layout.modalities
        return {
            "version": np.array(FORMAT_VERSION),
            "mean": self.mean.copy(),
            "cov": self.cov.copy(),
            "thresholds": np.array([self.thresholds[name] for name in names]),
            "trials": np.stack(self.trials),
            "rate_hz": np.array(float(self.rate_hz)),
            "components_per_second": np.array(float(self.components_per_second)),
            "seed": np.array(int(self.seed)),
            "noise_floor": self.noise_floor.copy(),
            "raw_thresholds": np.array([self.raw_thresholds[name] for name in names]),
            "threshold_floor": np.array(int(self.threshold_rule != "eq4")),
            "threshold_rule": np.array(THRESHOLD_RULES.index(self.threshold_rule)),
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> ActionModel:
        """Rebuild a model saved by :meth:`to_arrays`; unknown keys are ignored.

        Arrays saved before ``raw_thresholds`` and ``threshold_rule`` existed load too:
        the raw values are computed again from the trials (as they were at fit time),
        and the rule is the one they were made with (``eq4-floor``, or ``eq4`` where
        ``threshold_floor`` is 0).

        Raises:
            ValueError: a key missing or an array of the wrong shape or values; the
                message names the key and the expected shape.
        """
        return cls(**read_arrays(arrays))

    def _part(self, start: int, stop: int) -> ActionModel:
        mean = self.mean[start:stop].copy()
        whitening = self.whitening[start:stop].copy()
        trials = [trial[start:stop].copy() for trial in self.trials]
        return ActionModel(
            mean=mean,
            cov=self.cov[start:stop].copy(),
            thresholds=rule_thresholds(self.threshold_rule, mean, whitening, trials),
            trials=trials,
            rate_hz=self.rate_hz,
            components_per_second=self.components_per_second,
            seed=self.seed,
            noise_floor=self.noise_floor.copy(),
            whitening=whitening,
            raw_thresholds=thresholds(mean, whitening, trials, floor=False),
            threshold_rule=self.threshold_rule,
        )

    def _arguments(self) -> dict[str, Any]:
        return {
            "mean": self.mean,
            "cov": self.cov,
            "thresholds": self._thresholds,
            "trials": self.trials,
            "rate_hz": self.rate_hz,
            "components_per_second": self.components_per_second,
            "seed": self.seed,
            "noise_floor": self.noise_floor,
            "whitening": self.whitening,
            "raw_thresholds": self._raw_given,
            "threshold_rule": self.threshold_rule,
        }


def _rebuild(arguments: dict[str, Any]) -> ActionModel:
    return ActionModel(**arguments)


def _read_only(array: np.ndarray) -> np.ndarray:
    """A copy of ``array`` that cannot be written to."""
    copy = np.array(array, copy=True)
    copy.setflags(write=False)
    return copy


def min_trial_steps(rate_hz: float) -> int:
    """The fewest samples a trial needs: one second, and one more than the monitor's run."""
    return max(DEFAULT_CONSECUTIVE + 1, math.ceil(rate_hz))
