"""Weighted strategies (paper Algorithms 2 and 3; docs/MODEL.md "The weighted random generator")."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chisquare

from common.search.strategies import (
    StrategyKind,
    StrategyMix,
    all_mixes,
    strategy_weight,
    strategy_weights,
    weighted_random_value,
)

KINDS = list(StrategyKind)


@pytest.mark.parametrize(
    ("value", "max_value", "kind", "expected"),
    [
        (1.0, 4.0, StrategyKind.ARITHMETIC, 0.75),
        (4.0, 4.0, StrategyKind.ARITHMETIC, 0.0),
        (2.0, 0.0, StrategyKind.ARITHMETIC, 1.0),
        (4.0, 9.0, StrategyKind.HARMONIC, 0.25),
        (0.0, 9.0, StrategyKind.HARMONIC, 1e9),
        (3.0, 9.0, StrategyKind.GEOMETRIC, 0.125),
        (7.0, 9.0, StrategyKind.CONSTANT, 1.0),
    ],
)
def test_strategy_weight_is_algorithm_2(value: float, max_value: float, kind: StrategyKind, expected: float) -> None:
    """Algorithm 2: arithmetic (max - v) / max (1 when max is 0), harmonic 1 / v (floored at 1e-9),
    geometric 2^-v, constant 1."""
    assert strategy_weight(value, max_value, kind) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("values", "kind", "max_value", "expected"),
    [
        ([1, 2, 3, 4], StrategyKind.ARITHMETIC, None, [1 / 2, 1 / 3, 1 / 6, 0.0]),  # (4 - v)/4 over 1.5
        ([1, 2, 3, 4], StrategyKind.ARITHMETIC, 5.0, [0.4, 0.3, 0.2, 0.1]),  # (5 - v)/5 over 2
        ([1, 2, 4], StrategyKind.HARMONIC, None, [4 / 7, 2 / 7, 1 / 7]),  # 1, 1/2, 1/4 over 7/4
        ([1, 2, 3], StrategyKind.GEOMETRIC, None, [4 / 7, 2 / 7, 1 / 7]),  # 1/2, 1/4, 1/8 over 7/8
        ([5, 1, 3], StrategyKind.CONSTANT, None, [1 / 3, 1 / 3, 1 / 3]),
        ([0, 1], StrategyKind.HARMONIC, None, [1e9 / (1e9 + 1), 1 / (1e9 + 1)]),  # 1/max(v, 1e-9)
        ([3], StrategyKind.ARITHMETIC, None, [1.0]),  # zero total -> uniform
        ([2, 2], StrategyKind.ARITHMETIC, None, [0.5, 0.5]),  # zero total -> uniform
    ],
)
def test_strategy_weights_hand_computed(
    values: list[float], kind: StrategyKind, max_value: float | None, expected: list[float]
) -> None:
    """Normalised weights equal the hand-computed Algorithm 2 costs divided by their total."""
    weights = strategy_weights(np.array(values, float), kind, max_value)
    np.testing.assert_allclose(weights, expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("kind", KINDS)
def test_strategy_weights_match_scalar_algorithm(kind: StrategyKind) -> None:
    """The vector form is the scalar Algorithm 2 with max = the largest value, normalised."""
    values = np.array([0.5, 1.0, 2.5, 3.0, 4.0])
    raw = np.array([strategy_weight(v, values.max(), kind) for v in values])
    np.testing.assert_allclose(strategy_weights(values, kind), raw / raw.sum(), rtol=1e-12)


def test_geometric_is_shift_invariant_and_does_not_underflow() -> None:
    """Geometric weights depend only on differences of values: 2^-(v - v_min), so values around
    2000 (where 2^-v underflows to 0) give the same distribution as values around 1."""
    near = strategy_weights(np.array([1.0, 2.0, 3.0]), StrategyKind.GEOMETRIC)
    far = strategy_weights(np.array([2001.0, 2002.0, 2003.0]), StrategyKind.GEOMETRIC)
    np.testing.assert_allclose(far, near, rtol=1e-12)
    np.testing.assert_allclose(near, [4 / 7, 2 / 7, 1 / 7], rtol=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_strategy_weights_sum_to_one_and_empty_stays_empty(kind: StrategyKind) -> None:
    """Weights are a distribution (non-negative, sum 1); no candidates give no weights."""
    weights = strategy_weights(np.array([0.0, 0.3, 7.0, 7.0, 60.0]), kind)
    assert (weights >= 0).all() and weights.sum() == pytest.approx(1.0)
    assert strategy_weights(np.array([]), kind).size == 0


def test_weighted_random_value_frequencies_fit_weights() -> None:
    """Algorithm 3 draws each value with probability proportional to its cost (chi-square)."""
    rng = np.random.default_rng(7)
    values = np.array([10, 20, 30, 40])
    costs = np.array([4.0, 2.0, 1.0, 1.0])
    draws = np.array([weighted_random_value(values, costs, rng) for _ in range(20_000)])
    observed = np.array([(draws == v).sum() for v in values])
    assert observed.sum() == draws.size
    assert chisquare(observed, costs / costs.sum() * draws.size).pvalue > 1e-4


def test_weighted_random_value_zero_weight_and_zero_total() -> None:
    """A zero-cost value is not drawn while others have weight; a zero total draws uniformly."""
    rng = np.random.default_rng(3)
    values = np.array([10, 20, 30])
    assert {weighted_random_value(values, np.array([0.0, 1.0, 0.0]), rng) for _ in range(500)} == {20}
    draws = [weighted_random_value(values, np.zeros(3), rng) for _ in range(3000)]
    observed = np.array([draws.count(v) for v in values])
    assert chisquare(observed).pvalue > 1e-4


def test_mix_parse_round_trip_and_all_mixes() -> None:
    """A mix prints as nus,dus,dgs and parses back; all_mixes lists the 64 mixes once, the
    paper's best (geometric, harmonic, harmonic) first."""
    mixes = all_mixes()
    assert len(mixes) == 64 == len(set(mixes))
    assert mixes[0] == StrategyMix.paper_best() == StrategyMix.parse("geometric, harmonic, harmonic")
    for mix in mixes:
        assert StrategyMix.parse(str(mix)) == mix
    with pytest.raises(ValueError):
        StrategyMix.parse("geometric,harmonic")
