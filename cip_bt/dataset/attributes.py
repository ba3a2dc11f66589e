"""The attributes of a demonstration file, read as the type each must have.

Each function returns the value or None when the attribute is absent, and refuses a
value of another type with :class:`~cip_bt.errors.DatasetError` naming the file, the
object and the key. JSON is measured for depth before it is parsed.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from cip_bt.dataset.access import FileAccess
from cip_bt.dataset.limits import check_count, json_depth
from cip_bt.errors import DatasetError


def _where(access: FileAccess, where: str, key: str) -> str:
    return f"{access.path}: {where or '/'}.attrs[{key!r}]"


def _scalar(value: Any) -> Any:
    if isinstance(value, np.ndarray) and value.shape in ((), (1,)):
        return value.reshape(()).item()
    if isinstance(value, np.generic):
        return value.item()
    return value


def text(access: FileAccess, where: str, key: str) -> str | None:
    """A string attribute (bytes are decoded as UTF-8)."""
    value = _scalar(access.attribute(where, key))
    if value is None:
        return None
    if isinstance(value, bytes):
        try:
            return value.decode("utf-8")
        except UnicodeDecodeError:
            raise DatasetError(f"{_where(access, where, key)}: not UTF-8 text") from None
    if not isinstance(value, str):
        raise DatasetError(f"{_where(access, where, key)}: expected text, got {value!r}"[:300])
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise DatasetError(f"{_where(access, where, key)}: not UTF-8 text") from None
    return value


def integer(access: FileAccess, where: str, key: str, *, minimum: int = 0) -> int | None:
    """An integer attribute, at least ``minimum``."""
    value = _scalar(access.attribute(where, key))
    if value is None:
        return None
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise DatasetError(
            f"{_where(access, where, key)}: expected an integer >= {minimum}, got {value!r}"[:300]
        )
    return value


def number(access: FileAccess, where: str, key: str) -> float | None:
    """A finite, positive number attribute (a rate)."""
    value = _scalar(access.attribute(where, key))
    if value is None:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value <= 0
    ):
        raise DatasetError(
            f"{_where(access, where, key)}: expected a positive number, got {value!r}"[:300]
        )
    return float(value)


def json_value(access: FileAccess, where: str, key: str, *, kind: type) -> Any:
    """A JSON attribute whose top level is ``kind`` (dict or list), depth checked first."""
    raw = _scalar(access.attribute(where, key))
    if raw is None:
        return None
    here = _where(access, where, key)
    if isinstance(raw, str):
        try:
            raw = raw.encode("utf-8")
        except UnicodeEncodeError:  # h5py decodes bad bytes with surrogates
            raise DatasetError(f"{here}: is not JSON (not UTF-8 text)") from None
    if not isinstance(raw, bytes):
        raise DatasetError(f"{here}: expected JSON text, got {raw!r}"[:300])
    check_count(json_depth(raw), access.limits.max_json_depth, name="max_json_depth", where=here)
    try:
        value = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DatasetError(f"{here}: is not JSON ({exc})") from None
    if not isinstance(value, kind):
        raise DatasetError(
            f"{here}: expected a JSON {'object' if kind is dict else 'array'}, "
            f"got {type(value).__name__}"
        )
    return value
