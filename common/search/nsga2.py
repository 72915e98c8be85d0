"""NSGA-II machinery (Deb et al. 2002; paper section 3.3): constrained (mu + lambda) survival,
crowding distance and binary tournament, plus SBX and polynomial mutation for real vectors.

Generic: nothing here knows about missions, so the DTLZ benchmark (`bench/dtlz.py`) runs the
very same survival and selection as the planner.

Constraint handling follows the paper: every valid plan (0 violations) beats every invalid one;
invalid plans are ranked by their violation count alone (fewer first), their objectives are
never read. Valid plans are ranked by Pareto fronts (`moocore.pareto_rank`) and, within a
front, by crowding distance (larger first). Remaining ties go to the lower index (stable).
"""
from __future__ import annotations

import moocore
import numpy as np

__all__ = [
    "rank_and_crowding",
    "survival_order",
    "survive",
    "crowding_distance",
    "tournament",
    "sbx_crossover",
    "polynomial_mutation",
]


def crowding_distance(objectives: np.ndarray) -> np.ndarray:
    """Crowding distance of the points of ONE front, vectorised over objectives.

    objectives (N, M) float -> (N,) float64. For each objective the points are sorted (stably);
    the two extremes get +inf, every other point adds (next - previous) / (max - min) of its
    neighbours along that objective. An objective whose values are all equal adds nothing.
    (DEAP also divides by M; a constant factor that changes no comparison.) Fronts of at most
    two points are all +inf.
    """
    points = np.asarray(objectives, dtype=np.float64)
    n, m = points.shape
    if n <= 2:
        return np.full(n, np.inf)
    order = np.argsort(points, axis=0, kind="stable")  # (N, M)
    ranked = np.take_along_axis(points, order, axis=0)  # (N, M) sorted per column
    span = ranked[-1] - ranked[0]  # (M,)
    live = span > 0
    gaps = np.zeros((n, m))
    gaps[1:-1, live] = (ranked[2:, live] - ranked[:-2, live]) / span[live]
    gaps[0, live] = np.inf
    gaps[-1, live] = np.inf
    distance = np.zeros((n, m))
    np.put_along_axis(distance, order, gaps, axis=0)  # back to the points' own order
    return distance.sum(axis=1)


