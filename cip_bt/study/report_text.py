"""Small formatting helpers shared by the report's sections."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np


def fmt_p(p: float) -> str:
    """A p-value as the paper writes it."""
    return "< .001" if p < 0.001 else f"{p:.3f}".replace("0.", ".", 1)


def rate_cell(cell: Mapping[str, Any]) -> str:
    """``rate % (k/n, 95 % CI lo-hi %)`` of a :meth:`~cip_bt.study.StudyResult.successes` cell."""
    low, high = cell["ci95"]
    return (
        f"{100 * cell['rate']:.0f} % ({cell['successes']}/{cell['programs']}; "
        f"{100 * low:.0f}-{100 * high:.0f})"
    )


def cm(value: float | None) -> str:
    """Metres as centimetres, or a dash."""
    return f"{100 * value:.1f} cm" if value is not None else "-"


def median(values: Iterable[float | None]) -> float:
    """The median of the finite values (None is skipped), NaN when there are none."""
    finite = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.median(finite)) if finite else float("nan")


def table(head: list[str], rows: Iterable[list[Any]]) -> list[str]:
    """A markdown table."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines
