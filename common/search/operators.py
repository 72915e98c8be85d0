"""Crossover and mutation of WRNSGA-II (paper section 3.3, "Algorithm"), as pure functions on
whole populations: two-point crossover on the task-by-UAV alleles (1-3, cut over tasks), PMX on
the order (allele 4), two-point on the GCS and return alleles (5-6, cut over UAVs); uniform
mutation whose redraws use the weighted generator (NUS + DUS for a task's UAVs, DGS for a GCS),
and insert mutation on the order.

Randomness comes in bulk from the caller's `numpy.random.Generator`; the per-individual loops
are numba kernels over the arrays. Children are not repaired here: `common.search.variation.repair`
does that (mutation marks the sensors it wants redrawn with -1 and leaves them to repair).
"""
from __future__ import annotations

import numpy as np

from common.mission.encoding import Genomes
from common.jit import njit
from common.search.space import SearchSpace
from common.search.strategies import StrategyMix
from common.search.weighted import WeightTables, draw_task_uavs, draw_weighted, weight_tables

__all__ = [
    "draw_cuts",
    "two_point",
    "pmx",
    "pmx_one",
    "insert_mutation",
    "crossover",
    "mutate",
    "mutate_in_place",
    "owned_copy",
]


def draw_cuts(n: int, length: int, rng: np.random.Generator) -> np.ndarray:
    """n pairs of cut points (n, 2) int64, each sorted, drawn uniformly from 0..length: the
    segment [c1, c2) may be empty (the child is then parent b's) or the whole range."""
    return np.sort(rng.integers(0, length + 1, size=(n, 2)), axis=1)


@njit
def _two_point_kernel(a: np.ndarray, b: np.ndarray, cuts: np.ndarray, out: np.ndarray) -> None:
    for i in range(a.shape[0]):
        c1 = cuts[i, 0]
        c2 = cuts[i, 1]
        for j in range(a.shape[1]):
            if c1 <= j < c2:
                for k in range(a.shape[2]):
                    out[i, j, k] = a[i, j, k]
            else:
                for k in range(a.shape[2]):
                    out[i, j, k] = b[i, j, k]


