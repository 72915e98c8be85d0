"""A randomised greedy serial schedule: tasks taken one at a time (dependencies first, then by
window opening with noise), each given to the UAVs that finish it earliest. A seeder of its
own (on the larger missions of issue 20 it alone was already valid) and the CP model's warm
start (docs/MODEL.md, "The constraint-programming seed")."""
from __future__ import annotations

import itertools

import numpy as np

from common.feasibility.core import GAP_TICKS, RELATIONS, Core, Hint
from common.mission.encoding import Genomes
from common.mission.model import Relation

__all__ = ["greedy_plans"]

# Relations whose b starts no earlier than a (a is scheduled first), and the reverse (during).
_A_FIRST = {Relation.BEFORE, Relation.MEETS, Relation.OVERLAPS}
_B_FIRST = {Relation.DURING}


def _task_sequence(core: Core, rng: np.random.Generator) -> list[int]:
    """Tasks in an order that respects the dependencies' precedences where they allow one,
    by window opening plus noise otherwise (Kahn's algorithm with random priorities)."""
    n_t = core.n_tasks
    successors: list[set[int]] = [set() for _ in range(n_t)]
    for a, code, b in core.deps:
        relation = RELATIONS[int(code)]
        if relation in _A_FIRST:
            successors[int(a)].add(int(b))
        elif relation in _B_FIRST:
            successors[int(b)].add(int(a))
    indegree = np.zeros(n_t, np.int64)
    for t in range(n_t):
        for s in successors[t]:
            indegree[s] += 1
    spread = float(np.median(core.duration_ticks[:, 1])) if n_t else 0.0
    priority = core.window_lo_ticks + rng.uniform(0.0, 2.0 * spread + 1.0, n_t)
    done = np.zeros(n_t, bool)
    sequence: list[int] = []
    while len(sequence) < n_t:
        ready = [t for t in range(n_t) if not done[t] and indegree[t] == 0]
        if not ready:  # a cycle of precedences: take the earliest of the rest
            ready = [t for t in range(n_t) if not done[t]]
        t = min(ready, key=lambda i: priority[i])
        done[t] = True
        sequence.append(t)
        for s in successors[t]:
            indegree[s] -= 1
    return sequence


def _dependency_bound(core: Core, t: int, duration: int, start: np.ndarray, end: np.ndarray, placed: np.ndarray) -> int:
    """The latest start that a dependency with an already placed task asks of t."""
    bound = 0
    for a, code, b in core.deps:
        a, b = int(a), int(b)
        relation = RELATIONS[int(code)]
        if b == t and placed[a]:
            sa, ea = int(start[a]), int(end[a])
            bound = max(bound, {
                Relation.BEFORE: ea, Relation.MEETS: ea, Relation.OVERLAPS: sa + GAP_TICKS,
                Relation.STARTS: sa, Relation.DURING: ea - duration, Relation.FINISHES: ea - duration,
                Relation.EQUALS: sa,
            }[relation])
        elif a == t and placed[b]:
            sb, eb = int(start[b]), int(end[b])
            bound = max(bound, {
                Relation.BEFORE: 0, Relation.MEETS: sb - duration, Relation.OVERLAPS: 0,
                Relation.STARTS: sb, Relation.DURING: sb, Relation.FINISHES: eb - duration,
                Relation.EQUALS: sb,
            }[relation])
    return bound


