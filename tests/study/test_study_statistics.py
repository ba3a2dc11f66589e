"""Cochran's Q and McNemar's test against their formulas."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.study import cochrans_q, mcnemar


def test_cochrans_q_matches_the_formula():
    outcomes = np.array([[1, 1, 0], [1, 0, 0], [1, 1, 1], [0, 0, 0], [1, 0, 0]])
    q, p = cochrans_q(outcomes)
    assert q == pytest.approx(14 / 3)  # 2 (3 * 21 - 49) / (21 - 15)
    assert p == pytest.approx(np.exp(-q / 2))  # chi-square with 2 degrees of freedom
    assert cochrans_q(np.ones((4, 3))) == (0.0, 1.0)


def test_mcnemar_is_the_exact_binomial_test_on_discordant_pairs():
    a = np.array([1] * 8 + [0] + [1] * 3 + [0] * 2)
    b = np.array([0] * 8 + [1] + [1] * 3 + [0] * 2)
    assert mcnemar(a, b) == (8, 1, pytest.approx(2 * 10 / 512))
    assert mcnemar(a, a)[2] == 1.0
