"""The time constraints the known plan keeps: Allen-relation dependencies between tasks of
different UAVs and windows (some with a later earliest start), each accepted only where the
propagated schedule keeps it and every UAV stays within its limits."""
from __future__ import annotations

import math

from common.mission.model import Relation

from .designer import Designer, relation_holds
from .documents import DesignTask, DesignUav
from .flight import PlannedTask, PlannedUav, Schedule, schedule

__all__ = ["Dependency", "fits_limits", "time_dependencies", "windows"]

Dependency = tuple[int, Relation, int]


def fits_limits(sched: Schedule, uavs: list[DesignUav], used: list[int]) -> bool:
    """Whether the schedule converged with every used UAV under 75 % of its fuel, 80 % of its time and range."""
    if not sched.converged:
        return False
    for u in used:
        kind = uavs[u].kind
        if sched.fuel_kg[u] > 0.75 * kind.fuel_kg:
            return False
        if sched.flight_time_s[u] > 0.8 * kind.max_flight_time_h * 3600.0:
            return False
        if sched.distance_nm[u] > 0.8 * kind.range_nm:
            return False
    return True


def time_dependencies(d: Designer, uavs: list[DesignUav], tasks: list[DesignTask],
                       assigned: list[list[int]], used: list[int], planned_tasks: list[PlannedTask],
                       planned_uavs: list[PlannedUav]) -> tuple[list[Dependency], Schedule] | None:
    """Time dependencies that the plan keeps, with the schedule that keeps them."""
    rng = d.rng
    spec = d.spec
    n_t = len(tasks)
    dependencies: list[tuple[int, Relation, int]] = []
    sched = schedule(planned_tasks, planned_uavs, dependencies)
    if not fits_limits(sched, uavs, used):
        return None

    in_dependency: set[int] = set()
    for i in range(d.row.time_dependencies):
        draw = None if i < spec.first_relations else int(rng.integers(len(spec.relations)))
        relation = spec.relation(i, d.attempt, draw)
        pairs = [(a, b) for a in range(n_t) for b in range(n_t) if a != b
                 and a not in in_dependency and b not in in_dependency]
        rng.shuffle(pairs)  # type: ignore[arg-type]
        accepted = False
        for a, b in pairs[:spec.pair_tries]:
            disjoint = not set(assigned[a]) & set(assigned[b])
            if not disjoint:
                continue
            saved = (planned_tasks[a].duration_s, planned_tasks[b].duration_s, tasks[a].duration_s, tasks[b].duration_s)
            share_a = planned_tasks[a].share_s
            if relation is Relation.EQUALS:
                planned_tasks[b].duration_s = share_a * len(assigned[b])
            elif relation is Relation.DURING and planned_tasks[b].share_s < share_a + 600.0:
                planned_tasks[b].duration_s = (share_a + 600.0 + 60.0 * float(rng.integers(0, 20))) * len(assigned[b])
            elif relation is Relation.OVERLAPS and share_a < 600.0:
                continue
            tasks[b].duration_s = planned_tasks[b].duration_s
            trial = schedule(planned_tasks, planned_uavs, dependencies + [(a, relation, b)])
            holds = trial.converged and relation_holds(
                relation, trial.start_s[a], trial.end_s[a], trial.start_s[b], trial.end_s[b])
            if holds and fits_limits(trial, uavs, used):
                dependencies.append((a, relation, b))
                in_dependency.update((a, b))
                sched = trial
                accepted = True
                break
            planned_tasks[a].duration_s, planned_tasks[b].duration_s, tasks[a].duration_s, tasks[b].duration_s = saved
        if not accepted:
            return None
    return dependencies, sched


def windows(d: Designer, uavs: list[DesignUav], used: list[int], planned_tasks: list[PlannedTask],
             planned_uavs: list[PlannedUav], dependencies: list[Dependency],
             sched: Schedule) -> tuple[list[int], dict[int, float], Schedule]:
    """The windowed tasks, the earliest starts of the delayed ones, and the schedule with those."""
    # ---- windows: some tasks may not start before a given time; latest ends set after calibration
    rng = d.rng
    n_t = len(planned_tasks)
    n_windows = min(n_t, round(n_t * (0.3 + 0.6 * d.level)))
    windowed = sorted(int(t) for t in rng.choice(n_t, size=n_windows, replace=False))
    delayed: dict[int, float] = {}
    n_delay = min(len(windowed), d.spec.max_delays)
    for t in [int(x) for x in rng.permutation(windowed)[:n_delay]]:
        earliest = float(math.ceil((sched.start_s[t] + rng.uniform(600.0, 2400.0)) / 60.0) * 60.0)
        planned_tasks[t].window_s = (earliest, 1e9)
        trial = schedule(planned_tasks, planned_uavs, dependencies)
        if trial.converged and fits_limits(trial, uavs, used) and all(
                relation_holds(r, trial.start_s[a], trial.end_s[a], trial.start_s[b], trial.end_s[b])
                for a, r, b in dependencies):
            delayed[t] = earliest
            sched = trial
        else:
            planned_tasks[t].window_s = None
    return windowed, delayed, sched
