"""One design attempt, step by step: the known plan first (assignment, per-UAV sequences), then
no-fly zones across its legs, its profiles and legs, the time dependencies and windows it keeps
(`timing`), and the mission and plan documents (`Design`), still unchecked by the real fitness.

Every step draws from the attempt's generator (`Designer.rng`) in a fixed order, which is what
makes a dataset a pure function of (dataset id, seed): do not reorder the steps or their draws.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import shapely

from common.mission.model import MISSION_FORMAT

from .catalog import REGION_NAME, Site, elevation_at_ft, region_elevation_ft
from .designer import Designer, capable, sensor_choice, task_altitude
from .documents import DesignTask, DesignUav, Json, closed_ring, lonlat_list, task_document, uav_document
from .flight import Leg, PlannedTask, PlannedUav, RouteFinder, Schedule, leg_of
from .layout import NFZ_MARGIN_NM, ground_stations, place_no_fly_zones, vehicle_dependencies
from .spec import DesignSpec
from .timing import Dependency, time_dependencies, windows

__all__ = ["PLAN_FORMAT", "Design", "design_attempt"]

PLAN_FORMAT = "wrnsga-plan/1"

_P_MAX = 0.25  # chance that a leg is drawn at the max profile (kept only where the terrain allows)


@dataclass(slots=True)
class Design:
    """The documents of one attempt, before the real fitness has checked the plan."""

    mission: Json
    plan: Json


class _Points(NamedTuple):
    """Local positions (NM): each UAV's base, each task's entry and exit."""

    base: np.ndarray
    entry: np.ndarray
    exit: np.ndarray


class _Flights(NamedTuple):
    """The known plan flown: each UAV's planned flight, the profile of each (task, UAV) leg and of
    each way home, and each UAV's trajectory points (NM)."""

    planned_uavs: list[PlannedUav]
    path_profile: dict[tuple[int, int], int]
    return_profile: dict[int, int]
    trajectories: dict[int, list[np.ndarray]]


def design_attempt(spec: DesignSpec, attempt: int) -> Design | None:
    """Draw one design of `spec`; None when this attempt's draws cannot be made to fit."""
    d = Designer(spec, attempt)
    uavs = d.uavs()
    sites = d.gcs_sites()
    avoid = np.vstack([d.xy(np.array([u.base.lonlat for u in uavs])), d.xy(np.array([s.lonlat for s in sites]))])
    tasks = d.tasks(avoid)
    if tasks is None or not _every_task_covered(tasks, uavs):
        return None
    points = _points(d, uavs, tasks)
    assigned = _known_assignment(d, uavs, tasks, points)
    if assigned is None:
        return None
    sequences = _sequences(len(uavs), tasks, assigned, points)
    if spec.shared_tasks_in_one_order:
        sequences = _shared_tasks_in_index_order(tasks, sequences)
    used = [u for u in range(len(uavs)) if sequences[u]]
    nfz_rings = _no_fly_zones(d, tasks, avoid, points, sequences, used)
    if nfz_rings is None:
        return None
    finder = RouteFinder([shapely.Polygon(r).buffer(NFZ_MARGIN_NM + 0.35, quad_segs=4) for _, r in nfz_rings])
    flights = _profiles_and_legs(d, uavs, tasks, assigned, sequences, finder, points)
    if flights is None:
        return None
    planned_tasks = [PlannedTask(t, tasks[t].duration_s, assigned[t]) for t in range(len(tasks))]
    timed = time_dependencies(d, uavs, tasks, assigned, used, planned_tasks, flights.planned_uavs)
    if timed is None:
        return None
    dependencies, sched = timed
    windowed, delayed, sched = windows(d, uavs, used, planned_tasks, flights.planned_uavs, dependencies, sched)
    # ---- ground stations: each used UAV under the station that covers it best
    stations, gcs_of = ground_stations(d, uavs, sites, used, flights.trajectories)
    # ---- vehicle dependencies (from dataset 4 on)
    vehicle = vehicle_dependencies(d, tasks, assigned)
    mission = _mission_document(d, uavs, sites, tasks, stations, nfz_rings, dependencies, vehicle,
                                windowed, delayed, sched)
    plan = _plan_document(uavs, tasks, assigned, stations, gcs_of, flights, sched)
    return Design(mission, plan)


