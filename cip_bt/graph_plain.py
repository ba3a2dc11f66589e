"""Plain values: what a task graph's edit log and anomaly records may hold.

None, bool, int, finite float, str, lists and mappings with str keys, nested at most
32 deep: what YAML (and JSON) write and read back unchanged, so a graph whose edits
pass these checks saves and loads equal. A failure is a :class:`GraphError` naming
where in the value it is.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from cip_bt.errors import GraphError
from cip_bt.records import plain

_PLAIN_DEPTH = 32


def check_record(value: Any, what: str) -> dict[str, Any]:
    """The plain form (:func:`cip_bt.records.plain`) of a mapping that YAML can save.

    Raises:
        GraphError: ``value`` is not a mapping, or holds something other than None,
            bool, int, finite float, str, lists and mappings with str keys.
    """
    if not isinstance(value, Mapping):
        raise GraphError(f"{what} must be a mapping, got {type(value).__name__}")
    out = plain(dict(value))
    check_plain(out, what)
    return out


def check_plain(value: Any, what: str) -> None:
    """Raise GraphError unless ``value`` is made of None, bool, int, finite float, str,
    lists and dicts with str keys only (what YAML and JSON write and read unchanged)."""
    _check_plain(value, what, 0)


def _check_plain(value: Any, where: str, depth: int) -> None:
    if depth > _PLAIN_DEPTH:
        raise GraphError(f"{where}: nested deeper than {_PLAIN_DEPTH} levels")
    kind = type(value)
    if value is None or kind in (bool, int):
        return
    if kind is float:
        if not math.isfinite(value):
            raise GraphError(f"{where}: {value} is not finite and cannot be saved")
        return
    if kind is str:
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise GraphError(f"{where}: {value!r} is not valid Unicode text") from None
        return
    if kind is list:
        for i, item in enumerate(value):
            _check_plain(item, f"{where}[{i}]", depth + 1)
        return
    if kind is dict:
        for key, item in value.items():
            if type(key) is not str:
                raise GraphError(f"{where}: key {key!r} is not a str")
            _check_plain(key, f"{where} key {key!r}", depth + 1)
            _check_plain(item, f"{where}[{key!r}]", depth + 1)
        return
    raise GraphError(
        f"{where}: a {kind.__name__} cannot be saved (use None, bool, int, float, str, "
        f"lists and mappings)"
    )
