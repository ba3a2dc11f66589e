"""The study's tests on paired binary outcomes (Sect. 6.1.4): Cochran's Q and McNemar."""

from __future__ import annotations

import numpy as np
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


def mcnemar(a: np.ndarray, b: np.ndarray) -> tuple[int, int, float]:
    """Exact McNemar test of paired binary outcomes.

    Returns the counts of users successful only with ``a`` and only with ``b``, and the
    two-sided exact binomial p-value on those discordant pairs.
    """
    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    only_a, only_b = int((a & ~b).sum()), int((~a & b).sum())
    n = only_a + only_b
    p = 1.0 if n == 0 else float(binomtest(only_a, n, 0.5).pvalue)
    return only_a, only_b, p