# ----------------------------------------------------------------------------- the known plan


def _every_task_covered(tasks: list[DesignTask], uavs: list[DesignUav]) -> bool:
    """Whether every task has enough capable UAVs."""
    # Every task needs capable UAVs: one, or at least two for a multi-UAV task.
    for task in tasks:
        need = 2 if task.multi else 1
        if sum(capable(task, u) for u in uavs) < need:
            return False
    return True


def _points(d: Designer, uavs: list[DesignUav], tasks: list[DesignTask]) -> _Points:
    """The bases', entries' and exits' local positions."""
    base_xy = d.xy(np.array([u.base.lonlat for u in uavs]))
    entry_xy = np.array([d.xy(t.entry) for t in tasks])
    exit_xy = np.array([d.xy(t.exit) for t in tasks])
    return _Points(base_xy, entry_xy, exit_xy)


def _known_assignment(d: Designer, uavs: list[DesignUav], tasks: list[DesignTask],
                      points: _Points) -> list[list[int]] | None:
    """The known assignment: nearest capable UAVs, balancing load and endurance (UAVs per task)."""
    rng = d.rng
    n_t, n_u = len(tasks), len(uavs)
    base_xy, entry_xy, _ = points
    load_h = np.zeros(n_u)
    assigned: list[list[int]] = [[] for _ in range(n_t)]
    order_of_design = [i for i in range(n_t) if tasks[i].multi] + [
        int(i) for i in rng.permutation([i for i in range(n_t) if not tasks[i].multi])]
    for t in order_of_design:
        task = tasks[t]
        k = 1
        if task.multi:
            k = 3 if (sum(capable(task, u) for u in uavs) >= 3 and rng.random() < 0.3 and d.spec.three_uav_tasks) else 2
        scores = []
        for u, uav in enumerate(uavs):
            if not capable(task, uav):
                continue
            dist = float(np.hypot(*(entry_xy[t] - base_xy[u])))
            speed = uav.kind.min_consumption.speed_kn
            add_h = 2.0 * dist / speed + task.duration_s / k / 3600.0
            if load_h[u] + add_h > d.spec.load_share * uav.kind.max_flight_time_h:
                continue
            scores.append((dist / speed + load_h[u] * 0.8 + rng.uniform(0.0, 0.4), u, add_h))
        if len(scores) < k:
            return None
        scores.sort()
        for _, u, add_h in scores[:k]:
            assigned[t].append(u)
            load_h[u] += add_h
        assigned[t].sort()
    return assigned


def _sequences(n_u: int, tasks: list[DesignTask], assigned: list[list[int]], points: _Points) -> list[list[int]]:
    """Per-UAV sequences: nearest neighbour from the base."""
    n_t = len(tasks)
    base_xy, entry_xy, exit_xy = points
    sequences: list[list[int]] = []
    for u in range(n_u):
        mine = [t for t in range(n_t) if u in assigned[t]]
        seq: list[int] = []
        here = base_xy[u]
        while mine:
            nxt = min(mine, key=lambda t: (float(np.hypot(*(entry_xy[t] - here))), t))
            seq.append(nxt)
            mine.remove(nxt)
            here = exit_xy[nxt]
        sequences.append(seq)
    return sequences


def _shared_tasks_in_index_order(tasks: list[DesignTask], sequences: list[list[int]]) -> list[list[int]]:
    """Each UAV's multi-UAV tasks, in the places its sequence gives them, taken in task order:
    two UAVs that share two tasks then do them in the same order, where nearest-neighbour
    sequences may make each wait for the other (a schedule that never settles)."""
    ordered = []
    for seq in sequences:
        shared = iter(sorted(t for t in seq if tasks[t].multi))
        ordered.append([next(shared) if tasks[t].multi else t for t in seq])
    return ordered


def _no_fly_zones(d: Designer, tasks: list[DesignTask], avoid: np.ndarray, points: _Points,
                  sequences: list[list[int]], used: list[int]) -> list[tuple[str, np.ndarray]] | None:
    """No-fly zones across the plan's legs, clear of every base, station and task point."""
    base_xy, entry_xy, exit_xy = points
    legs_straight: list[shapely.LineString] = []
    for u in used:
        route_points = [base_xy[u]]
        for t in sequences[u]:
            route_points += [entry_xy[t], exit_xy[t]]
        route_points.append(base_xy[u])
        for a, b in zip(route_points[:-1], route_points[1:]):
            if float(np.hypot(*(b - a))) > 12.0:
                legs_straight.append(shapely.LineString([a, b]))
    protected = [shapely.Point(p) for p in np.vstack([avoid, entry_xy, exit_xy])] + d.task_geoms(tasks)
    return place_no_fly_zones(d, legs_straight, protected)


