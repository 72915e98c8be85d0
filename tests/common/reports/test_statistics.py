"""Tests of `common.reports.statistics` on known samples against scipy and hand-computed values."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from common.reports.statistics import holm, kruskal_p, mann_whitney_p, pairwise_holm, sign_test_p, summarise

A = [0.71, 0.72, 0.69, 0.74, 0.70, 0.73, 0.72, 0.68, 0.71, 0.70]
B = [0.75, 0.77, 0.74, 0.78, 0.76, 0.79, 0.75, 0.74, 0.77, 0.76]
C = [0.70, 0.71, 0.73, 0.72, 0.69, 0.74, 0.75, 0.71, 0.70, 0.72]


def test_summary_by_hand() -> None:
    """Mean and sample std (ddof 1) of 1, 2, 3, 4: 2.5 and sqrt(5/3)."""
    s = summarise([1, 2, 3, 4])
    assert (s.n, s.mean) == (4, 2.5)
    assert s.std == pytest.approx(math.sqrt(5 / 3))
    assert summarise([7]).std == 0.0
    assert math.isnan(summarise([]).mean)


def test_kruskal_matches_scipy() -> None:
    """The p-value is scipy.stats.kruskal's, ties included; identical samples give 1."""
    assert kruskal_p(A, B, C) == pytest.approx(stats.kruskal(A, B, C).pvalue)
    tied = [[1, 1, 2, 2], [2, 3, 3, 3]]
    assert kruskal_p(*tied) == pytest.approx(stats.kruskal(*tied).pvalue)
    assert kruskal_p([1000] * 10, [1000] * 10) == 1.0
    assert kruskal_p(A, B) < 0.05 < kruskal_p(A, C)


def test_mann_whitney_matches_scipy() -> None:
    """Two-sided Mann-Whitney U p-value as scipy computes it."""
    assert mann_whitney_p(A, B) == pytest.approx(stats.mannwhitneyu(A, B, alternative="two-sided").pvalue)
    assert mann_whitney_p([5, 5], [5, 5]) == 1.0


def test_holm_by_hand() -> None:
    """p = (0.01, 0.04, 0.03, 0.005), m = 4: sorted 0.005, 0.01, 0.03, 0.04 scaled by 4, 3, 2,
    1 -> 0.02, 0.03, 0.06, 0.04 -> running max 0.02, 0.03, 0.06, 0.06, back in input order."""
    assert holm([0.01, 0.04, 0.03, 0.005]).tolist() == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.2, 0.9]).tolist() == pytest.approx([0.4, 0.9])
    assert holm([0.5, 0.9]).tolist() == pytest.approx([1.0, 1.0])
    adjusted = holm([0.01, float("nan")])
    assert adjusted[0] == pytest.approx(0.01) and np.isnan(adjusted[1])


def test_pairwise_holm() -> None:
    """Every pair appears once; values are Holm-adjusted Mann-Whitney p-values."""
    result = pairwise_holm({"a": A, "b": B, "c": C})
    assert list(result) == [("a", "b"), ("a", "c"), ("b", "c")]
    raw = [stats.mannwhitneyu(x, y).pvalue for x, y in ((A, B), (A, C), (B, C))]
    assert list(result.values()) == pytest.approx(holm(raw).tolist())


def test_sign_test_by_hand() -> None:
    """Two-sided: 2 P(X >= k) for X ~ Binomial(n, 1/2); 15 of 16 is 2 (16 + 1) / 2^16."""
    from math import comb

    assert sign_test_p(15, 1) == pytest.approx(2 * 17 / 2**16)
    assert sign_test_p(12, 4) == pytest.approx(2 * sum(comb(16, k) for k in range(12, 17)) / 2**16)
    assert sign_test_p(4, 12) == sign_test_p(12, 4)
    assert sign_test_p(3, 3) == 1.0 and sign_test_p(0, 0) == 1.0
