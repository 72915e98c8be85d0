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
    partners: list[set[int]] = [set() for _ in range(n_t)]
    for a, code, b in core.deps:
        if RELATIONS[int(code)] is not Relation.BEFORE:
            partners[int(a)].add(int(b))
            partners[int(b)].add(int(a))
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
        for s in partners[t]:  # a synchronised partner next, while t's UAVs are still near it
            priority[s] = min(priority[s], -1.0 - len(sequence))
    return sequence


def _dependency_edges(core: Core, duration: np.ndarray) -> list[tuple[int, int, int]]:
    """The kernel's difference constraints of every time dependency, (from, to, weight) with
    s_to >= s_from + weight (common.fitness.kernel.schedule), for the durations chosen."""
    edges: list[tuple[int, int, int]] = []
    gap = GAP_TICKS
    for a, code, b in core.deps:
        a, b = int(a), int(b)
        da, db = int(duration[a]), int(duration[b])
        relation = RELATIONS[int(code)]
        edges += {
            Relation.BEFORE: [(a, b, da)],
            Relation.MEETS: [(a, b, da), (b, a, -da)],
            Relation.OVERLAPS: [(a, b, gap), (b, a, gap - da), (a, b, da - db + gap)],
            Relation.STARTS: [(a, b, 0), (b, a, 0)],
            Relation.DURING: [(b, a, 0), (a, b, da - db)],
            Relation.FINISHES: [(a, b, da - db), (b, a, db - da)],
            Relation.EQUALS: [(a, b, 0), (b, a, 0), (a, b, da - db), (b, a, db - da)],
        }[relation]
    return edges


class _Schedule:
    """The placed tasks' earliest schedule as the kernel flies it: window openings, arrivals
    over each UAV's sequence and every dependency between placed tasks, propagated to a fixed
    point. Without it a later task's dependency pushes an earlier one (and all that follows it
    on its UAVs) by hours that the greedy never sees: on generated 32-task missions its plans
    then broke 30-40 windows and relations each."""

    def __init__(self, core: Core) -> None:
        self.core = core
        n_t, n_u = core.n_tasks, core.n_uavs
        self.duration = core.duration_ticks[:, 1].copy()
        self.placed = np.zeros(n_t, bool)
        self.assign = np.zeros((n_t, n_u), bool)
        self.sequences: list[list[int]] = [[] for _ in range(n_u)]
        self.start = np.zeros(n_t, np.int64)

    def propagate(self, assign: np.ndarray, sequences: list[list[int]], placed: np.ndarray,
                  duration: np.ndarray) -> tuple[np.ndarray, bool]:
        """Earliest starts of the placed tasks under `assign`/`sequences`; whether they settle."""
        core = self.core
        n_t = core.n_tasks
        start = np.maximum(core.window_lo_ticks, 0).astype(np.int64)
        froms, tos, weights = [], [], []
        for u, sequence in enumerate(sequences):
            if not sequence:
                continue
            first = sequence[0]
            start[first] = max(start[first], int(core.leg_ticks[u, n_t, first]))
            for a, b in itertools.pairwise(sequence):
                froms.append(a)
                tos.append(b)
                weights.append(int(duration[a]) + int(core.leg_ticks[u, a, b]))
        for a, b, w in _dependency_edges(core, duration):
            if placed[a] and placed[b]:
                froms.append(a)
                tos.append(b)
                weights.append(w)
        if not froms:
            return start, True
        edge_from, edge_to, edge_weight = np.array(froms), np.array(tos), np.array(weights, np.int64)
        for _ in range(n_t + 1):
            candidate = start[edge_from] + edge_weight
            before = start.copy()
            np.maximum.at(start, edge_to, candidate)
            if np.array_equal(before, start):
                return start, True
        return start, False