# ----------------------------------------------------------------------------- profiles and legs


def _profiles_and_legs(d: Designer, uavs: list[DesignUav], tasks: list[DesignTask], assigned: list[list[int]],
                       sequences: list[list[int]], finder: RouteFinder, points: _Points) -> _Flights | None:
    """Profiles and legs: every UAV flown through its sequence and home, around the no-fly zones."""
    base_ft = [float(elevation_at_ft(np.array(u.base.lon), np.array(u.base.lat))) for u in uavs]
    path_profile: dict[tuple[int, int], int] = {}
    return_profile: dict[int, int] = {}
    planned_uavs: list[PlannedUav] = []
    trajectories: dict[int, list[np.ndarray]] = {}
    for u in range(len(uavs)):
        flown = _fly_uav(d, u, uavs[u], tasks, assigned, sequences[u], finder, points, base_ft[u])
        if flown is None:
            return None
        planned, trajectories[u], profiles, home_profile = flown
        planned_uavs.append(planned)
        path_profile.update({(t, u): profile for t, profile in profiles.items()})
        if home_profile is not None:
            return_profile[u] = home_profile
    return _Flights(planned_uavs, path_profile, return_profile, trajectories)


def _fly_uav(d: Designer, u: int, uav: DesignUav, tasks: list[DesignTask], assigned: list[list[int]],
             sequence: list[int], finder: RouteFinder, points: _Points, base_ft: float,
             ) -> tuple[PlannedUav, list[np.ndarray], dict[int, int], int | None] | None:
    """UAV `u`'s flight, trajectory, leg profile per task and way-home profile (None if it stays home)."""
    base_xy, entry_xy, exit_xy = points
    legs: list[Leg] = []
    burns: list[float] = []
    dists: list[float] = []
    profiles: dict[int, int] = {}
    home_profile: int | None = None
    here, here_ft = base_xy[u], base_ft
    trajectory: list[np.ndarray] = [base_xy[u]]
    specs = {s.type: s for s in uav.kind.sensors}
    try:
        for t in sequence:
            route = finder.route(here, entry_xy[t])
            to_ft = task_altitude(tasks[t], uav)
            flown = _leg(d, uav, route, here_ft, to_ft)
            if flown is None:
                return None
            leg, profiles[t] = flown
            legs.append(leg)
            burns.append(uav.kind.min_consumption.fuel_kg_h + specs[sensor_choice(tasks[t], uav)].fuel_kg_h)
            dists.append(uav.kind.min_consumption.speed_kn * tasks[t].duration_s / len(assigned[t]) / 3600.0)
            trajectory += list(route) + list(d.xy(tasks[t].coords_lonlat))
            here, here_ft = exit_xy[t], to_ft
        home: Leg | None = None
        if sequence:
            route = finder.route(here, base_xy[u])
            flown = _leg(d, uav, route, here_ft, base_ft)
            if flown is None:
                return None
            home, home_profile = flown
            trajectory += list(route)
    except ValueError:
        return None
    return PlannedUav(u, uav.kind, sequence, legs, home, burns, dists), trajectory, profiles, home_profile


def _leg(d: Designer, uav: DesignUav, route: np.ndarray, from_ft: float, to_ft: float) -> tuple[Leg, int] | None:
    """A leg along `route` and its profile (1 max, 0 min); None if it flies too close to the ground."""
    profile = 1 if d.rng.random() < _P_MAX else 0
    leg = leg_of(uav.kind, route, from_ft, profile, to_ft, d.projection)
    if leg.min_clearance_ft < 700.0 and profile == 1:
        profile = 0
        leg = leg_of(uav.kind, route, from_ft, profile, to_ft, d.projection)
    if leg.min_clearance_ft < 400.0:
        return None
    return leg, profile


# ----------------------------------------------------------------------------- the documents


