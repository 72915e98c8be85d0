"""The engine's survival step as a swappable rule: which `population_size` plans of parents +
offspring live on, and the keys the next mating tournament reads. NSGA-II's (paper section 3.3)
is the one the planner uses; `bench/peers.py` plugs pymoo's NSGA-III and AGE-MOEA2 survivals
in its place to compare them on the same fitness, genomes and variation.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np

from .nsga2 import rank_and_crowding, survival_order

__all__ = ["ConstraintRule", "Survivors", "Survival", "nsga2_survival"]


class ConstraintRule(str, Enum):
    """How invalid plans are ranked against each other (docs/MODEL.md section 5): by their
    violation count (the paper's rule) or by their total constraint violation cv (Deb's rule
    over graded amounts). Valid plans beat invalid ones under either."""

    COUNT = "count"
    CV = "cv"


@dataclass(frozen=True, slots=True)
class Survivors:
    """The outcome of a survival over a pool of N plans.

    indices (n,) int64: distinct rows of the pool, best first by the rule's own order (an
    island's emigrants are the first ones); rank (n,) int64 and crowding (n,) float64: what the
    binary tournament of the next generation reads for those rows (lower rank wins, then larger
    crowding, then the row drawn first).
    """

    indices: np.ndarray
    rank: np.ndarray
    crowding: np.ndarray


class Survival(Protocol):
    """objectives (N, 7) float (read for valid rows only), violations (N,) >= 0 (the count, or
    cv under `ConstraintRule.CV`; 0 exactly for valid rows; fewer is better), and the number to keep -> `Survivors` of min(n_survivors, N) rows. May keep state between calls
    (a peer's running normalisation), so one instance serves one engine."""

    def __call__(self, objectives: np.ndarray, violations: np.ndarray, n_survivors: int) -> Survivors: ...


def nsga2_survival(objectives: np.ndarray, violations: np.ndarray, n_survivors: int) -> Survivors:
    """Constrained NSGA-II (mu + lambda) survival (`common.search.nsga2`): valid plans by Pareto
    front and crowding distance, then invalid ones by violation count."""
    rank, crowding = rank_and_crowding(objectives, violations, n_survivors)
    keep = survival_order(rank, crowding)[:n_survivors]
    return Survivors(keep, rank[keep], crowding[keep])
