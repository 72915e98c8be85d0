"""The weighted random generator (paper section 3.2, Algorithms 1-3): NUS, DUS and DGS tables
precomputed once per (search space, strategy mix), and numba kernels that draw from them.

Every kernel takes uniforms in [0, 1) drawn beforehand from the run's `numpy.random.Generator`
(never numba's RNG, never numpy's global state), so a run is reproducible from its seed.

Draws follow Algorithm 3 (`weightedRandomValue`: subtract each candidate's weight from
`u * total` and return the first that takes it below zero), with two precisions that the
paper leaves open: a candidate of weight 0 is never drawn while a candidate of positive weight
remains, and a zero total weight falls back to a uniform draw among the candidates (docs/MODEL.md).
Algorithm 1's DUS loop (lines 10-14) adds `weightedRandomValue(U, cDUS)` to a set until it has
`num_UAV` members, i.e. it samples without replacement with probabilities proportional to the
fixed weights cDUS; `draw_task_uavs` does exactly that without the rejections.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from common.arrays import read_only
from common.jit import njit

from common.search.space import SearchSpace
from common.search.strategies import StrategyMix, strategy_weights

__all__ = [
    "WeightTables",
    "build_weight_tables",
    "weight_tables",
    "draw_weighted",
    "draw_uav_count",
    "draw_task_uavs",
    "draw_sensor",
    "draw_assignments",
    "draw_gcs",
]



@dataclass(frozen=True, slots=True)
class WeightTables:
    """Everything the kernels need of one (search space, strategy mix). T tasks, U UAVs, G GCSs,
    S sensor types (S' = max(S, 1)); every array is read-only and C-contiguous.

    multi_uav         (T,)      bool     task may take several UAVs
    capable           (T, U)    bool     the paper's xi: u carries a sensor that can do t
    has_capable       (T,)      bool     some UAV can do t
    nus_cdf           (T, U)    float64  P(task t gets <= k UAVs) at column k - 1 (NUS, lines 4-8);
                                         a single-UAV task (or one no UAV can do) is all ones
    dus               (T, U)    float64  DUS weight of u for t (lines 10-14), normalised over the
                                         candidates, 0 elsewhere; uniform if no UAV is capable
    dus_candidate     (T, U)    bool     the capable UAVs, or every UAV if none is capable
    dgs               (U, G)    float64  DGS weight of g for u (lines 20-23), normalised
    dgs_candidate     (U, G)    bool     GCSs accepting u's type, or every GCS if none does
    has_accepting     (U,)      bool     some GCS accepts u's type
    gcs_accepts       (U, G)    bool     as in the search space
    sensor_ok         (T, U, S) bool     as in the search space
    sensor_choices    (T, U, S') int8    sensors a uniform draw picks from for (t, u): the valid
                                         ones first, or every type when (t, u) has none
    n_sensor_choices  (T, U)    int64    how many entries of `sensor_choices` count
    precedences       (K, 2)    int64    (a, b): task a must come before task b in the order
    repairable_precedences (K', 2) int64 the pairs not on a cycle (b does not lead back to a):
                                         an acyclic set that swap repair always satisfies
    precedences_acyclic bool             the precedence graph has no cycle (K' == K)
    """

    multi_uav: np.ndarray
    capable: np.ndarray
    has_capable: np.ndarray
    nus_cdf: np.ndarray
    dus: np.ndarray
    dus_candidate: np.ndarray
    dgs: np.ndarray
    dgs_candidate: np.ndarray
    has_accepting: np.ndarray
    gcs_accepts: np.ndarray
    sensor_ok: np.ndarray
    sensor_choices: np.ndarray
    n_sensor_choices: np.ndarray
    precedences: np.ndarray
    repairable_precedences: np.ndarray
    precedences_acyclic: bool


def _reachability(n_tasks: int, precedences: np.ndarray) -> np.ndarray:
    """(T, T) bool: task a reaches task b through one or more precedence pairs."""
    reach = np.zeros((n_tasks, n_tasks), bool)
    if len(precedences):
        reach[precedences[:, 0], precedences[:, 1]] = True
    while True:
        wider = reach | ((reach.astype(np.int64) @ reach.astype(np.int64)) > 0)
        if (wider == reach).all():
            return reach
        reach = wider


def build_weight_tables(space: SearchSpace, mix: StrategyMix) -> WeightTables:
    """Algorithm 1's cost vectors cNUS, cDUS and cDGS for every task and UAV, with Algorithm 2
    (`strategy_weights`) on the values docs/MODEL.md fixes: NUS v = 1..n with n the number of UAVs
    able to do the task; DUS v = distance (60 NM units) among the capable UAVs; DGS v = distance
    among the GCSs accepting the UAV's type (any GCS if none does)."""
    n_t, n_u, n_g, n_s = space.n_tasks, space.n_uavs, space.n_gcs, space.n_sensor_types
    capable = np.asarray(space.capable, bool).reshape(n_t, n_u)
    has_capable = np.asarray(capable.any(axis=1))
    multi = np.asarray(space.multi_uav, bool).reshape(n_t)

    nus_cdf = np.ones((n_t, n_u))
    dus = np.zeros((n_t, n_u))
    dus_candidate = np.where(has_capable[:, None], capable, True)
    for t in range(n_t):
        n_able = int(capable[t].sum())
        if multi[t] and n_able > 1:
            probs = strategy_weights(np.arange(1, n_able + 1, dtype=float), mix.nus)
            cdf = np.cumsum(probs)
            cdf[n_able - 1 :] = 1.0
            nus_cdf[t, :n_able] = cdf
        if has_capable[t]:
            candidates = np.flatnonzero(capable[t])
            dus[t, candidates] = strategy_weights(space.task_distance[t, candidates], mix.dus)
        elif n_u:
            dus[t] = 1.0 / n_u  # nobody can do it: a UAV drawn uniformly (docs/MODEL.md)

    accepts = np.asarray(space.gcs_accepts, bool).reshape(n_u, n_g)
    has_accepting = np.asarray(accepts.any(axis=1))
    dgs_candidate = np.where(has_accepting[:, None], accepts, True)
    dgs = np.zeros((n_u, n_g))
    for u in range(n_u):
        candidates = np.flatnonzero(dgs_candidate[u])
        if candidates.size:
            dgs[u, candidates] = strategy_weights(space.gcs_distance[u, candidates], mix.dgs)

    sensor_ok = np.asarray(space.sensor_ok, bool).reshape(n_t, n_u, n_s)
    width = max(n_s, 1)
    sensor_choices = np.zeros((n_t, n_u, width), np.int8)
    n_choices = np.zeros((n_t, n_u), np.int64)
    for t in range(n_t):
        for u in range(n_u):
            valid = np.flatnonzero(sensor_ok[t, u])
            if valid.size == 0:
                valid = np.arange(n_s)
            sensor_choices[t, u, : valid.size] = valid
            n_choices[t, u] = valid.size

    precedences = np.asarray(space.precedences, np.int64).reshape(-1, 2)
    reach = _reachability(n_t, precedences)
    on_cycle = reach[precedences[:, 1], precedences[:, 0]]  # b reaches a again (a == b included)
    return WeightTables(
        multi_uav=read_only(multi),
        capable=read_only(capable),
        has_capable=read_only(has_capable),
        nus_cdf=read_only(nus_cdf),
        dus=read_only(dus),
        dus_candidate=read_only(dus_candidate),
        dgs=read_only(dgs),
        dgs_candidate=read_only(dgs_candidate),
        has_accepting=read_only(has_accepting),
        gcs_accepts=read_only(accepts),
        sensor_ok=read_only(sensor_ok),
        sensor_choices=read_only(sensor_choices),
        n_sensor_choices=read_only(n_choices),
        precedences=read_only(precedences),
        repairable_precedences=read_only(precedences[~on_cycle]),
        precedences_acyclic=not bool(on_cycle.any()),
    )


_CACHE_SIZE = 16
_cache: "OrderedDict[tuple[int, StrategyMix], tuple[SearchSpace, WeightTables]]" = OrderedDict()


def weight_tables(space: SearchSpace, mix: StrategyMix) -> WeightTables:
    """`build_weight_tables`, memoised on the identity of `space` (a few entries, least recently
    used dropped; the cache holds the space itself, so its id cannot be reused meanwhile)."""
    key = (id(space), mix)
    hit = _cache.get(key)
    if hit is not None and hit[0] is space:
        _cache.move_to_end(key)
        return hit[1]
    tables = build_weight_tables(space, mix)
    _cache[key] = (space, tables)
    while len(_cache) > _CACHE_SIZE:
        _cache.popitem(last=False)
    return tables


# The kernels index 2-D tables by row instead of taking row slices: a numba array view costs
# tens of nanoseconds (reference counting), which dominated these loops.


@njit
def draw_weighted(weights: np.ndarray, candidate: np.ndarray, row: int, taken: np.ndarray, u: float) -> int:
    """Algorithm 3 over row `row` of weights (R, K) float64 and candidate (R, K) bool, skipping
    the entries taken (K,) bool, with one uniform u in [0, 1); -1 if no candidate is left.
    Zero total weight among the free candidates: uniform among them."""
    n_k = weights.shape[1]
    total = 0.0
    n_free = 0
    for j in range(n_k):
        if candidate[row, j] and not taken[j]:
            n_free += 1
            total += weights[row, j]
    if n_free == 0:
        return -1
    if total > 0.0:
        remaining = u * total
        last = -1
        for j in range(n_k):
            if candidate[row, j] and not taken[j] and weights[row, j] > 0.0:
                last = j
                remaining -= weights[row, j]
                if remaining < 0.0:
                    return j
        return last  # rounding: u * total at the very top
    pick = min(int(u * n_free), n_free - 1)
    for j in range(n_k):
        if candidate[row, j] and not taken[j]:
            if pick == 0:
                return j
            pick -= 1
    return -1


@njit
def draw_uav_count(nus_cdf: np.ndarray, t: int, u: float) -> int:
    """NUS (Algorithm 1 lines 4-8): the number k >= 1 of UAVs for task t, the first k with
    u < nus_cdf[t, k - 1], nus_cdf (T, U)."""
    n_u = nus_cdf.shape[1]
    for j in range(n_u):
        if u < nus_cdf[t, j]:
            return j + 1
    return max(n_u, 1)


@njit
def draw_task_uavs(
    nus_cdf: np.ndarray,
    dus: np.ndarray,
    dus_candidate: np.ndarray,
    t: int,
    u_count: float,
    u_uavs: np.ndarray,
    i: int,
    assign: np.ndarray,
    taken: np.ndarray,
) -> None:
    """Task t's UAV set in individual i (Algorithm 1 lines 3-15) into assign[i, t, :] of assign
    (N, T, U) bool: k by NUS from u_count, then k distinct UAVs by DUS without replacement, the
    j-th drawn with u_uavs[i, t, j] of u_uavs (N, T, U); taken (U,) bool is scratch."""
    n_u = assign.shape[2]
    for v in range(n_u):
        taken[v] = False
    k = draw_uav_count(nus_cdf, t, u_count)
    for j in range(k):
        pick = draw_weighted(dus, dus_candidate, t, taken, u_uavs[i, t, j])
        if pick < 0:
            break
        taken[pick] = True
    for v in range(n_u):
        assign[i, t, v] = taken[v]


@njit
def draw_sensor(sensor_choices: np.ndarray, n_sensor_choices: np.ndarray, t: int, v: int, u: float) -> int:
    """A sensor for (task t, UAV v) drawn uniformly among the first n_sensor_choices[t, v]
    entries of sensor_choices[t, v, :], tables (T, U, S') and (T, U); -1 if none."""
    n = n_sensor_choices[t, v]
    if n <= 0:
        return -1
    return int(sensor_choices[t, v, min(int(u * n), n - 1)])


@njit
def draw_assignments(
    nus_cdf: np.ndarray,
    dus: np.ndarray,
    dus_candidate: np.ndarray,
    u_count: np.ndarray,
    u_uavs: np.ndarray,
    out: np.ndarray,
) -> None:
    """Allele 1 of N individuals (Algorithm 1 lines 2-16) into out (N, T, U) bool, from the
    uniforms u_count (N, T) (NUS) and u_uavs (N, T, U) (DUS)."""
    taken = np.zeros(out.shape[2], np.bool_)
    for i in range(out.shape[0]):
        for t in range(out.shape[1]):
            draw_task_uavs(nus_cdf, dus, dus_candidate, t, u_count[i, t], u_uavs, i, out, taken)


@njit
def draw_gcs(dgs: np.ndarray, dgs_candidate: np.ndarray, u: np.ndarray, out: np.ndarray) -> None:
    """Allele 5 of N individuals (Algorithm 1 lines 20-23) by DGS into out (N, U) int16 from the
    uniforms u (N, U)."""
    none_taken = np.zeros(dgs.shape[1], np.bool_)
    for i in range(out.shape[0]):
        for v in range(out.shape[1]):
            out[i, v] = draw_weighted(dgs, dgs_candidate, v, none_taken, u[i, v])
