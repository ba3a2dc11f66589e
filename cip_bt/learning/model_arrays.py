"""An action model as plain arrays, for ``np.savez`` and saved graphs, and back.

Layout (version :data:`FORMAT_VERSION`): 0-d arrays for ``version``, ``rate_hz``,
``components_per_second`` and ``seed``; ``mean`` (N, D); ``cov`` (N, D, D);
``thresholds`` (M,) in the order of the modalities; ``trials`` (M, N, D); ``noise_floor``
(D,); ``raw_thresholds`` (M,), Eq. 4's values, ``threshold_floor`` (0-d, 1 or 0) and
``threshold_rule`` (0-d, the rule's index in ``THRESHOLD_RULES``), all optional: arrays
saved before they existed load with the raw values computed again and the rule their
floor names (``eq4-floor`` on, ``eq4`` off; the floor on if not saved). The whitening
factors are not stored: they are computed again from ``cov``. D is the width of the
model's :class:`~cip_bt.state.StateLayout` (15 base, 17 vision; layouts differ in width,
so the width names it) and M the number of its modalities.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cip_bt.learning.distance import whitening_factors
from cip_bt.learning.encoding import check_params
from cip_bt.learning.noise import check_noise_floor
from cip_bt.learning.thresholds import THRESHOLD_RULES
from cip_bt.state import BASE_LAYOUT, StateLayout, check_states, layout_of_width

__all__ = ["FORMAT_VERSION", "read_arrays"]

FORMAT_VERSION = 1
"""Version of the :meth:`ActionModel.to_arrays <cip_bt.learning.ActionModel.to_arrays>`
layout."""

def _shapes(layout: StateLayout) -> dict[str, str]:
    names = tuple(layout.modalities)
    return {
        "version": "()",
        "mean": f"(N, {layout.dim})",
        "cov": f"(N, {layout.dim}, {layout.dim})",
        "thresholds": f"({len(names)},) in order {names}",
        "trials": f"(M, N, {layout.dim})",
        "rate_hz": "()",
        "components_per_second": "()",
        "seed": "()",
        "noise_floor": f"({layout.dim},)",
    }


_SHAPES = _shapes(BASE_LAYOUT)


def read_arrays(arrays: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The checked keyword arguments of the ActionModel constructor of saved arrays.

    Raises:
        ValueError: a key missing or an array of the wrong shape, type or values; the
            message names the key and the expected shape.
    """
    missing = [key for key in _SHAPES if key not in arrays]
    if missing:
        key = missing[0]
        raise ValueError(f"arrays is missing key {key!r} (expected shape {_SHAPES[key]})")
    got = {key: np.asarray(arrays[key]) for key in _SHAPES}
    layout = _layout(got["mean"])
    _check_layout(got, layout)
    mean, trials = got["mean"], got["trials"]
    floor = check_noise_floor(got["noise_floor"], name="arrays['noise_floor']", layout=layout)
    # Validate only: renormalising quaternions could change the last bit of saved data.
    check_states(mean, name="arrays['mean']", layout=layout)
    for i, trial in enumerate(trials):
        check_states(trial, name=f"arrays['trials'][{i}]", layout=layout)
    trial_list = [np.array(trial, dtype=np.float64) for trial in trials]
    params = _params(got)
    cov = np.array(got["cov"], dtype=np.float64)
    names = tuple(layout.modalities)
    try:
        whitening = whitening_factors(cov, layout=layout)
    except ValueError as error:
        raise ValueError(f"arrays['cov']: {error}") from None
    return {
        "mean": np.array(mean, dtype=np.float64),
        "cov": cov,
        "thresholds": dict(
            zip(names, got["thresholds"].astype(np.float64).tolist(), strict=True)
        ),
        "trials": trial_list,
        "noise_floor": floor,
        "whitening": whitening,
        **_threshold_rule(arrays, names),
        **params,
    }


def _layout(mean: np.ndarray) -> StateLayout:
    """The layout of a saved mean's width; the base layout (whose shapes the check then
    names) for a width no layout has."""
    width = mean.shape[1] if mean.ndim == 2 else -1
    return layout_of_width(width, where="arrays['mean']", default=BASE_LAYOUT)