def _late_ticks(core: Core, start: np.ndarray, duration: np.ndarray, placed: np.ndarray) -> int:
    """How far the placed tasks end past their windows, summed."""
    hi = core.window_hi_ticks
    late = np.where(placed & (hi >= 0), start + duration - hi, 0)
    return int(np.maximum(late, 0).sum())


_ALTERNATIVES = 3  # UAVs tried alone for each task (the earliest and the next ones)
_MARGIN = 0.995  # as the seed model: fuel, range and flight time kept this far inside their limits


def _overflow(core: Core, u: int, sequence: list[int], start: np.ndarray, duration: np.ndarray) -> float:
    """How far UAV u's flight over `sequence` (earliest schedule `start`) goes past its
    endurance, fuel or range, as a sum of fractions of each limit (0: within all three)."""
    if not sequence:
        return 0.0
    base = core.n_tasks
    nodes = [base, *sequence, base]
    legs = list(itertools.pairwise(nodes))
    takeoff = int(start[sequence[0]]) - int(core.leg_ticks[u, base, sequence[0]])
    landing = int(start[sequence[-1]] + duration[sequence[-1]]) + int(core.leg_ticks[u, sequence[-1], base])
    flight = landing - takeoff
    wait = int(core.wait_burn_mg_tick[u])
    fuel = wait * flight + sum(int(core.leg_fuel_mg[u, a, b]) - wait * int(core.leg_ticks[u, a, b]) for a, b in legs)
    fuel += sum(int(core.sensor_burn_mg_tick[t, u]) * int(duration[t]) for t in sequence)
    distance = sum(int(core.leg_dist_e4nm[u, a, b]) for a, b in legs)
    distance += sum(int(core.task_dist_e4nm_tick[u]) * int(duration[t]) for t in sequence)
    over = 0.0
    for used, limit in ((flight, core.max_flight_ticks[u]), (fuel, core.fuel_mg[u]), (distance, core.range_e4nm[u])):
        bound = float(limit) * _MARGIN
        if bound > 0 and used > bound:
            over += (used - bound) / bound
    return over


def _covered(core: Core, u: int, sequence: list[int]) -> bool:
    """Some GCS that accepts u's type has all of its flight over `sequence` in range."""
    nodes = [core.n_tasks, *sequence, core.n_tasks]
    froms, tos = nodes[:-1], nodes[1:]
    return any(core.leg_in_reach[u, froms, tos, g].all() and core.task_in_reach[sequence, g].all()
               for g in range(core.n_gcs) if core.gcs_accepts[u, g])


def _same_groups(core: Core) -> list[list[int]]:
    """Each task's group under the `same` vehicle dependencies (their transitive closure)."""
    root = list(range(core.n_tasks))

    def find(t: int) -> int:
        while root[t] != t:
            t = root[t]
        return t

    for a, code, b in core.vdeps:
        if int(code) == 0:
            root[find(int(a))] = find(int(b))
    members: dict[int, list[int]] = {}
    for t in range(core.n_tasks):
        members.setdefault(find(t), []).append(t)
    return [members[find(t)] for t in range(core.n_tasks)]


