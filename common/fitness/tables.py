"""Per-mission tables that the compiled fitness reads: every leg precomputed once (docs/MODEL.md,
"How a plan flies"), so that evaluating a plan never plans a route.

Node indices of a leg: `from` is a task's exit (0..T-1) or the UAV's base (T); `to` is a task's
entry (0..T-1) or the base (T). Profile 0 is min_consumption, 1 is max_speed.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from common.arrays import read_only

from common.geometry.clearance import path_clear
from common.geometry.plane import MissionGeometry
from common.geometry.horizon import HORIZON_AZIMUTHS, HORIZON_DR_NM, gcs_horizons, horizon_envelope
from common.mission.model import Mission, Relation, Uav, VehicleRelation
from common.geometry.routes import RouteMethod, Routes, shortest_routes
from common.search.space import SearchSpace
from common.geometry.terrain import TerrainModel

__all__ = ["FEET_PER_NM", "RELATION_CODES", "KernelTables", "build_tables", "leg_trajectory"]

FEET_PER_NM = 6076.12
RELATION_CODES = {r: i for i, r in enumerate(Relation)}
VEHICLE_CODES = {VehicleRelation.SAME: 0, VehicleRelation.DIFFERENT: 1}


class KernelTables(NamedTuple):
    """Read-only arrays for `common.fitness.kernel`. T tasks, U UAVs, G GCSs, S sensor types, N = T + 1.

    Legs (U, N, N, 2): time_s, fuel_kg, dist_nm, ok (a route exists), clear (proved never under
    the terrain, `common.geometry.clearance`), climb_end_s (end of the
    first altitude change), descent_start_s (start of the last one), wp_start/wp_count into the
    flat leg waypoints wp_t (s since departure), wp_x, wp_y (NM), wp_z (ft MSL).
    Tasks: duration_s (T,), window_lo/hi_s (T,) (0 / inf when absent), altitude_ft (T, U),
    clear (T, U) (performing the task at that UAV's altitude never goes under the terrain),
    path_ok (T,) (the task's own line enters no grown NFZ: a `path` violation per UAV doing it),
    path_start/count (T,) into tp_frac (share of the task's duration), tp_x, tp_y.
    horizon_slope (G, A, R): per GCS, azimuth bin and range bin, the steepest terrain slope
    (ft per NM) seen from the antenna up to that range: a UAV is in line of sight when its own
    slope from the antenna is at least that (a viewshed, `common.geometry.horizon.gcs_horizons`).
    horizon_envelope (G, 2, R): its lowest and steepest slope over the azimuths, per range bin.
    """

    n_tasks: int
    n_uavs: int
    n_gcs: int
    leg_time_s: np.ndarray
    leg_fuel_kg: np.ndarray
    leg_dist_nm: np.ndarray
    leg_ok: np.ndarray
    leg_clear: np.ndarray
    leg_climb_end_s: np.ndarray
    leg_descent_start_s: np.ndarray
    leg_wp_start: np.ndarray
    leg_wp_count: np.ndarray
    wp_t: np.ndarray
    wp_x: np.ndarray
    wp_y: np.ndarray
    wp_z: np.ndarray
    task_duration_s: np.ndarray
    task_window_lo_s: np.ndarray
    task_window_hi_s: np.ndarray
    task_altitude_ft: np.ndarray
    task_clear: np.ndarray
    task_path_ok: np.ndarray
    task_path_start: np.ndarray
    task_path_count: np.ndarray
    tp_frac: np.ndarray
    tp_x: np.ndarray
    tp_y: np.ndarray
    task_speed_kn: np.ndarray
    task_fuel_kg_h: np.ndarray
    sensor_ok: np.ndarray
    sensor_fuel_kg_h: np.ndarray
    sensor_cost_per_h: np.ndarray
    uav_fuel_kg: np.ndarray
    uav_cost_per_h: np.ndarray
    uav_max_flight_time_s: np.ndarray
    uav_range_nm: np.ndarray
    uav_max_altitude_ft: np.ndarray
    gcs_accepts: np.ndarray
    gcs_x: np.ndarray
    gcs_y: np.ndarray
    gcs_antenna_ft: np.ndarray
    gcs_range_nm: np.ndarray
    gcs_max_uavs: np.ndarray
    dep_a: np.ndarray
    dep_b: np.ndarray
    dep_relation: np.ndarray
    vdep_a: np.ndarray
    vdep_b: np.ndarray
    vdep_relation: np.ndarray
    terrain_grid_ft: np.ndarray
    terrain_x0: float
    terrain_y0: float
    terrain_dx: float
    terrain_dy: float
    terrain_max_ft: float
    horizon_slope: np.ndarray
    horizon_envelope: np.ndarray
    horizon_dr_nm: float
    max_leg_wp: int
    max_task_wp: int
    sample_s: float
    min_separation_nm: float
    risk_separation_nm: float
    risk_ground_clearance_ft: float
    low_fuel_fraction: float


def _altitude_change(uav: Uav, from_ft: float, to_ft: float) -> tuple[float, float, float]:
    """(time_s, fuel_kg, ground distance NM) of climbing or descending between two altitudes."""
    if to_ft == from_ft:
        return 0.0, 0.0, 0.0
    profile = uav.profiles.climb if to_ft > from_ft else uav.profiles.descent
    time_s = abs(to_ft - from_ft) / profile.rate_ft_min * 60.0
    return time_s, profile.fuel_kg_h * time_s / 3600.0, profile.speed_kn * time_s / 3600.0


def leg_trajectory(
    uav: Uav, route_xy: np.ndarray, from_ft: float, to_ft: float, profile: int
) -> tuple[np.ndarray, float, float, float, float, float]:
    """One leg flown with a cruise profile (docs/MODEL.md): change altitude, cruise, change altitude.

    Returns (waypoints (k, 4) of [s since departure, x NM, y NM, z ft], time_s, fuel_kg,
    ground distance NM, end of the first altitude change s, start of the last one s).
    The leg's ground distance is max(route length, both altitude changes' distances); when the
    altitude changes need more ground than the route has, the UAV's progress along the route is
    scaled down so that it still arrives at the route's end (it spirals on the way).
    """
    cruise = uav.profiles.cruise(profile)
    t1, f1, d1 = _altitude_change(uav, from_ft, cruise.altitude_ft)
    t3, f3, d3 = _altitude_change(uav, cruise.altitude_ft, to_ft)
    seg = np.hypot(*np.diff(route_xy, axis=0).T) if len(route_xy) > 1 else np.zeros(0)
    length = float(seg.sum())
    cruise_nm = max(0.0, length - d1 - d3)
    t2 = cruise_nm / cruise.speed_kn * 3600.0
    f2 = cruise.fuel_kg_h * t2 / 3600.0
    ground_nm = max(length, d1 + d3)
    total_s = t1 + t2 + t3
    scale = length / ground_nm if ground_nm > 0 else 0.0
    # Breakpoints in ground distance flown, mapped onto the route by `scale`.
    ground_marks = [0.0, d1, d1 + cruise_nm, ground_nm]
    time_marks = [0.0, t1, t1 + t2, total_s]
    alt_marks = [from_ft, cruise.altitude_ft, cruise.altitude_ft, to_ft]
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    route_marks = sorted(set([m * scale for m in ground_marks] + list(cum)))
    rows = []
    for r in route_marks:
        g = r / scale if scale > 0 else 0.0
        t = float(np.interp(g, ground_marks, time_marks))
        z = float(np.interp(g, ground_marks, alt_marks))
        x = float(np.interp(r, cum, route_xy[:, 0]))
        y = float(np.interp(r, cum, route_xy[:, 1]))
        rows.append((t, x, y, z))
    if scale == 0.0:
        # No horizontal motion: climb and descend over the point.
        x, y = float(route_xy[0, 0]), float(route_xy[0, 1])
        rows = [(t, x, y, z) for t, z in zip(time_marks, alt_marks)]
    waypoints = np.array(rows, dtype=float)
    waypoints[-1, 0] = total_s
    return waypoints, total_s, f1 + f2 + f3, ground_nm, t1, t1 + t2


def _task_path_ok(geometry: MissionGeometry, n_tasks: int) -> np.ndarray:
    """(T,) bool: False for a task whose line crosses a grown NFZ (`MissionGeometry.task_crossings`)."""
    ok = np.ones(n_tasks, dtype=np.bool_)
    for t, _, _ in geometry.task_crossings():
        ok[t] = False
    return ok


def build_tables(mission: Mission, space: SearchSpace, geometry: MissionGeometry | None = None,
                 routes: Routes | None = None, route_method: RouteMethod = "visibility",
                 ) -> tuple[KernelTables, Routes, MissionGeometry, TerrainModel]:
    """Precompute every leg of every UAV (once per mission; seconds at most with the exact
    visibility-graph routes, much longer with the paper's Theta*)."""
    geometry = geometry or MissionGeometry.of(mission)
    terrain = TerrainModel.of(mission.terrain, geometry.projection)
    n_t, n_u, n_g = len(mission.tasks), len(mission.uavs), len(mission.ground_stations)
    n = n_t + 1
    # Route points: task entries 0..T-1, task exits T..2T-1, bases 2T..2T+U-1.
    points = np.concatenate([geometry.entry_xy, geometry.exit_xy, geometry.base_xy]).reshape(-1, 2)
    routes = routes or shortest_routes(points, geometry.grown_nfz, method=route_method)

    def from_point(a: int, u: int) -> int:
        return n_t + a if a < n_t else 2 * n_t + u

    def to_point(b: int, u: int) -> int:
        return b if b < n_t else 2 * n_t + u

    base_ft = terrain.elevation_ft(np.array([u.base for u in mission.uavs]).reshape(-1, 2))
    task_alt = np.array(
        [[t.altitude_ft if t.altitude_ft is not None else u.profiles.min_consumption.altitude_ft
          for u in mission.uavs] for t in mission.tasks], dtype=float).reshape(n_t, n_u)

    shape = (n_u, n, n, 2)
    time_s, fuel_kg, dist_nm = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    climb_end, descent_start = np.zeros(shape), np.zeros(shape)
    ok = np.zeros(shape, dtype=np.bool_)
    clear = np.zeros(shape, dtype=np.bool_)
    grid = (terrain.grid_ft, terrain.x0, terrain.y0, terrain.dx, terrain.dy)
    wp_start, wp_count = np.zeros(shape, np.int64), np.zeros(shape, np.int64)
    waypoints: list[np.ndarray] = []
    offset = 0
    for u, uav in enumerate(mission.uavs):
        for a in range(n):
            for b in range(n):
                if a == b and a < n_t:
                    continue  # a task never follows itself
                pa, pb = from_point(a, u), to_point(b, u)
                path = routes.path(pa, pb)
                reachable = path is not None
                if path is None:
                    path = points[[pa, pb]]
                from_ft = base_ft[u] if a == n_t else task_alt[a, u]
                to_ft = base_ft[u] if b == n_t else task_alt[b, u]
                for p in (0, 1):
                    wps, t, f, d, c_end, d_start = leg_trajectory(uav, path, from_ft, to_ft, p)
                    idx = (u, a, b, p)
                    time_s[idx], fuel_kg[idx], dist_nm[idx] = t, f, d
                    climb_end[idx], descent_start[idx] = c_end, d_start
                    ok[idx] = reachable
                    clear[idx] = path_clear(wps[:, 1], wps[:, 2], wps[:, 3], *grid)
                    wp_start[idx], wp_count[idx] = offset, len(wps)
                    waypoints.append(wps)
                    offset += len(wps)
    wp = np.concatenate(waypoints) if waypoints else np.zeros((0, 4))

    task_paths = geometry.task_paths
    tp_start = np.cumsum([0] + [len(p) for p in task_paths[:-1]]).astype(np.int64) if n_t else np.zeros(0, np.int64)
    tp_frac_parts = []
    for path in task_paths:
        seg = np.hypot(*np.diff(path, axis=0).T) if len(path) > 1 else np.zeros(0)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        tp_frac_parts.append(cum / cum[-1] if cum[-1] > 0 else np.zeros(len(path)))
    tp_all = np.concatenate(task_paths) if n_t else np.zeros((0, 2))

    sensor_types = mission.sensor_types
    sensor_fuel = np.zeros((n_u, len(sensor_types)))
    sensor_cost = np.zeros((n_u, len(sensor_types)))
    for u, uav in enumerate(mission.uavs):
        for s, name in enumerate(sensor_types):
            sensor = uav.sensor(name)
            if sensor is not None:
                sensor_fuel[u, s], sensor_cost[u, s] = sensor.fuel_kg_h, sensor.cost_per_h

    task_index = {t.id: i for i, t in enumerate(mission.tasks)}
    gcs_ground = terrain.elevation_ft(np.array([g.position for g in mission.ground_stations]).reshape(-1, 2))
    settings = mission.settings
    gcs_antenna = gcs_ground + np.array([g.antenna_ft for g in mission.ground_stations], dtype=float)
    # One range for every GCS so the viewsheds stack; beyond a GCS's own range a UAV breaks
    # the range constraint anyway, and risk is only computed for valid plans.
    horizon_range = max((g.range_nm for g in mission.ground_stations), default=0.0) + HORIZON_DR_NM
    horizons = np.stack([
        gcs_horizons(terrain.grid_ft, terrain.x0, terrain.y0, terrain.dx, terrain.dy,
                     float(geometry.gcs_xy[g, 0]), float(geometry.gcs_xy[g, 1]), float(gcs_antenna[g]),
                     horizon_range, HORIZON_AZIMUTHS, HORIZON_DR_NM)
        for g in range(n_g)
    ]) if n_g else np.zeros((0, HORIZON_AZIMUTHS, 1))
    tables = KernelTables(
        n_tasks=n_t,
        n_uavs=n_u,
        n_gcs=n_g,
        leg_time_s=read_only(time_s),
        leg_fuel_kg=read_only(fuel_kg),
        leg_dist_nm=read_only(dist_nm),
        leg_ok=read_only(ok),
        leg_clear=read_only(clear),
        leg_climb_end_s=read_only(climb_end),
        leg_descent_start_s=read_only(descent_start),
        leg_wp_start=read_only(wp_start),
        leg_wp_count=read_only(wp_count),
        wp_t=read_only(wp[:, 0]),
        wp_x=read_only(wp[:, 1]),
        wp_y=read_only(wp[:, 2]),
        wp_z=read_only(wp[:, 3]),
        task_duration_s=read_only([t.duration_s for t in mission.tasks], float),
        task_window_lo_s=read_only([t.window_s[0] if t.window_s else 0.0 for t in mission.tasks], float),
        task_window_hi_s=read_only([t.window_s[1] if t.window_s else np.inf for t in mission.tasks], float),
        task_altitude_ft=read_only(task_alt),
        task_clear=read_only(np.array(
            [[path_clear(path[:, 0], path[:, 1], np.full(len(path), task_alt[t, u]), *grid)
              for u in range(n_u)] for t, path in enumerate(task_paths)], dtype=np.bool_).reshape(n_t, n_u)),
        task_path_ok=read_only(_task_path_ok(geometry, n_t)),
        task_path_start=read_only(tp_start, np.int64),
        task_path_count=read_only([len(p) for p in task_paths], np.int64),
        tp_frac=read_only(np.concatenate(tp_frac_parts) if n_t else np.zeros(0), float),
        tp_x=read_only(tp_all[:, 0], float),
        tp_y=read_only(tp_all[:, 1], float),
        task_speed_kn=read_only([u.profiles.min_consumption.speed_kn for u in mission.uavs], float),
        task_fuel_kg_h=read_only([u.profiles.min_consumption.fuel_kg_h for u in mission.uavs], float),
        sensor_ok=read_only(space.sensor_ok),
        sensor_fuel_kg_h=read_only(sensor_fuel),
        sensor_cost_per_h=read_only(sensor_cost),
        uav_fuel_kg=read_only([u.fuel_kg for u in mission.uavs], float),
        uav_cost_per_h=read_only([u.cost_per_h for u in mission.uavs], float),
        uav_max_flight_time_s=read_only([u.max_flight_time_h * 3600.0 for u in mission.uavs], float),
        uav_range_nm=read_only([u.range_nm for u in mission.uavs], float),
        uav_max_altitude_ft=read_only([u.max_altitude_ft for u in mission.uavs], float),
        gcs_accepts=read_only(space.gcs_accepts),
        gcs_x=read_only(geometry.gcs_xy[:, 0], float),
        gcs_y=read_only(geometry.gcs_xy[:, 1], float),
        gcs_antenna_ft=read_only(gcs_antenna, float),
        gcs_range_nm=read_only([g.range_nm for g in mission.ground_stations], float),
        gcs_max_uavs=read_only([g.max_uavs for g in mission.ground_stations], np.int64),
        dep_a=read_only([task_index[d.a] for d in mission.time_dependencies], np.int64),
        dep_b=read_only([task_index[d.b] for d in mission.time_dependencies], np.int64),
        dep_relation=read_only([RELATION_CODES[d.relation] for d in mission.time_dependencies], np.int64),
        vdep_a=read_only([task_index[d.a] for d in mission.vehicle_dependencies], np.int64),
        vdep_b=read_only([task_index[d.b] for d in mission.vehicle_dependencies], np.int64),
        vdep_relation=read_only([VEHICLE_CODES[d.relation] for d in mission.vehicle_dependencies], np.int64),
        terrain_grid_ft=read_only(terrain.grid_ft, float),
        terrain_x0=float(terrain.x0),
        terrain_y0=float(terrain.y0),
        terrain_dx=float(terrain.dx),
        terrain_dy=float(terrain.dy),
        terrain_max_ft=float(np.max(terrain.grid_ft)) if terrain.grid_ft.size else 0.0,
        horizon_slope=read_only(horizons),
        horizon_envelope=read_only(horizon_envelope(horizons)),
        horizon_dr_nm=HORIZON_DR_NM,
        max_leg_wp=int(wp_count.max()) if wp_count.size else 0,
        max_task_wp=max([len(p) for p in task_paths], default=1),
        sample_s=float(settings.sample_s),
        min_separation_nm=float(settings.min_separation_nm),
        risk_separation_nm=float(settings.risk_separation_nm),
        risk_ground_clearance_ft=float(settings.risk_ground_clearance_ft),
        low_fuel_fraction=float(settings.low_fuel_fraction),
    )
    return tables, routes, geometry, terrain