def rank_and_crowding(
    objectives: np.ndarray, violations: np.ndarray, n_needed: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Constrained NSGA-II rank and crowding of a pool.

    objectives (N, M) float (read for valid rows only), violations (N,) int >= 0.
    Returns rank (N,) int64 and crowding (N,) float64:
      * valid rows: rank = Pareto front index (0 = non-dominated), crowding within the front;
      * invalid rows: rank = F + dense rank of the violation count (F = number of valid fronts),
        so fewer violations rank better; crowding 0 (objectives of invalid plans mean nothing).
    With `n_needed`, crowding is only computed for the fronts that survival can reach (the
    first fronts holding at least `n_needed` rows); the others get crowding 0.
    """
    violations = np.asarray(violations)
    n = violations.shape[0]
    rank = np.zeros(n, dtype=np.int64)
    crowding = np.zeros(n, dtype=np.float64)
    valid = violations == 0
    valid_index = np.flatnonzero(valid)
    n_fronts = 0
    if valid_index.size:
        points = np.asarray(objectives, dtype=np.float64)[valid_index]
        front_of = np.asarray(moocore.pareto_rank(points), dtype=np.int64)
        rank[valid_index] = front_of
        n_fronts = int(front_of.max()) + 1
        limit = n if n_needed is None else n_needed
        counts = np.bincount(front_of, minlength=n_fronts)
        # Visit fronts in order until enough rows are covered (the last one is split by crowding).
        by_front = np.argsort(front_of, kind="stable")
        starts = np.concatenate(([0], np.cumsum(counts)))
        for f in range(n_fronts):
            if starts[f] >= limit:
                break
            members = by_front[starts[f] : starts[f + 1]]
            crowding[valid_index[members]] = crowding_distance(points[members])
    invalid_index = np.flatnonzero(~valid)
    if invalid_index.size:
        _, dense = np.unique(violations[invalid_index], return_inverse=True)
        rank[invalid_index] = n_fronts + dense.reshape(-1)
    return rank, crowding


def survival_order(rank: np.ndarray, crowding: np.ndarray) -> np.ndarray:
    """All indices (N,) from best to worst: rank ascending, then crowding descending, then index."""
    return np.lexsort((np.arange(rank.shape[0]), -crowding, rank))


def survive(objectives: np.ndarray, violations: np.ndarray, n_survivors: int) -> np.ndarray:
    """NSGA-II (mu + lambda) survival of `n_survivors` rows of a pool.

    objectives (N, M), violations (N,) -> indices (min(n_survivors, N),) int64, best first
    (the order of `survival_order`). Valid rows always beat invalid ones; invalid rows go by
    violation count, fewer first, ties to the lower index.
    """
    rank, crowding = rank_and_crowding(objectives, violations, n_needed=n_survivors)
    return survival_order(rank, crowding)[:n_survivors]


def tournament(
    rank: np.ndarray, crowding: np.ndarray, n: int, rng: np.random.Generator, size: int = 2
) -> np.ndarray:
    """`n` winners (n,) int64 of tournaments among `size` rows drawn uniformly with replacement.

    A row beats another when its rank is lower, or the ranks are equal and its crowding is
    larger; a full tie goes to the row drawn first. rank (P,), crowding (P,).
    """
    if size < 1:
        raise ValueError(f"tournament size must be at least 1, got {size}")
    candidates = rng.integers(0, rank.shape[0], size=(n, size))
    best = candidates[:, 0]
    for j in range(1, size):
        challenger = candidates[:, j]
        r_c, r_b = rank[challenger], rank[best]
        better = (r_c < r_b) | ((r_c == r_b) & (crowding[challenger] > crowding[best]))
        best = np.where(better, challenger, best)
    return best


def sbx_crossover(
    parents_a: np.ndarray,
    parents_b: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    eta: float = 15.0,
    probability: float = 0.9,
    variable_probability: float = 0.5,
) -> np.ndarray:
    """Simulated binary crossover (Deb & Agrawal 1995), bounded form, one child per pair.

    parents_a, parents_b (N, D) in [lower, upper] (D,) -> children (N, D). With `probability`
    a pair is crossed; then each variable is crossed with `variable_probability` (pymoo's
    defaults) and the child takes either of the two offspring values at random.
    """
    a = np.asarray(parents_a, dtype=np.float64)
    b = np.asarray(parents_b, dtype=np.float64)
    n, d = a.shape
    child = a.copy()
    cross = (rng.random((n, 1)) < probability) & (rng.random((n, d)) < variable_probability)
    cross &= np.abs(a - b) > 1e-14
    y1 = np.minimum(a, b)
    y2 = np.maximum(a, b)
    delta = np.where(cross, y2 - y1, 1.0)
    u = rng.random((n, d))
    pick_second = rng.random((n, d)) < 0.5

    def _betaq(beta: np.ndarray) -> np.ndarray:
        alpha = 2.0 - np.power(beta, -(eta + 1.0))
        low = u <= 1.0 / alpha
        with np.errstate(invalid="ignore", divide="ignore"):
            q_low = np.power(u * alpha, 1.0 / (eta + 1.0))
            q_high = np.power(1.0 / np.maximum(2.0 - u * alpha, 1e-300), 1.0 / (eta + 1.0))
        return np.where(low, q_low, q_high)

    beta_low = 1.0 + 2.0 * (y1 - lower) / delta
    c1 = 0.5 * ((y1 + y2) - _betaq(beta_low) * delta)
    beta_high = 1.0 + 2.0 * (upper - y2) / delta
    c2 = 0.5 * ((y1 + y2) + _betaq(beta_high) * delta)
    value = np.clip(np.where(pick_second, c2, c1), lower, upper)
    child[cross] = value[cross]
    return child


def polynomial_mutation(
    x: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    eta: float = 20.0,
    probability: float | None = None,
) -> np.ndarray:
    """Polynomial mutation (Deb & Goyal 1996), bounded form: x (N, D) -> mutated copy (N, D).

    Each variable mutates with `probability` (default 1 / D).
    """
    x = np.asarray(x, dtype=np.float64)
    n, d = x.shape
    p = 1.0 / d if probability is None else probability
    mutate = rng.random((n, d)) < p
    span = upper - lower
    delta1 = (x - lower) / span
    delta2 = (upper - x) / span
    u = rng.random((n, d))
    power = 1.0 / (eta + 1.0)
    low = u < 0.5
    xy_low = 1.0 - delta1
    val_low = 2.0 * u + (1.0 - 2.0 * u) * np.power(xy_low, eta + 1.0)
    xy_high = 1.0 - delta2
    val_high = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * np.power(xy_high, eta + 1.0)
    deltaq = np.where(low, np.power(val_low, power) - 1.0, 1.0 - np.power(val_high, power))
    out = x.copy()
    out[mutate] = np.clip(x + deltaq * span, lower, upper)[mutate]
    return out