def _one_plan(core: Core, rng: np.random.Generator) -> tuple[Genomes, Hint]:
    n_t, n_u = core.n_tasks, core.n_uavs
    base = n_t
    book = _Schedule(core)
    assign, sequences, placed, duration = book.assign, book.sequences, book.placed, book.duration
    start = book.start
    gcs = _GcsMatching(core)
    groups = _same_groups(core)
    # Half the plans let near-equal begins trade places (diversity); the others keep the rule
    # exact (on generated 32-task missions the exact rule gave plans with fewer violations).
    jitter = float(rng.choice([0.0, 0.05]))
    fewest = bool(rng.random() < 0.5)  # multi-UAV tasks: the fewest UAVs, or the earliest end
    for t in _task_sequence(core, rng):
        candidates = [u for u in range(n_u) if core.eligible[t, u]]
        # `same` vehicle dependencies: one UAV for the whole group they join (a UAV that does
        # all of the group placed so far, and can do the rest); `different`: not a partner's.
        group = groups[t]
        done = [m for m in group if placed[m]]
        shared = [u for u in candidates if all(assign[m, u] for m in done) and core.eligible[group, u].all()]
        shared = shared or [u for u in candidates if all(assign[m, u] for m in done)]
        candidates = shared or candidates
        for a, code, b in core.vdeps:
            partner = int(b) if int(a) == t else int(a) if int(b) == t else -1
            if int(code) == 1 and partner >= 0 and placed[partner]:
                candidates = [u for u in candidates if not assign[partner, u]] or candidates
        # A UAV not yet flying needs a GCS of its type with room (others may move to make it).
        candidates = [u for u in candidates if gcs.has(u) or gcs.can_add(u)] or candidates
        if not candidates:
            candidates = [int(rng.integers(n_u))]
        end = start + duration
        arrival = {}
        for u in candidates:
            last = sequences[u][-1] if sequences[u] else base
            leg = int(core.leg_ticks[u, last, t])
            origin = int(end[last]) if last != base else 0
            arrival[u] = origin + (leg if leg >= 0 else core.horizon_ticks // 4)
        # The earliest begin (arrival or window opening) first; among equal begins a UAV already
        # flying, so that fresh ones are left for the later tasks (a UAV takes off once).
        lo = int(core.window_lo_ticks[t])
        noise = rng.uniform(0.0, 0.05, n_u)
        by_arrival = sorted(candidates, key=lambda u: (max(arrival[u], lo) * (1 + jitter * noise[u]), not sequences[u],
                                                       arrival[u] * (1 + noise[u]), u))
        # UAVs that could fly t (alone, started on arrival or at its window) within their
        # endurance, fuel and range come first: the earliest arrival is often a UAV that has
        # waited airborne for hours.
        estimate = start.copy()
        fits = []
        for u in by_arrival:
            estimate[t] = max(arrival[u], int(core.window_lo_ticks[t]))
            route = [*sequences[u], t]
            fits.append(_overflow(core, u, route, estimate, duration) == 0.0 and _covered(core, u, route))
        by_arrival = [u for u, ok in zip(by_arrival, fits) if ok] + [u for u, ok in zip(by_arrival, fits) if not ok]
        best: tuple[tuple[int, float, int, int], list[int], np.ndarray, np.ndarray] | None = None
        placed[t] = True
        teams = [by_arrival[:k] for k in range(1, min(int(core.k_max[t]), len(by_arrival)) + 1)]
        teams += [[u] for u in by_arrival[1:_ALTERNATIVES]]  # the next UAVs alone, if the first pushes a window
        tried = 0
        while tried < len(teams):
            team = teams[tried]
            tried += 1
            k = len(team)
            trial_duration = duration.copy()
            trial_duration[t] = int(core.duration_ticks[t, k])
            trial_assign = assign.copy()
            trial_assign[t, team] = True
            trial_sequences = [[*s, t] if u in team else s for u, s in enumerate(sequences)]
            trial_start, settled = book.propagate(trial_assign, trial_sequences, placed, trial_duration)
            # Least lateness over all placed tasks first (a push that breaks an earlier window
            # counts), then the earliest finish of t.
            # Then what the team's flights go past their endurance, fuel and range, then (half the
            # plans) the fewest UAVs: a large team ends t early but leaves other tasks waiting.
            late = _late_ticks(core, trial_start, trial_duration, placed) + (0 if settled else core.horizon_ticks)
            over = sum(_overflow(core, u, trial_sequences[u], trial_start, trial_duration) for u in team)
            score = (late, over, k if fewest else 0, int(trial_start[t] + trial_duration[t]))
            if best is None or score < best[0]:
                best = (score, team, trial_start, trial_duration)
            if tried == len(teams) and best[0][0] >= core.horizon_ticks and len(teams) < len(by_arrival) + 1:
                # Every team so far closes a cycle (t's dependency pushes a task that precedes
                # t on its UAV): try every other UAV alone before accepting one.
                teams += [[u] for u in by_arrival if [u] not in teams]
        assert best is not None
        _, team, new_start, new_duration = best
        start[:] = new_start
        duration[:] = new_duration
        for u in team:
            if not gcs.has(u):
                gcs.add(u)
            assign[t, u] = True
            sequences[u].append(t)
    chosen = _GcsMatching(core, sequences).chosen_for(sorted(gcs.of))
    return _genomes(core, assign, sequences, start, chosen), Hint(assign, tuple(tuple(s) for s in sequences), start, chosen)


class _GcsMatching:
    """Flying UAVs matched to GCSs that accept their type, at most max_uavs each (augmenting
    paths, Kuhn's algorithm): a UAV joins only if a matching with it exists."""

    def __init__(self, core: Core, sequences: list[list[int]] | None = None) -> None:
        self.core = core
        self.of: dict[int, int] = {}  # UAV -> GCS
        self.load = np.zeros(core.n_gcs, np.int64)
        self.sequences = sequences  # given: GCSs whose range covers the UAV's whole flight first

    def has(self, u: int) -> bool:
        return u in self.of

    def _pool(self, u: int) -> list[int]:
        core = self.core
        pool = sorted((g for g in range(core.n_gcs) if core.gcs_accepts[u, g]), key=lambda g: core.gcs_distance[u, g])
        if self.sequences is None or not self.sequences[u]:
            return pool
        sequence = self.sequences[u]
        nodes = [core.n_tasks, *sequence, core.n_tasks]
        froms, tos = nodes[:-1], nodes[1:]
        covers = [g for g in pool if core.leg_in_reach[u, froms, tos, g].all() and core.task_in_reach[sequence, g].all()]
        return covers + [g for g in pool if g not in covers]

    def _augment(self, u: int, of: dict[int, int], load: np.ndarray, seen: set[int]) -> bool:
        for g in self._pool(u):
            if g in seen:
                continue
            seen.add(g)
            if load[g] < self.core.gcs_max_uavs[g]:
                of[u] = g
                load[g] += 1
                return True
            for v in [v for v, h in of.items() if h == g]:
                if v == u:
                    continue
                del of[v]
                load[g] -= 1
                if self._augment(v, of, load, seen):
                    of[u] = g
                    load[g] += 1
                    return True
                of[v] = g
                load[g] += 1
        return False

    def can_add(self, u: int) -> bool:
        return self._augment(u, dict(self.of), self.load.copy(), set())

    def add(self, u: int) -> None:
        if not self._augment(u, self.of, self.load, set()):  # no room anywhere: the nearest (a violation)
            pool = self._pool(u) or list(range(self.core.n_gcs))
            self.of[u] = pool[0] if pool else 0
            self.load[self.of[u]] += 1

    def chosen_for(self, flying: list[int]) -> np.ndarray:
        """Each flying UAV's GCS (matched in turn); the others the nearest accepting one."""
        for u in flying:
            self.add(u)
        chosen = np.zeros(self.core.n_uavs, np.int64)
        for u in range(self.core.n_uavs):
            pool = self._pool(u) or list(range(self.core.n_gcs))
            chosen[u] = self.of.get(u, pool[0])
        return chosen


def _genomes(core: Core, assign: np.ndarray, sequences: list[list[int]], start: np.ndarray,
             gcs: np.ndarray) -> Genomes:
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
    genomes.gcs[0] = gcs
    return genomes


def greedy_plans(core: Core, n: int, rng: np.random.Generator) -> tuple[Genomes, list[Hint]]:
    """n randomised greedy plans and their hints (aligned)."""
    plans, hints = [], []
    for _ in range(n):
        genomes, hint = _one_plan(core, rng)
        plans.append(genomes)
        hints.append(hint)
    return Genomes.concat(plans), hints