def _one_plan(core: Core, rng: np.random.Generator) -> tuple[Genomes, Hint]:
    n_t, n_u = core.n_tasks, core.n_uavs
    base = n_t
    last = np.full(n_u, base, np.int64)  # each UAV's last task (base: none yet)
    free_at = np.zeros(n_u, np.int64)  # when it ends
    start = np.zeros(n_t, np.int64)
    end = np.zeros(n_t, np.int64)
    placed = np.zeros(n_t, bool)
    assign = np.zeros((n_t, n_u), bool)
    sequences: list[list[int]] = [[] for _ in range(n_u)]
    capacity = int(sum(min(int(m), int(core.gcs_accepts[:, g].sum())) for g, m in enumerate(core.gcs_max_uavs)))
    for t in _task_sequence(core, rng):
        candidates = [u for u in range(n_u) if core.eligible[t, u]]
        for a, code, b in core.vdeps:  # respect vehicle dependencies with placed tasks
            partner = int(b) if int(a) == t else int(a) if int(b) == t else -1
            if partner < 0 or not placed[partner]:
                continue
            theirs = [u for u in candidates if assign[partner, u]]
            if int(code) == 0 and theirs:
                candidates = theirs
            elif int(code) == 1:
                candidates = [u for u in candidates if not assign[partner, u]] or candidates
        if int((assign.any(axis=0)).sum()) >= capacity:  # no GCS room for another UAV
            candidates = [u for u in candidates if assign[:, u].any()] or candidates
        if not candidates:
            candidates = [int(rng.integers(n_u))]
        arrival = {}
        for u in candidates:
            leg = int(core.leg_ticks[u, last[u], t])
            arrival[u] = free_at[u] + (leg if leg >= 0 else core.horizon_ticks // 4)
        by_arrival = sorted(candidates, key=lambda u: (arrival[u] + rng.uniform(0.0, 0.05) * (1 + arrival[u]), u))
        best: tuple[float, int, list[int]] | None = None
        for k in range(1, min(int(core.k_max[t]), len(by_arrival)) + 1):
            team = by_arrival[:k]
            duration = int(core.duration_ticks[t, k])
            begin = max(max(arrival[u] for u in team), int(core.window_lo_ticks[t]),
                        _dependency_bound(core, t, duration, start, end, placed))
            finish = begin + duration
            if best is None or finish < best[0]:
                best = (finish, begin, team)
        assert best is not None
        finish, begin, team = best
        start[t], end[t], placed[t] = begin, finish, True
        for u in team:
            assign[t, u] = True
            sequences[u].append(t)
            last[u] = t
            free_at[u] = finish
    return _genomes(core, assign, sequences, start), Hint(assign, tuple(tuple(s) for s in sequences), start, _gcs(core, assign))


def _gcs(core: Core, assign: np.ndarray) -> np.ndarray:
    """Each used UAV to the nearest accepting GCS with room, the others to the nearest accepting."""
    load = np.zeros(core.n_gcs, np.int64)
    chosen = np.zeros(core.n_uavs, np.int64)
    for u in range(core.n_uavs):
        pool = [g for g in range(core.n_gcs) if core.gcs_accepts[u, g]] or list(range(core.n_gcs))
        pool.sort(key=lambda g: core.gcs_distance[u, g])
        if assign[:, u].any():
            roomy = [g for g in pool if load[g] < core.gcs_max_uavs[g]]
            chosen[u] = (roomy or pool)[0]
            load[chosen[u]] += 1
        else:
            chosen[u] = pool[0]
    return chosen


def _genomes(core: Core, assign: np.ndarray, sequences: list[list[int]], start: np.ndarray) -> Genomes:
    n_t, n_u = core.n_tasks, core.n_uavs
    base = n_t
    genomes = Genomes.empty(1, n_t, n_u)
    genomes.assign[0] = assign
    genomes.order[0] = np.lexsort((np.arange(n_t), start)).astype(np.int16)
    for u, sequence in enumerate(sequences):
        nodes = [base, *sequence, base] if sequence else []
        for a, b in itertools.pairwise(nodes):
            profile = int(core.leg_profile[u, a, b])
            if b == base:
                genomes.return_profile[0, u] = profile
            else:
                genomes.path_profile[0, b, u] = profile
                genomes.sensor[0, b, u] = max(int(core.sensor[b, u]), 0)
    genomes.gcs[0] = _gcs(core, assign)
    return genomes


def greedy_plans(core: Core, n: int, rng: np.random.Generator) -> tuple[Genomes, list[Hint]]:
    """n randomised greedy plans and their hints (aligned)."""
    plans, hints = [], []
    for _ in range(n):
        genomes, hint = _one_plan(core, rng)
        plans.append(genomes)
        hints.append(hint)
    return Genomes.concat(plans), hints
