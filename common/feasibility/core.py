"""The plan's combinatorial core in integer ticks, read once from the fitness tables: what the
CP-SAT model (`common.feasibility.model`) and the greedy serial schedule
(`common.feasibility.greedy`) share (docs/MODEL.md, "The constraint-programming seed").

Every leg is taken with its fastest profile among those that have a route, so that timing is a
relaxation of the real constraints and a plan built on it decodes exactly with those profiles.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.fitness.evaluator import Fitness
from common.mission.model import Relation

__all__ = ["GAP_TICKS", "RELATIONS", "TICKS_PER_S", "Core", "Hint"]

#: Times in the model are integers: tenths of a second. The kernel's strict inequalities hold
#: with a 1 s gap, which is 10 ticks; equalities compare durations rounded to a tick.
TICKS_PER_S = 10
GAP_TICKS = TICKS_PER_S  # the kernel's 1 s gap of strict relations
RELATIONS: tuple[Relation, ...] = tuple(Relation)


@dataclass(frozen=True, slots=True)
class Core:
    """T tasks, U UAVs, G GCSs; node T is the UAV's base in the leg arrays.

    eligible (T, U) bool: u carries a sensor task t accepts and may fly at its altitude;
    k_max (T,): most UAVs task t may take (1 unless multi-UAV); duration_ticks (T, U + 1):
    the task's duration with k UAVs at [t, k] (k >= 1), rounded to a tick;
    leg_ticks (U, T + 1, T + 1): the fastest leg's time, rounded down (-1: no route);
    leg_profile (U, T + 1, T + 1): that fastest profile; window_lo/hi_ticks (T,): lo rounded down,
    hi rounded up (hi -1: no window); deps (D, 3): (a, relation index, b); vdeps (V, 3):
    (a, 0 same / 1 different, b); gcs_accepts (U, G); gcs_max_uavs (G,); sensor (T, U): the
    cheapest accepted sensor of u for t (-1 if none); horizon_ticks: an upper bound of any
    start time of the model; leg_proved_clear (U, T + 1, T + 1): the chosen profile is proved
    clear of the terrain (all True for the check).
    """

    n_tasks: int
    n_uavs: int
    n_gcs: int
    eligible: np.ndarray
    k_max: np.ndarray
    duration_ticks: np.ndarray
    leg_ticks: np.ndarray
    leg_profile: np.ndarray
    window_lo_ticks: np.ndarray
    window_hi_ticks: np.ndarray
    deps: np.ndarray
    vdeps: np.ndarray
    gcs_accepts: np.ndarray
    gcs_max_uavs: np.ndarray
    gcs_distance: np.ndarray
    sensor: np.ndarray
    max_flight_ticks: np.ndarray
    horizon_ticks: int
    leg_proved_clear: np.ndarray
    leg_in_reach: np.ndarray
    task_in_reach: np.ndarray
    leg_fuel_mg: np.ndarray
    leg_dist_e4nm: np.ndarray
    wait_burn_mg_tick: np.ndarray
    sensor_burn_mg_tick: np.ndarray
    task_dist_e4nm_tick: np.ndarray
    fuel_mg: np.ndarray
    range_e4nm: np.ndarray

    @classmethod
    def of(cls, fitness: Fitness, *, flown: bool = False) -> Core:
        """flown (the seed model): legs proved clear of the terrain are preferred to faster ones
        that are not, and pairs that perform a task under the terrain are not eligible; the
        check (flown False) keeps the relaxation: any leg with a route, its fastest profile."""
        tb, space = fitness.tables, fitness.space
        n_t, n_u, n_g = space.n_tasks, space.n_uavs, space.n_gcs
        altitude_ok = tb.task_altitude_ft <= tb.uav_max_altitude_ft[None, :]
        eligible = np.asarray(space.capable) & altitude_ok
        if flown:
            eligible = eligible & np.asarray(tb.task_clear)
        n_eligible = eligible.sum(axis=1)
        k_max = np.where(space.multi_uav, np.maximum(n_eligible, 1), 1).astype(np.int64)
        duration = np.zeros((n_t, n_u + 1), np.int64)
        for t in range(n_t):
            for k in range(1, n_u + 1):
                duration[t, k] = round(tb.task_duration_s[t] / k * TICKS_PER_S)
        # Fastest profile with a route; a leg with none in either profile is not an arc.
        times = np.where(tb.leg_ok, tb.leg_time_s, np.inf)
        preference = np.where(np.asarray(tb.leg_clear), times, times + 1e9) if flown else times
        profile = np.argmin(preference, axis=3).astype(np.int64)
        fastest = np.take_along_axis(times, profile[..., None], axis=3)[..., 0]
        leg = np.where(np.isfinite(fastest), np.floor(np.nan_to_num(fastest, posinf=0.0) * TICKS_PER_S), -1)
        lo = np.floor(np.asarray(tb.task_window_lo_s) * TICKS_PER_S).astype(np.int64)
        hi_s = np.asarray(tb.task_window_hi_s)
        hi = np.where(np.isfinite(hi_s), np.ceil(np.nan_to_num(hi_s, posinf=0.0) * TICKS_PER_S), -1).astype(np.int64)
        deps = np.stack([tb.dep_a, tb.dep_relation, tb.dep_b], axis=1).astype(np.int64).reshape(-1, 3)
        vdeps = np.stack([tb.vdep_a, tb.vdep_relation, tb.vdep_b], axis=1).astype(np.int64).reshape(-1, 3)
        burn = np.where(space.sensor_ok, np.asarray(tb.sensor_fuel_kg_h)[None, :, :], np.inf)
        sensor = np.where(space.sensor_ok.any(axis=2), np.argmin(burn, axis=2), -1).astype(np.int64)
        finite_legs = leg[leg >= 0]
        longest_leg = int(finite_legs.max()) if finite_legs.size else 0
        horizon = int(max(int(lo.max(initial=0)), int(hi.max(initial=0))) + duration[:, 1].sum()
                      + (n_t + 2) * longest_leg + 100 * TICKS_PER_S)
        return cls(
            n_tasks=n_t, n_uavs=n_u, n_gcs=n_g, eligible=eligible, k_max=k_max, duration_ticks=duration,
            leg_ticks=leg.astype(np.int64), leg_profile=profile, window_lo_ticks=lo, window_hi_ticks=hi,
            deps=deps, vdeps=vdeps, gcs_accepts=np.asarray(space.gcs_accepts), gcs_max_uavs=np.asarray(tb.gcs_max_uavs),
            gcs_distance=np.asarray(space.gcs_distance), sensor=sensor,
            max_flight_ticks=np.floor(np.asarray(tb.uav_max_flight_time_s) * TICKS_PER_S).astype(np.int64),
            horizon_ticks=horizon,
            leg_proved_clear=np.take_along_axis(np.asarray(tb.leg_clear), profile[..., None], axis=3)[..., 0] | (not flown),
            **_flown(fitness, profile, sensor),
        )

    def has_window(self, t: int) -> bool:
        return bool(self.window_hi_ticks[t] >= 0) or bool(self.window_lo_ticks[t] > 0)


@dataclass(frozen=True, slots=True)
class Hint:
    """A plan to start the search from: assignment (T, U) bool, each UAV's task sequence,
    start times in ticks (T,), GCS per UAV (U,)."""

    assign: np.ndarray
    sequences: tuple[tuple[int, ...], ...]
    start_ticks: np.ndarray
    gcs: np.ndarray


def _flown(fitness: Fitness, profile: np.ndarray, sensor: np.ndarray) -> dict[str, np.ndarray]:
    """GCS reach, fuel and distance of the fastest legs, for the seed model's bounds."""
    tb, geometry = fitness.tables, fitness.geometry
    n_t, n_u, n_g = tb.n_tasks, tb.n_uavs, tb.n_gcs
    gcs = np.stack([np.asarray(tb.gcs_x), np.asarray(tb.gcs_y)], axis=1).reshape(n_g, 2)
    reach = np.asarray(tb.gcs_range_nm)
    pick = profile[..., None]
    start = np.take_along_axis(np.asarray(tb.leg_wp_start), pick, axis=3)[..., 0]
    count = np.take_along_axis(np.asarray(tb.leg_wp_count), pick, axis=3)[..., 0]
    wp = np.stack([np.asarray(tb.wp_x), np.asarray(tb.wp_y)], axis=1)
    # A polyline's farthest point from a GCS is one of its vertices (distance is convex on a segment).
    wp_far = np.hypot(wp[:, None, 0] - gcs[None, :, 0], wp[:, None, 1] - gcs[None, :, 1]) if len(wp) else np.zeros((0, n_g))
    leg_far = np.zeros((n_u, n_t + 1, n_t + 1, n_g))
    for index in np.ndindex(n_u, n_t + 1, n_t + 1):
        k0, k = int(start[index]), int(count[index])
        if k > 0:
            leg_far[index] = wp_far[k0:k0 + k].max(axis=0)
    for u in range(n_u):  # the base itself, at take-off and landing
        base_far = np.hypot(*(geometry.base_xy[u] - gcs).T)
        leg_far[u, n_t, :, :] = np.maximum(leg_far[u, n_t, :, :], base_far)
        leg_far[u, :, n_t, :] = np.maximum(leg_far[u, :, n_t, :], base_far)
    task_far = np.zeros((n_t, n_g))
    for t, path in enumerate(geometry.task_paths):
        task_far[t] = np.hypot(path[:, None, 0] - gcs[None, :, 0], path[:, None, 1] - gcs[None, :, 1]).max(axis=0)
    leg_fuel = np.take_along_axis(np.asarray(tb.leg_fuel_kg), pick, axis=3)[..., 0]
    leg_dist = np.take_along_axis(np.asarray(tb.leg_dist_nm), pick, axis=3)[..., 0]
    per_tick = 1e6 / 3600.0 / TICKS_PER_S  # mg per tick at 1 kg/h
    sensor_rate = np.where(sensor >= 0, np.take_along_axis(
        np.broadcast_to(np.asarray(tb.sensor_fuel_kg_h)[None, :, :], (n_t, n_u, tb.sensor_fuel_kg_h.shape[1])),
        np.maximum(sensor, 0)[..., None], axis=2)[..., 0], 0.0)
    return {
        "leg_in_reach": leg_far <= reach[None, None, None, :],
        "task_in_reach": task_far <= reach[None, :],
        "leg_fuel_mg": np.round(np.nan_to_num(leg_fuel) * 1e6).astype(np.int64),
        "leg_dist_e4nm": np.round(np.nan_to_num(leg_dist) * 1e4).astype(np.int64),
        "wait_burn_mg_tick": np.round(np.asarray(tb.task_fuel_kg_h) * per_tick).astype(np.int64),
        "sensor_burn_mg_tick": np.round(sensor_rate * per_tick).astype(np.int64),
        "task_dist_e4nm_tick": np.round(np.asarray(tb.task_speed_kn) * 1e4 / 3600.0 / TICKS_PER_S).astype(np.int64),
        "fuel_mg": np.floor(np.asarray(tb.uav_fuel_kg) * 1e6).astype(np.int64),
        "range_e4nm": np.floor(np.asarray(tb.uav_range_nm) * 1e4).astype(np.int64),
    }
