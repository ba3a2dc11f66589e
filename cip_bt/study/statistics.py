"""The study's tests on paired binary outcomes (Sect. 6.1.4): Cochran's Q and McNemar,
Holm's adjustment of the post-hoc p-values, and Wilson intervals for success rates."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import binomtest, chi2


def cochrans_q(outcomes: np.ndarray) -> tuple[float, float]:
    """Cochran's Q test on binary outcomes, users x methods; returns (Q, p).

    Q = (k - 1) (k sum_j C_j^2 - N^2) / (k N - sum_i R_i^2) with column totals C_j, row
    totals R_i and grand total N; chi-square with k - 1 degrees of freedom. When every
    user has the same outcome under every method, Q is undefined; (0, 1) is returned.
    """
    x = np.asarray(outcomes, dtype=float)
    k = x.shape[1]
    rows, cols, total = x.sum(axis=1), x.sum(axis=0), x.sum()
    denominator = k * total - (rows**2).sum()
    if denominator == 0:
        return 0.0, 1.0
    q = (k - 1) * (k * (cols**2).sum() - total**2) / denominator
    return float(q), float(chi2.sf(q, k - 1))


def mcnemar(a: ArrayLike, b: ArrayLike) -> tuple[int, int, float]:
    """Exact McNemar test of paired binary outcomes (arrays or sequences of bools).

    Returns the counts of users successful only with ``a`` and only with ``b``, and the
    two-sided exact binomial p-value on those discordant pairs.
    """
    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    only_a, only_b = int((a & ~b).sum()), int((~a & b).sum())
    n = only_a + only_b
    p = 1.0 if n == 0 else float(binomtest(only_a, n, 0.5).pvalue)
    return only_a, only_b, p


def fewest_discordant(alpha: float) -> int:
    """The fewest discordant pairs, all one way, at which exact McNemar gives p < ``alpha``.

    With them all one way, p = 2 / 2^d; any split with pairs the other way needs more,
    and a larger difference in successes. So a significant difference at ``alpha`` among
    n paired users means rates at least this many users, over n, apart.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")
    count = 1
    while 2.0 * 0.5**count >= alpha:
        count += 1
    return count


def wilson(successes: int, n: int, *, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % by default).

    Better than the normal approximation at the small counts and extreme rates of a
    study (it stays inside [0, 1] and is not empty at 0 or n successes).
    """
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, {n}], got {successes}")
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z / denominator * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of ``p_values`` (family-wise error), in their order.

    The i-th smallest p is multiplied by (m - i + 1); adjusted values never decrease
    along the sorted order and never exceed 1.
    """
    p = np.asarray(p_values, dtype=float)
    m = len(p)
    order = np.argsort(p, kind="stable")
    adjusted = np.empty(m)
    running = 0.0
    for rank, index in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[index]))
        adjusted[index] = running
    return adjusted.tolist()
