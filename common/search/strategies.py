"""Weighted strategies of the biased random generator (paper section 3.2, Algorithms 2 and 3).

Each strategy maps a value v (a count for NUS, a distance in units of 60 NM for DUS and DGS)
to a weight; `weighted_random_value` draws one value with probability proportional to its
weight. docs/MODEL.md fixes the numerics: geometric weights are 2^-(v - v_min) and harmonic ones
1 / max(v, 1e-9) (same distributions, no underflow, no division by zero), and a zero total
weight falls back to uniform.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from enum import Enum

import numpy as np

__all__ = [
    "StrategyKind",
    "StrategyMix",
    "strategy_weight",
    "strategy_weights",
    "weighted_random_value",
    "all_mixes",
]

_HARMONIC_FLOOR = 1e-9


class StrategyKind(str, Enum):
    CONSTANT = "constant"
    ARITHMETIC = "arithmetic"
    HARMONIC = "harmonic"
    GEOMETRIC = "geometric"


def strategy_weight(value: float, max_value: float, kind: StrategyKind) -> float:
    """Algorithm 2, `Strategy(value, max, strategy)`, exactly as the paper writes it."""
    if kind is StrategyKind.ARITHMETIC:
        return (max_value - value) / max_value if max_value > 0 else 1.0
    if kind is StrategyKind.HARMONIC:
        return 1.0 / max(value, _HARMONIC_FLOOR)
    if kind is StrategyKind.GEOMETRIC:
        return 2.0 ** (-value)
    return 1.0


def strategy_weights(values: np.ndarray, kind: StrategyKind, max_value: float | None = None) -> np.ndarray:
    """Weights of candidate `values` (K,) under `kind`, normalised to sum 1 (K,) float64.

    `max_value` is the paper's `max` (the largest value among the candidates unless given: for
    NUS the paper uses U, the number of values). Geometric weights are shifted by the smallest
    value, which leaves the distribution unchanged and avoids underflow; a zero total (e.g. the
    arithmetic weight of a single candidate at the maximum) falls back to uniform.
    """
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return values
    if kind is StrategyKind.ARITHMETIC:
        top = float(values.max()) if max_value is None else float(max_value)
        weights = (top - values) / top if top > 0 else np.ones_like(values)
    elif kind is StrategyKind.HARMONIC:
        weights = 1.0 / np.maximum(values, _HARMONIC_FLOOR)
    elif kind is StrategyKind.GEOMETRIC:
        weights = np.exp2(-(values - values.min()))
    else:
        weights = np.ones_like(values)
    total = weights.sum()
    if not np.isfinite(total) or total <= 0:
        return np.full(values.shape, 1.0 / values.size)
    return weights / total


def weighted_random_value(values: np.ndarray, weights: np.ndarray, rng: np.random.Generator) -> int:
    """Algorithm 3: one of `values` (K,) drawn with probability proportional to `weights` (K,)."""
    weights = np.asarray(weights, dtype=float)
    total = weights.sum()
    if not np.isfinite(total) or total <= 0:
        return int(values[rng.integers(len(values))])
    remaining = rng.random() * total
    cumulative = np.cumsum(weights)
    index = int(np.searchsorted(cumulative, remaining, side="left"))
    return int(values[min(index, len(values) - 1)])


@dataclass(frozen=True, slots=True)
class StrategyMix:
    """The strategies of NUS, DUS and DGS that one island uses."""

    nus: StrategyKind = StrategyKind.GEOMETRIC
    dus: StrategyKind = StrategyKind.HARMONIC
    dgs: StrategyKind = StrategyKind.HARMONIC

    @classmethod
    def paper_best(cls) -> "StrategyMix":
        """The paper's best combination (Table 5): geometric NUS, harmonic DUS and DGS."""
        return cls()

    @classmethod
    def constant(cls) -> "StrategyMix":
        """Plain NSGA-II: every draw uniform."""
        return cls(StrategyKind.CONSTANT, StrategyKind.CONSTANT, StrategyKind.CONSTANT)

    @classmethod
    def parse(cls, text: str) -> "StrategyMix":
        """From `nus,dus,dgs` names, e.g. `geometric,harmonic,harmonic`."""
        parts = [p.strip().lower() for p in text.split(",")]
        if len(parts) != 3:
            raise ValueError(f"a strategy mix is three names nus,dus,dgs; got {text!r}")
        return cls(*(StrategyKind(p) for p in parts))

    def __str__(self) -> str:
        return f"{self.nus.value},{self.dus.value},{self.dgs.value}"

    def as_tuple(self) -> tuple[str, str, str]:
        return (self.nus.value, self.dus.value, self.dgs.value)


def all_mixes() -> list[StrategyMix]:
    """The 64 mixes in the order islands take them: the paper's best first, then the others in
    the fixed order of `itertools.product` over the strategies."""
    best = StrategyMix.paper_best()
    kinds = list(StrategyKind)
    rest = [StrategyMix(*combo) for combo in itertools.product(kinds, repeat=3) if StrategyMix(*combo) != best]
    return [best, *rest]