def _threshold_rule(arrays: Mapping[str, np.ndarray], names: tuple[str, ...]) -> dict[str, Any]:
    """The saved raw thresholds (None: computed again) and floor rule (on if not saved)."""
    raw = None
    if "raw_thresholds" in arrays:
        values = np.asarray(arrays["raw_thresholds"])
        if values.shape != (len(names),) or not np.isfinite(values).all() or (values < 0).any():
            raise ValueError(
                f"arrays['raw_thresholds'] must have shape ({len(names)},) in order {names}, "
                f"finite and >= 0; got {values!r}"
            )
        raw = dict(zip(names, values.astype(np.float64).tolist(), strict=True))
    floor = True
    if "threshold_floor" in arrays:
        flag = np.asarray(arrays["threshold_floor"])
        if flag.shape != () or flag.dtype.kind not in "iu" or flag.item() not in (0, 1):
            raise ValueError(f"arrays['threshold_floor'] must be 0 or 1, got {flag!r}")
        floor = bool(flag.item())
    return {"raw_thresholds": raw, "threshold_rule": _rule(arrays, floor)}


def _rule(arrays: Mapping[str, np.ndarray], floor: bool) -> str:
    """The saved rule's name; when not saved, the rule the floor flag names."""
    if "threshold_rule" not in arrays:
        return "eq4-floor" if floor else "eq4"
    code = np.asarray(arrays["threshold_rule"])
    known = range(len(THRESHOLD_RULES))
    if code.shape != () or code.dtype.kind not in "iu" or code.item() not in known:
        raise ValueError(
            f"arrays['threshold_rule'] must be an index into {THRESHOLD_RULES}, got {code!r}"
        )
    rule = THRESHOLD_RULES[int(code.item())]
    if (rule != "eq4") != floor:
        raise ValueError(
            f"arrays['threshold_rule'] {rule!r} contradicts arrays['threshold_floor'] {int(floor)}"
        )
    return rule


def _check_layout(got: Mapping[str, np.ndarray], layout: StateLayout) -> None:
    """Shapes, finiteness and the version of the arrays; ValueError naming the key."""
    shapes = _shapes(layout)
    dim, count = layout.dim, len(layout.modalities)

    def bad(key: str, why: str = "") -> ValueError:
        detail = why or f"got shape {got[key].shape}"
        return ValueError(f"arrays[{key!r}] must have shape {shapes[key]}; {detail}")

    for key in ("version", "rate_hz", "components_per_second", "seed"):
        if got[key].shape != ():
            raise bad(key)
    if int(got["version"]) != FORMAT_VERSION:
        raise ValueError(
            f"arrays['version'] must be {FORMAT_VERSION}, got {got['version'].item()!r}"
        )
    mean = got["mean"]
    if mean.ndim != 2 or mean.shape[1] != dim or len(mean) < 1:
        raise bad("mean")
    n = len(mean)
    if got["cov"].shape != (n, dim, dim):
        raise bad("cov", f"N = {n} from 'mean', got shape {got['cov'].shape}")
    trials = got["trials"]
    if trials.ndim != 3 or trials.shape[1:] != (n, dim) or len(trials) < 1:
        raise bad("trials", f"N = {n} from 'mean', got shape {trials.shape}")
    if got["thresholds"].shape != (count,):
        raise bad("thresholds")
    for key in ("cov", "thresholds", "noise_floor"):
        if not np.isfinite(got[key]).all():
            raise bad(key, "got NaN or inf")
    if not (got["thresholds"] > 0).all():
        raise bad("thresholds", f"every threshold must be > 0, got {got['thresholds']}")


def _params(got: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The scalar parameters; a value of the wrong type is a bad array (ValueError)."""
    try:
        return check_params(
            rate_hz=got["rate_hz"].item(),
            components_per_second=got["components_per_second"].item(),
            seed=got["seed"].item(),
        )
    except TypeError as exc:
        raise ValueError(f"arrays: {exc}") from None
