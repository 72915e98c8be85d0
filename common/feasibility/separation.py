"""Which legs of a plan bring two UAVs too close: the static CP model cannot see `separation`
(it depends on where the samples fall next to a synchronised start or finish), so a CP plan the
fitness refuses for it is looked at here and the offending pairs of arcs are forbidden before
solving again (issue 20 item 4's measurement: dataset 16 valid in 3 of 3 that way).

The samples are the kernel's (multiples of `sample_s`, strictly inside both flights), the
positions interpolated along the same waypoints (`common.fitness.trajectory`), the exemption
the model's: both performing, or both waiting after, the same task.
"""
from __future__ import annotations

import numpy as np

from common.fitness.evaluator import Fitness
from common.fitness.tables import FEET_PER_NM
from common.fitness.trajectory import UavTrajectory, plan_trajectories
from common.mission.encoding import Genomes

__all__ = ["Arc", "too_close_arcs"]

Arc = tuple[int, int, int]  # (UAV, from node, to node), node T = the base
_MAX_PAIRS = 16


def _flight(fitness: Fitness, genomes: Genomes) -> list[tuple[int, float, float, UavTrajectory, list[Arc], list[tuple[str, int]]]]:
    """Per used UAV: index, take-off, landing, points (k, 4), and per segment its arc and state."""
    mission = fitness.mission
    n_t = fitness.space.n_tasks
    task_index = {task.id: k for k, task in enumerate(mission.tasks)}
    uav_index = {uav.id: k for k, uav in enumerate(mission.uavs)}
    flights = []
    for flight in plan_trajectories(fitness, genomes, 0):
        u = uav_index[flight.uav]
        arcs: list[Arc] = []
        states: list[tuple[str, int]] = []
        previous = n_t
        pending_wait: list[int] = []
        for segment in flight.segments:
            if segment.kind == "leg":
                target = n_t if segment.task is None else task_index[segment.task]
                arc = (u, previous, target)
                for i in pending_wait:  # a wait belongs to the arc that leaves the task
                    arcs[i] = arc
                pending_wait = []
                arcs.append(arc)
                states.append(("leg", target))
                previous = target
            elif segment.kind == "task":
                arcs.append(arcs[-1])
                states.append(("task", task_index[str(segment.task)]))
            else:
                pending_wait.append(len(arcs))
                arcs.append(arcs[-1])
                states.append(("wait", task_index[str(segment.task)]))
        flights.append((u, flight.takeoff_s, flight.landing_s, flight, arcs, states))
    return flights


def too_close_arcs(fitness: Fitness, genomes: Genomes) -> list[tuple[Arc, Arc]]:
    """Pairs of arcs (one per UAV) flown at a sample where the two UAVs break separation."""
    tables = fitness.tables
    dt, limit = float(tables.sample_s), float(tables.min_separation_nm)
    flights = _flight(fitness, genomes)
    pairs: list[tuple[Arc, Arc]] = []
    sampled = []
    for _, takeoff, landing, flight, arcs, states in flights:
        k0, k1 = int(np.floor(takeoff / dt)) + 1, int(np.ceil(landing / dt)) - 1
        times = np.arange(k0, k1 + 1) * dt
        times = times[(times > takeoff) & (times < landing)]
        points = flight.points
        xyz = np.stack([np.interp(times, points[:, 0], points[:, c]) for c in (1, 2, 3)], axis=1)
        starts = np.array([segment.points[0, 0] for segment in flight.segments])
        which = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1)
        sampled.append((times, xyz, which, arcs, states))
    for i in range(len(sampled)):
        for j in range(i + 1, len(sampled)):
            ti, xi, wi, ai, si = sampled[i]
            tj, xj, wj, aj, sj = sampled[j]
            common, ii, jj = np.intersect1d(ti, tj, return_indices=True)
            if not common.size:
                continue
            d = xi[ii] - xj[jj]
            close = np.flatnonzero(np.hypot(np.hypot(d[:, 0], d[:, 1]), d[:, 2] / FEET_PER_NM) < limit)
            for k in close:
                state_i, state_j = si[wi[ii[k]]], sj[wj[jj[k]]]
                if state_i == state_j and state_i[0] in ("task", "wait"):
                    continue
                pair = (ai[wi[ii[k]]], aj[wj[jj[k]]])
                if pair not in pairs:
                    pairs.append(pair)
                if len(pairs) >= _MAX_PAIRS:
                    return pairs
    return pairs