def two_point(a: np.ndarray, b: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """Two-point crossover along axis 1 of a and b (N, L, ...), same shape and dtype: child i
    takes a[i, j, ...] for cuts[i, 0] <= j < cuts[i, 1] and b[i, j, ...] elsewhere, cuts (N, 2).
    (One compiled kernel for every dtype: the genes are copied as their bytes.)"""
    if a.shape != b.shape or a.dtype != b.dtype:
        raise ValueError(f"two_point needs equal shapes and dtypes; got {a.shape} {a.dtype} and {b.shape} {b.dtype}")
    a = np.ascontiguousarray(a)
    b = np.ascontiguousarray(b)
    out = np.empty_like(a)
    n, length = a.shape[0], a.shape[1]
    if out.size:
        _two_point_kernel(
            a.view(np.uint8).reshape(n, length, -1),
            b.view(np.uint8).reshape(n, length, -1),
            np.ascontiguousarray(cuts, np.int64),
            out.view(np.uint8).reshape(n, length, -1),
        )
    return out


@njit
def pmx_one(a: np.ndarray, b: np.ndarray, c1: int, c2: int, out: np.ndarray) -> None:
    """Partially mapped crossover (Goldberg and Lingle) of two permutations a, b (L,) of 0..L-1
    into out (L,): out[c1:c2] = a[c1:c2], every other position b's value, or, if that value is
    already in the segment, followed through the mapping a[j] <-> b[j] until it leaves it.
    Done as swaps on a copy of b, which gives the textbook child."""
    n = b.shape[0]
    position = np.empty(n, np.int64)
    for j in range(n):
        out[j] = b[j]
        position[b[j]] = j
    for j in range(c1, c2):
        value = a[j]
        k = position[value]
        if k != j:
            displaced = out[j]
            out[j] = value
            out[k] = displaced
            position[value] = j
            position[displaced] = k


@njit
def _pmx_kernel(a: np.ndarray, b: np.ndarray, cuts: np.ndarray, out: np.ndarray) -> None:
    for i in range(a.shape[0]):
        pmx_one(a[i], b[i], cuts[i, 0], cuts[i, 1], out[i])


def pmx(a: np.ndarray, b: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """PMX of N pairs of permutations a, b (N, L) with cuts (N, 2): child i takes a's segment
    [cuts[i, 0], cuts[i, 1]) and the rest from b through the mapping (see `pmx_one`)."""
    a = np.ascontiguousarray(a)
    out = np.empty_like(a)
    _pmx_kernel(a, np.ascontiguousarray(b, dtype=a.dtype), np.ascontiguousarray(cuts, np.int64), out)
    return out


@njit
def _insert_kernel(order: np.ndarray, u: np.ndarray, rate: float) -> None:
    """In place on order (N, T): for each task t in turn, with probability rate (u[i, t] < rate),
    remove t and insert it at position floor(u[i, t] / rate * T) (uniform on 0..T-1)."""
    n_t = order.shape[1]
    for i in range(order.shape[0]):
        row = order[i]
        for t in range(n_t):
            if u[i, t] >= rate:
                continue
            target = min(int(u[i, t] / rate * n_t), n_t - 1)
            source = 0
            for j in range(n_t):
                if row[j] == t:
                    source = j
                    break
            if source < target:
                for j in range(source, target):
                    row[j] = row[j + 1]
            else:
                for j in range(source, target, -1):
                    row[j] = row[j - 1]
            row[target] = t


def insert_mutation(order: np.ndarray, u: np.ndarray, rate: float) -> np.ndarray:
    """Insert mutation of permutations order (N, T) with uniforms u (N, T): each task, with
    probability rate, moves to a uniformly drawn position (the others keep their relative order)."""
    out = np.ascontiguousarray(order).copy()
    if out.shape[1]:
        _insert_kernel(out, np.ascontiguousarray(u, np.float64), float(rate))
    return out


def crossover(parents_a: Genomes, parents_b: Genomes, rng: np.random.Generator) -> Genomes:
    """One child per pair (paper section 3.3): two-point on alleles 1-3 with one pair of cut
    points over tasks (a task's UAVs, profiles and sensors travel together), PMX on the order,
    two-point on alleles 5-6 with one pair of cut points over UAVs; the three pairs of cut points
    drawn independently. Inside its segment a child takes parents_a's genes, elsewhere
    parents_b's. Children are not repaired."""
    if len(parents_a) != len(parents_b):
        raise ValueError(f"crossover pairs parents one to one: got {len(parents_a)} and {len(parents_b)}")
    n, n_t, n_u = len(parents_a), parents_a.n_tasks, parents_a.n_uavs
    task_cuts = draw_cuts(n, n_t, rng)
    order_cuts = draw_cuts(n, n_t, rng)
    uav_cuts = draw_cuts(n, n_u, rng)
    return Genomes(
        assign=two_point(parents_a.assign, parents_b.assign, task_cuts),
        path_profile=two_point(parents_a.path_profile, parents_b.path_profile, task_cuts),
        sensor=two_point(parents_a.sensor, parents_b.sensor, task_cuts),
        order=pmx(parents_a.order, parents_b.order, order_cuts),
        gcs=two_point(parents_a.gcs, parents_b.gcs, uav_cuts),
        return_profile=two_point(parents_a.return_profile, parents_b.return_profile, uav_cuts),
    )


@njit
def _mutate_kernel(
    assign: np.ndarray,
    path_profile: np.ndarray,
    sensor: np.ndarray,
    gcs: np.ndarray,
    return_profile: np.ndarray,
    nus_cdf: np.ndarray,
    dus: np.ndarray,
    dus_candidate: np.ndarray,
    dgs: np.ndarray,
    dgs_candidate: np.ndarray,
    rate: float,
    u_task: np.ndarray,
    u_dus: np.ndarray,
    u_profile: np.ndarray,
    u_sensor: np.ndarray,
    u_gcs: np.ndarray,
    u_return: np.ndarray,
) -> None:
    """Uniform mutation in place (see `mutate`). A uniform u < rate both decides a mutation and,
    as u / rate (uniform on [0, 1) given u < rate), supplies the redraw."""
    n_u = assign.shape[2]
    n_g = dgs.shape[1]
    old = np.empty(n_u, np.bool_)
    taken = np.empty(n_u, np.bool_)
    none_taken = np.zeros(n_g, np.bool_)
    for i in range(assign.shape[0]):
        for t in range(assign.shape[1]):
            fresh_set = u_task[i, t] < rate
            if fresh_set:
                for v in range(n_u):
                    old[v] = assign[i, t, v]
                draw_task_uavs(nus_cdf, dus, dus_candidate, t, u_task[i, t] / rate, u_dus, i, assign, taken)
            for v in range(n_u):
                if not assign[i, t, v]:
                    continue
                if fresh_set and not old[v]:
                    # a UAV new to the task: uniform profile, sensor left to repair (uniform)
                    path_profile[i, t, v] = 1 if u_profile[i, t, v] >= 0.5 else 0
                    sensor[i, t, v] = -1
                    continue
                if u_profile[i, t, v] < rate:
                    path_profile[i, t, v] = 1 if u_profile[i, t, v] / rate >= 0.5 else 0
                if u_sensor[i, t, v] < rate:
                    sensor[i, t, v] = -1
        for v in range(n_u):
            if u_gcs[i, v] < rate:
                gcs[i, v] = draw_weighted(dgs, dgs_candidate, v, none_taken, u_gcs[i, v] / rate)
            if u_return[i, v] < rate:
                return_profile[i, v] = 1 if u_return[i, v] / rate >= 0.5 else 0


def mutate_in_place(tables: WeightTables, genomes: Genomes, mutation_rate: float, rng: np.random.Generator) -> None:
    """`mutate` on genomes whose arrays are writable, C-contiguous and of the canonical dtypes
    (as `Genomes.empty`, `copy` or `crossover` make them)."""
    if not 0.0 <= mutation_rate <= 1.0:
        raise ValueError(f"mutation_rate is a probability in [0, 1]; got {mutation_rate}")
    n, n_t, n_u = len(genomes), genomes.n_tasks, genomes.n_uavs
    u_task = rng.random((n, n_t))
    u_pairs = rng.random((3, n, n_t, n_u))
    u_order = rng.random((n, n_t))
    u_uavs = rng.random((2, n, n_u))
    _mutate_kernel(
        genomes.assign,
        genomes.path_profile,
        genomes.sensor,
        genomes.gcs,
        genomes.return_profile,
        tables.nus_cdf,
        tables.dus,
        tables.dus_candidate,
        tables.dgs,
        tables.dgs_candidate,
        float(mutation_rate),
        u_task,
        u_pairs[0],
        u_pairs[1],
        u_pairs[2],
        u_uavs[0],
        u_uavs[1],
    )
    if n_t:
        _insert_kernel(genomes.order, u_order, float(mutation_rate))


def owned_copy(genomes: Genomes) -> Genomes:
    """A copy in the canonical dtypes, C-contiguous and writable, that kernels may change."""
    return Genomes.from_arrays(genomes.as_arrays()).copy()


def mutate(
    space: SearchSpace, mix: StrategyMix, genomes: Genomes, mutation_rate: float, rng: np.random.Generator
) -> Genomes:
    """Uniform mutation combined with the weighted generator, and insert mutation on the order
    (paper section 3.3). Each of the following genes mutates independently with probability
    `mutation_rate`:

    - each task's UAV set (T genes): redrawn by NUS + DUS (Algorithm 1 lines 3-15); UAVs it keeps
      keep their profile and sensor, new ones get a uniform profile and a sensor for repair;
    - each assigned (task, UAV) pair's path profile and, separately, its sensor (2 genes per
      assigned pair, pairs of a freshly drawn set excepted): profile redrawn uniformly from
      {min, max}, sensor redrawn uniformly among the valid ones (by repair, marked -1 here);
    - each task's place in the order (T genes): the task is removed and reinserted at a uniform
      position (insert mutation), tasks taken in index order;
    - each UAV's GCS (U genes): redrawn by DGS (lines 20-23); each UAV's return profile (U genes):
      redrawn uniformly.

    A redraw may give back the old value. Returns new arrays (N, ...) that still need `repair`.
    """
    child = owned_copy(genomes)
    mutate_in_place(weight_tables(space, mix), child, mutation_rate, rng)
    return child
