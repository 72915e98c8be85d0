"""Statistics of the strategy comparisons (paper section 4): mean and standard deviation per
configuration, the Kruskal-Wallis test against the constant strategy (alpha = 0.05), and a
post-hoc pairwise Mann-Whitney U test with Holm's step-down correction.

Identical samples (e.g. every run stopped at 1000 generations) make the rank tests undefined;
they are reported as p = 1 (no evidence of a difference), which is what the paper prints for
its datasets 14-16.
"""
from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["ALPHA", "Summary", "summarise", "kruskal_p", "mann_whitney_p", "sign_test_p", "holm", "pairwise_holm"]

ALPHA = 0.05


@dataclass(frozen=True, slots=True)
class Summary:
    """n samples, their mean and sample standard deviation (ddof = 1; 0 for n = 1)."""

    n: int
    mean: float
    std: float


def summarise(samples: Sequence[float]) -> Summary:
    """Mean and sample standard deviation of `samples` (NaN mean for none)."""
    values = np.asarray(samples, dtype=np.float64)
    if values.size == 0:
        return Summary(0, float("nan"), float("nan"))
    # Equal samples have no spread, whatever the rounding of their mean (1e-16 otherwise).
    std = float(values.std(ddof=1)) if values.size > 1 and not np.all(values == values[0]) else 0.0
    return Summary(int(values.size), float(values.mean()), std)


def _all_identical(groups: Sequence[Sequence[float]]) -> bool:
    values = np.concatenate([np.asarray(g, dtype=np.float64) for g in groups])
    return values.size == 0 or bool(np.all(values == values[0]))


def kruskal_p(*groups: Sequence[float]) -> float:
    """Kruskal-Wallis H test p-value of two or more groups (scipy, tie-corrected); 1.0 when
    every value is identical; NaN when fewer than two non-empty groups."""
    live = [g for g in groups if len(g)]
    if len(live) < 2:
        return float("nan")
    if _all_identical(live):
        return 1.0
    return float(stats.kruskal(*live).pvalue)


def mann_whitney_p(a: Sequence[float], b: Sequence[float]) -> float:
    """Two-sided Mann-Whitney U test p-value (scipy's default method); 1.0 when every value
    is identical; NaN when a sample is empty."""
    if not len(a) or not len(b):
        return float("nan")
    if _all_identical([a, b]):
        return 1.0
    return float(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)


def sign_test_p(ahead: int, behind: int) -> float:
    """Two-sided sign test p-value: `ahead` wins against `behind` losses (ties left out), as
    likely either way under the null (scipy's exact binomial test); 1.0 with no wins or losses."""
    if ahead + behind == 0:
        return 1.0
    return float(stats.binomtest(ahead, ahead + behind, 0.5).pvalue)


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (m,), in the input order: sort ascending, multiply
    the i-th smallest (0-based) by (m - i), take the running maximum, clip to 1. NaNs stay NaN
    and do not count in m."""
    p = np.asarray(p_values, dtype=np.float64)
    adjusted = np.full(p.shape, np.nan)
    live = np.flatnonzero(~np.isnan(p))
    m = live.size
    if m == 0:
        return adjusted
    order = live[np.argsort(p[live], kind="stable")]
    scaled = np.minimum(1.0, np.maximum.accumulate(p[order] * (m - np.arange(m))))
    adjusted[order] = scaled
    return adjusted


def pairwise_holm(groups: Mapping[str, Sequence[float]]) -> dict[tuple[str, str], float]:
    """Mann-Whitney p-values of every pair of groups, Holm-adjusted over the pairs; keys are
    (a, b) in the mapping's order."""
    pairs = list(itertools.combinations(groups, 2))
    raw = [mann_whitney_p(groups[a], groups[b]) for a, b in pairs]
    return {pair: float(value) for pair, value in zip(pairs, holm(raw))}
