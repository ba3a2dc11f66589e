"""Checking scalar arguments: TypeError for a wrong type, ValueError for a bad value.

:func:`check_scalar` follows scikit-learn's ``sklearn.utils.check_scalar``: one call per
argument, naming it in the message. Unlike Python's own numbers, ``True`` and ``False``
are never accepted as numbers, and numbers must be finite unless ``finite=False``.
"""

from __future__ import annotations

import math
import numbers
from typing import Any, TypeVar

import numpy as np

__all__ = ["check_scalar"]

T = TypeVar("T")

_BOUNDARIES = ("both", "left", "right", "neither")
_WORDS = {
    numbers.Integral: "an int",
    numbers.Real: "a number",
    int: "an int",
    float: "a number",
    str: "a str",
}


def check_scalar(
    x: T,
    name: str,
    target_type: type | tuple[type, ...],
    *,
    min_val: float | None = None,
    max_val: float | None = None,
    include_boundaries: str = "both",
    finite: bool = True,
) -> T:
    """Return ``x`` if it is of ``target_type`` and within the bounds; raise otherwise.

    Args:
        x: the value to check.
        name: the argument's name, for the messages.
        target_type: the accepted type(s). ``int`` and ``numbers.Integral`` accept any
            integer (numpy's too); ``float`` and ``numbers.Real`` any real number; a
            bool is never a number.
        min_val: the lower bound, or None.
        max_val: the upper bound, or None.
        include_boundaries: which bounds ``x`` may equal: "both", "left", "right" or
            "neither" (as in scikit-learn).
        finite: whether a number must be finite (NaN and infinities refused).

    Returns:
        ``x``, unchanged.

    Raises:
        TypeError: ``x`` is not of ``target_type``.
        ValueError: ``x`` is out of the bounds or not finite, or
            ``include_boundaries`` is not one of the four.
    """
    if include_boundaries not in _BOUNDARIES:
        raise ValueError(
            f"include_boundaries must be one of {', '.join(_BOUNDARIES)}, "
            f"got {include_boundaries!r}"
        )
    types = target_type if isinstance(target_type, tuple) else (target_type,)
    if not _is_instance(x, types):
        raise TypeError(f"{name} must be {_describe(types)}, got {type(x).__name__} {_shown(x)}")
    if not _is_number(x):
        return x
    value: Any = x
    if finite and not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {x!r}")
    if min_val is None and max_val is None:
        return x
    low_open = include_boundaries in ("right", "neither")
    high_open = include_boundaries in ("left", "neither")
    inside = value == value  # NaN lies in no interval
    if min_val is not None:
        inside = inside and (value > min_val if low_open else value >= min_val)
    if max_val is not None:
        inside = inside and (value < max_val if high_open else value <= max_val)
    if not inside:
        interval = _interval(min_val, max_val, low_open, high_open)
        raise ValueError(f"{name} must be {interval}, got {x!r}")
    return x


def _is_instance(x: Any, types: tuple[type, ...]) -> bool:
    if isinstance(x, (bool, np.bool_)):
        return bool in types
    for kind in types:
        if kind in (int, numbers.Integral) and isinstance(x, numbers.Integral):
            return True
        if kind in (float, numbers.Real) and isinstance(x, numbers.Real):
            return True
        if isinstance(x, kind):
            return True
    return False


def _shown(x: Any) -> str:
    shown = repr(x)
    return shown if len(shown) <= 40 else shown[:37] + "..."


def _is_number(x: Any) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def _describe(types: tuple[type, ...]) -> str:
    return " or ".join(_WORDS.get(kind, f"a {kind.__name__}") for kind in types)


def _interval(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low}"
    return f"{'<' if high_open else '<='} {high}"
