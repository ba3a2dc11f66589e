"""Cochran's Q, McNemar's test, Holm's adjustment and Wilson intervals against their formulas."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.study import cochrans_q, mcnemar
from cip_bt.study.statistics import fewest_discordant, holm, wilson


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


def test_holm_multiplies_by_the_remaining_count_and_never_decreases():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.001]) == pytest.approx([0.5, 0.002])
    assert holm([0.9, 0.8, 0.7]) == pytest.approx([1.0, 1.0, 1.0])


def test_wilson_intervals_match_the_score_formula_and_stay_inside_zero_and_one():
    low, high = wilson(7, 21)
    assert (low, high) == pytest.approx((0.1719, 0.5463), abs=1e-4)  # by hand, z = 1.96
    assert wilson(0, 21)[0] == 0.0 and 0.1 < wilson(0, 21)[1] < 0.2
    assert wilson(21, 21)[1] == 1.0 and 0.8 < wilson(21, 21)[0] < 0.9
    with pytest.raises(ValueError, match="successes must be in"):
        wilson(22, 21)


def test_fewest_discordant_pairs_are_the_first_count_the_exact_test_rejects():
    for alpha, count in ((0.05, 6), (0.001, 11)):
        assert fewest_discordant(alpha) == count
        assert mcnemar(np.ones(count), np.zeros(count))[2] < alpha
        assert mcnemar(np.ones(count - 1), np.zeros(count - 1))[2] >= alpha
    with pytest.raises(ValueError, match="alpha must be in"):
        fewest_discordant(1.5)
