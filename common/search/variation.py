"""Populations of WRNSGA-II: the weighted random initial population (paper Algorithm 1), one
generation's variation (crossover, mutation, repair; paper section 3.3) and the repair that
keeps children inside the generator's constraints (sensor, GCS-UAV type, precedences).

These are the functions the engine calls; each takes the run's `numpy.random.Generator` and
draws its uniforms from it in bulk, so equal seeds give equal arrays.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType

import numpy as np

from common.mission.encoding import Genomes
from common.jit import njit
from common.search.operators import crossover, mutate, mutate_in_place, owned_copy
from common.search.space import SearchSpace
from common.search.strategies import StrategyMix
from common.search.weighted import WeightTables, draw_assignments, draw_gcs, draw_sensor, draw_weighted, weight_tables

__all__ = ["random_population", "vary", "repair", "Operator", "OPERATORS", "precedence_passes"]


def precedence_passes(n_tasks: int) -> int:
    """The bound on passes of the precedence swap repair over an acyclic set of pairs. Each
    swap of a broken pair (a, b) strictly raises sum_t rank(t) * position(t) for a topological
    rank of the pairs, a sum below T^3, so the repair ends before T^3 + 1 passes (in practice
    after a few); the bound only guards against a bug looping forever."""
    return n_tasks**3 + 1


@njit
def _fix_order(row: np.ndarray, seen: np.ndarray, position: np.ndarray, precedences: np.ndarray, max_passes: int) -> None:
    """row (T,): made a permutation (duplicates and out-of-range entries replaced by the missing
    tasks in ascending order), then each broken precedence (a, b) (K, 2) swapped, pass after pass,
    until a pass finds none broken or max_passes are spent."""
    n_t = row.shape[0]
    seen[:] = False
    broken = False
    for j in range(n_t):
        value = row[j]
        if value < 0 or value >= n_t or seen[value]:
            row[j] = -1
            broken = True
        else:
            seen[value] = True
    if broken:
        missing = 0
        for j in range(n_t):
            if row[j] == -1:
                while seen[missing]:
                    missing += 1
                row[j] = missing
                seen[missing] = True
    for j in range(n_t):
        position[row[j]] = j
    for _ in range(max_passes):
        swapped = False
        for k in range(precedences.shape[0]):
            a = precedences[k, 0]
            b = precedences[k, 1]
            pa = position[a]
            pb = position[b]
            if pa > pb:
                row[pb] = a
                row[pa] = b
                position[a] = pb
                position[b] = pa
                swapped = True
        if not swapped:
            break


@njit
def _repair_kernel(
    assign: np.ndarray,
    path_profile: np.ndarray,
    sensor: np.ndarray,
    order: np.ndarray,
    gcs: np.ndarray,
    return_profile: np.ndarray,
    multi_uav: np.ndarray,
    capable: np.ndarray,
    has_capable: np.ndarray,
    dus: np.ndarray,
    dus_candidate: np.ndarray,
    sensor_ok: np.ndarray,
    sensor_choices: np.ndarray,
    n_sensor_choices: np.ndarray,
    dgs: np.ndarray,
    dgs_candidate: np.ndarray,
    has_accepting: np.ndarray,
    gcs_accepts: np.ndarray,
    precedences: np.ndarray,
    max_passes: int,
    u_task: np.ndarray,
    u_sensor: np.ndarray,
    u_gcs: np.ndarray,
) -> None:
    """In place on N genomes; see `repair` for the rules."""
    n, n_t, n_u = assign.shape
    n_s = sensor_ok.shape[2]
    n_g = dgs.shape[1]
    none_uav = np.zeros(n_u, np.bool_)
    unassigned = np.empty(n_u, np.bool_)
    none_gcs = np.zeros(n_g, np.bool_)
    seen = np.empty(n_t, np.bool_)
    position = np.empty(n_t, np.int64)
    for i in range(n):
        for t in range(n_t):
            count = 0
            for v in range(n_u):
                if assign[i, t, v] and has_capable[t] and not capable[t, v]:
                    assign[i, t, v] = False
                if assign[i, t, v]:
                    count += 1
            if count == 0:
                pick = draw_weighted(dus, dus_candidate, t, none_uav, u_task[i, t])
                if pick >= 0:
                    assign[i, t, pick] = True
            elif count > 1 and not multi_uav[t]:
                for v in range(n_u):
                    unassigned[v] = not assign[i, t, v]
                pick = draw_weighted(dus, dus_candidate, t, unassigned, u_task[i, t])
                for v in range(n_u):
                    assign[i, t, v] = v == pick
            for v in range(n_u):
                if not assign[i, t, v]:
                    path_profile[i, t, v] = 0
                    sensor[i, t, v] = -1
                    continue
                if path_profile[i, t, v] > 1:
                    path_profile[i, t, v] = 1
                s = sensor[i, t, v]
                ok = 0 <= s < n_s
                if ok and capable[t, v]:
                    ok = sensor_ok[t, v, s]
                if not ok:
                    sensor[i, t, v] = draw_sensor(sensor_choices, n_sensor_choices, t, v, u_sensor[i, t, v])
        for v in range(n_u):
            g = gcs[i, v]
            if g < 0 or g >= n_g or (has_accepting[v] and not gcs_accepts[v, g]):
                gcs[i, v] = draw_weighted(dgs, dgs_candidate, v, none_gcs, u_gcs[i, v])
            if return_profile[i, v] > 1:
                return_profile[i, v] = 1
        _fix_order(order[i], seen, position, precedences, max_passes)


def _repair_in_place(tables: WeightTables, genomes: Genomes, rng: np.random.Generator) -> None:
    n, n_t, n_u = len(genomes), genomes.n_tasks, genomes.n_uavs
    u_task = rng.random((n, n_t))
    u_sensor = rng.random((n, n_t, n_u))
    u_gcs = rng.random((n, n_u))
    _repair_kernel(
        genomes.assign,
        genomes.path_profile,
        genomes.sensor,
        genomes.order,
        genomes.gcs,
        genomes.return_profile,
        tables.multi_uav,
        tables.capable,
        tables.has_capable,
        tables.dus,
        tables.dus_candidate,
        tables.sensor_ok,
        tables.sensor_choices,
        tables.n_sensor_choices,
        tables.dgs,
        tables.dgs_candidate,
        tables.has_accepting,
        tables.gcs_accepts,
        tables.repairable_precedences,
        precedence_passes(n_t),
        u_task,
        u_sensor,
        u_gcs,
    )


def repair(space: SearchSpace, mix: StrategyMix, genomes: Genomes, rng: np.random.Generator) -> Genomes:
    """Repaired copies of genomes (N, ...) (paper section 3.2 constraints and 3.3 repair):

    1. UAVs per task: where some UAV can do the task, UAVs that cannot are dropped; a task left
       with none gets one drawn by DUS; a single-UAV task with several keeps one of them, drawn
       by DUS weights among them. A task no UAV can do keeps its UAVs (at least one, uniform).
    2. Unassigned (task, UAV) pairs get the canonical profile 0 and sensor -1, so
       `repaired.canonical()` equals `repaired`; profiles above 1 become 1.
    3. A sensor that the UAV lacks or that cannot do the task is redrawn uniformly among the
       valid ones; on a pair without any valid sensor, a sensor index outside [0, S) is redrawn
       uniformly among all S types (the fitness counts the violation).
    4. A GCS index out of range, or a GCS that does not accept the UAV's type while another
       does, is redrawn by DGS.
    5. The order is made a permutation (repeats replaced by the missing tasks, ascending), then
       each broken precedence pair (a, b) of `space.precedences` (before, meets) is swapped in
       the order, pass after pass, until none is broken (this ends: see `precedence_passes`).
       Pairs on a cycle of precedences (b leads back to a) cannot all hold: they are left
       alone, for the fitness to count; every other pair is satisfied.

    Genes already valid are kept: repairing a repaired genome changes nothing.
    """
    child = owned_copy(genomes)
    _repair_in_place(weight_tables(space, mix), child, rng)
    return child


def random_population(space: SearchSpace, mix: StrategyMix, n: int, rng: np.random.Generator) -> Genomes:
    """n weighted random individuals (paper Algorithm 1), arrays (n, ...):

    allele 1 by NUS (lines 4-8) and DUS without replacement (lines 10-14) among the capable
    UAVs (a task no UAV can do gets one UAV drawn uniformly); order a uniform permutation
    (line 17), path profiles uniform (line 18), sensors uniform among the valid ones (line 19,
    done by repair), GCS by DGS among the GCSs accepting the UAV's type (lines 20-23), return
    profiles uniform (line 24); then `repair`, which here only swaps broken precedences.
    """
    if n < 0:
        raise ValueError(f"population size must be >= 0; got {n}")
    tables = weight_tables(space, mix)
    n_t, n_u = space.n_tasks, space.n_uavs
    genomes = Genomes.empty(n, n_t, n_u)
    draw_assignments(
        tables.nus_cdf, tables.dus, tables.dus_candidate, rng.random((n, n_t)), rng.random((n, n_t, n_u)), genomes.assign
    )
    genomes.order[...] = rng.permuted(genomes.order, axis=1)
    genomes.path_profile[...] = rng.integers(0, 2, size=(n, n_t, n_u), dtype=np.uint8) * genomes.assign
    draw_gcs(tables.dgs, tables.dgs_candidate, rng.random((n, n_u)), genomes.gcs)
    genomes.return_profile[...] = rng.integers(0, 2, size=(n, n_u), dtype=np.uint8)
    _repair_in_place(tables, genomes, rng)
    return genomes


def vary(
    space: SearchSpace,
    mix: StrategyMix,
    parents_a: Genomes,
    parents_b: Genomes,
    mutation_rate: float,
    rng: np.random.Generator,
) -> Genomes:
    """One child per pair (parents_a[i], parents_b[i]), N = len(parents_a) = len(parents_b):
    `crossover` (two-point on alleles 1-3 over tasks, PMX on the order, two-point on alleles 5-6
    over UAVs), then `mutate`, then `repair`.

    `mutation_rate` is the probability with which each gene mutates, independently: a task's
    UAV set (T genes; redrawn by NUS + DUS), an assigned pair's path profile and its sensor
    (2 genes per assigned pair; uniform), a task's place in the order (T genes; insert
    mutation), a UAV's GCS (U genes; DGS) and its return profile (U genes; uniform). With the
    paper's 10 % on 16 tasks x 10 UAVs, a child sees on average 1.6 UAV-set redraws, 1.6 insert
    moves, 1 GCS and 1 return redraw, and about 10 % of its assigned profiles and sensors redrawn.
    """
    if len(parents_a) != len(parents_b):
        raise ValueError(f"vary pairs parents one to one: got {len(parents_a)} and {len(parents_b)}")
    if not 0.0 <= mutation_rate <= 1.0:
        raise ValueError(f"mutation_rate is a probability in [0, 1]; got {mutation_rate}")
    tables = weight_tables(space, mix)
    children = Genomes.from_arrays(crossover(parents_a, parents_b, rng).as_arrays())  # fresh arrays
    mutate_in_place(tables, children, mutation_rate, rng)
    _repair_in_place(tables, children, rng)
    return children


Operator = Callable[[SearchSpace, StrategyMix, Genomes, Genomes, float, np.random.Generator], Genomes]
"""(space, mix, parents_a, parents_b, mutation_rate, rng) -> repaired children (N, ...)."""


def _crossover_only(
    space: SearchSpace, mix: StrategyMix, a: Genomes, b: Genomes, mutation_rate: float, rng: np.random.Generator
) -> Genomes:
    return repair(space, mix, crossover(a, b, rng), rng)


def _mutation_only(
    space: SearchSpace, mix: StrategyMix, a: Genomes, b: Genomes, mutation_rate: float, rng: np.random.Generator
) -> Genomes:
    return repair(space, mix, mutate(space, mix, a, mutation_rate, rng), rng)


OPERATORS: Mapping[str, Operator] = MappingProxyType(
    {"crossover": _crossover_only, "mutation": _mutation_only, "vary": vary}
)
"""Every way of making repaired children from parents, under one signature: the registry that
contract tests (and ablations) iterate over. `mutation` ignores parents_b."""