def _mission_document(d: Designer, uavs: list[DesignUav], sites: list[Site], tasks: list[DesignTask],
                      stations: list[Json], nfz_rings: list[tuple[str, np.ndarray]],
                      dependencies: list[Dependency], vehicle: list[Json], windowed: list[int],
                      delayed: dict[int, float], sched: Schedule) -> Json:
    """The mission document, the tasks' windows set around the estimated schedule."""
    points_lonlat = np.vstack([np.array([u.base.lonlat for u in uavs]), np.array([s.lonlat for s in sites])]
                              + [t.coords_lonlat for t in tasks] + [d.lonlat(r) for _, r in nfz_rings])
    west, south = points_lonlat.min(axis=0) - 0.25
    east, north = points_lonlat.max(axis=0) + 0.25
    t_w, t_s, t_e, t_n, grid = region_elevation_ft(float(west), float(south), float(east), float(north))
    mission: Json = {
        "format": MISSION_FORMAT,
        "name": f"{d.spec.name}: {REGION_NAME}",
        "uavs": [uav_document(u) for u in uavs],
        "ground_stations": stations,
        "tasks": [task_document(t) for t in tasks],
        "no_fly_zones": [
            {"id": name, "polygon": {"type": "Polygon", "coordinates": [[lonlat_list(p) for p in closed_ring(d.lonlat(ring))]]}}
            for name, ring in nfz_rings
        ],
        "time_dependencies": [{"a": tasks[a].id, "relation": r.value, "b": tasks[b].id} for a, r, b in dependencies],
        "vehicle_dependencies": vehicle,
        "terrain": {"west": t_w, "south": t_s, "east": t_e, "north": t_n,
                    "elevation_ft": [[int(v) for v in r] for r in grid]},
        "settings": {"nfz_margin_nm": NFZ_MARGIN_NM, "sample_s": 30.0, "min_separation_nm": 0.1,
                     "risk_separation_nm": 2.0, "risk_ground_clearance_ft": 1000.0, "low_fuel_fraction": 0.2},
    }
    # Windows around the estimated schedule, with a slack that shrinks as the dataset id grows.
    slack = max(600.0, 3000.0 - 2400.0 * d.level)
    for t in windowed:
        if d.spec.window_slack_s is not None:  # sized missions: each window its own slack
            slack = float(d.rng.uniform(*d.spec.window_slack_s))
        earliest = delayed.get(t, max(0.0, math.floor((sched.start_s[t] - slack) / 60.0) * 60.0))
        latest = math.ceil((sched.end_s[t] + slack) / 60.0) * 60.0
        tasks[t].window = (float(earliest), float(latest))
    mission["tasks"] = [task_document(t) for t in tasks]
    return mission


def _plan_document(uavs: list[DesignUav], tasks: list[DesignTask], assigned: list[list[int]],
                   stations: list[Json], gcs_of: dict[int, int], flights: _Flights, sched: Schedule) -> Json:
    """The known plan as a `wrnsga-plan/1` document."""
    n_t, n_u = len(tasks), len(uavs)
    path_profile, return_profile = flights.path_profile, flights.return_profile
    order = sorted(range(n_t), key=lambda t: (float(sched.start_s[t]), t))
    type_of = {u: uavs[u].kind.name for u in range(n_u)}
    plan_gcs: dict[str, str] = {}
    for u in range(n_u):
        if u in gcs_of:
            plan_gcs[uavs[u].id] = str(stations[gcs_of[u]]["id"])
        else:
            accepting = [s for s in stations if type_of[u] in s["uav_types"]]  # type: ignore[operator]
            plan_gcs[uavs[u].id] = str((accepting or stations)[0]["id"])
    names = ("min", "max")
    plan: Json = {
        "format": PLAN_FORMAT,
        "tasks": {
            tasks[t].id: {
                "uavs": [uavs[u].id for u in assigned[t]],
                "profiles": [names[path_profile[(t, u)]] for u in assigned[t]],
                "sensors": [sensor_choice(tasks[t], uavs[u]) for u in assigned[t]],
            }
            for t in range(n_t)
        },
        "order": [tasks[t].id for t in order],
        "gcs": plan_gcs,
        "return_profiles": {uavs[u].id: names[return_profile.get(u, 0)] for u in range(n_u)},
    }
    return plan
