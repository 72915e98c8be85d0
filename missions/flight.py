"""A rough flight model the generator designs known plans with (docs/MODEL.md, "How a plan flies").

This is not the fitness: it estimates routes, leg times, fuel and the earliest schedule well
enough to place windows and dependencies around a chosen assignment with some slack; the real
fitness (`common.fitness.evaluator`) then proves the bundled plan valid.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy.sparse.csgraph import dijkstra

from common.mission.model import Relation
from common.geometry.projection import LocalProjection

from .catalog import UavType, elevation_at_ft

__all__ = ["RouteFinder", "Leg", "PlannedUav", "PlannedTask", "Schedule", "leg_of", "schedule"]

_STRICT_GAP_S = 1.0


class RouteFinder:
    """Shortest routes (local plane NM) around polygons, on a visibility graph of their vertices.

    Which vertices see each other does not depend on the route's ends, so that part of the graph
    is found once per finder; each route adds only its two ends' sight lines, tested in one
    vectorised call per obstacle. The graph, and so every route, is the one a pair-by-pair
    `clear` builds (the bundled datasets depend on it)."""

    def __init__(self, obstacles: list[shapely.Polygon]) -> None:
        self.obstacles = [o for o in obstacles if not o.is_empty]
        for polygon in self.obstacles:
            shapely.prepare(polygon)
        vertices = [np.asarray(o.exterior.coords)[:-1] for o in self.obstacles]
        self.vertices = np.concatenate(vertices) if vertices else np.empty((0, 2))
        self._vertex_weights: np.ndarray | None = None

    def clear(self, a: np.ndarray, b: np.ndarray) -> bool:
        """The open segment a-b does not meet any obstacle's interior."""
        return bool(self._clear_from(np.asarray(a, float), np.asarray(b, float)[None, :])[0])

    def _clear_from(self, a: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """(n,) bool: `clear(a, targets[j])` for every j, one GEOS call per obstacle."""
        # np.allclose(a, b) with its default tolerances, on plain floats.
        same = np.array([abs(a[0] - b[0]) <= 1e-8 + 1e-5 * abs(b[0]) and abs(a[1] - b[1]) <= 1e-8 + 1e-5 * abs(b[1])
                         for b in targets.tolist()], dtype=bool)
        result = np.ones(len(targets), dtype=bool)
        check = np.flatnonzero(~same)
        if check.size and self.obstacles:
            lines = shapely.linestrings(np.stack([np.broadcast_to(a, (check.size, 2)), targets[check]], axis=1))
            blocked = np.zeros(check.size, dtype=bool)
            for polygon in self.obstacles:
                blocked |= shapely.relate_pattern(lines, polygon, "T********")
            result[check] = ~blocked
        return result

    def _weights_among_vertices(self) -> np.ndarray:
        if self._vertex_weights is None:
            vertices = self.vertices
            n = len(vertices)
            weights = np.zeros((n, n))
            for i in range(n - 1):
                for j in np.flatnonzero(self._clear_from(vertices[i], vertices[i + 1:])) + i + 1:
                    weights[i, j] = weights[j, i] = float(np.hypot(*(vertices[i] - vertices[j]))) + 1e-9
            self._vertex_weights = weights
        return self._vertex_weights

    def route(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(k, 2) polyline from a to b; the straight segment when nothing is in the way."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        if self.clear(a, b):
            return np.array([a, b])
        nodes = np.vstack([a, b, self.vertices])
        n = len(nodes)
        weights = np.zeros((n, n))
        weights[2:, 2:] = self._weights_among_vertices()
        for i in (0, 1):
            for j in np.flatnonzero(self._clear_from(nodes[i], nodes[2:])) + 2:
                weights[i, j] = weights[j, i] = float(np.hypot(*(nodes[i] - nodes[j]))) + 1e-9
        dist, pred = dijkstra(weights, directed=False, indices=0, return_predecessors=True)
        if not np.isfinite(dist[1]):
            raise ValueError("no route")
        path = [1]
        while path[-1] != 0:
            path.append(int(pred[path[-1]]))
        return nodes[path[::-1]]


@dataclass(frozen=True, slots=True)
class Leg:
    """One estimated leg: time (s), fuel (kg), ground distance (NM), the route polyline (NM),
    and the lowest terrain clearance (ft) met along it."""

    time_s: float
    fuel_kg: float
    distance_nm: float
    route_xy: np.ndarray = field(repr=False)
    min_clearance_ft: float


def _change(kind: UavType, from_ft: float, to_ft: float) -> tuple[float, float, float]:
    """Time (s), fuel (kg) and ground distance (NM) of an altitude change."""
    profile = kind.climb if to_ft > from_ft else kind.descent
    time_s = abs(to_ft - from_ft) / profile.rate_ft_min * 60.0
    return time_s, profile.fuel_kg_h * time_s / 3600.0, profile.speed_kn * time_s / 3600.0


def leg_of(kind: UavType, route_xy: np.ndarray, from_ft: float, cruise: int, to_ft: float,
           projection: LocalProjection) -> Leg:
    """Estimate a leg along `route_xy` flown with cruise profile 0 (min) or 1 (max)."""
    profile = kind.max_speed if cruise == 1 else kind.min_consumption
    t1, f1, d1 = _change(kind, from_ft, profile.altitude_ft)
    t2, f2, d2 = _change(kind, profile.altitude_ft, to_ft)
    seg = np.hypot(*np.diff(route_xy, axis=0).T) if len(route_xy) > 1 else np.zeros(0)
    length = float(seg.sum())
    cruise_nm = max(0.0, length - d1 - d2)
    tc = cruise_nm / profile.speed_kn * 3600.0
    # Terrain clearance along the route, with the climb at the start and the descent at the end.
    clearance = np.inf
    if length > 0:
        s = np.linspace(0.0, length, max(2, int(length / 0.5) + 1))
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        xy = np.stack([np.interp(s, cum, route_xy[:, 0]), np.interp(s, cum, route_xy[:, 1])], axis=1)
        lonlat = projection.to_lonlat(xy)
        ground = elevation_at_ft(lonlat[:, 0], lonlat[:, 1])
        alt = np.full(len(s), profile.altitude_ft)
        if d1 > 0:
            alt = np.where(s < d1, from_ft + (profile.altitude_ft - from_ft) * s / d1, alt)
        if d2 > 0:
            rest = length - s
            alt = np.where(rest < d2, to_ft + (profile.altitude_ft - to_ft) * rest / d2, alt)
        inner = (s > 1.5) & (s < length - 1.5)
        if inner.any():
            clearance = float((alt - ground)[inner].min())
    return Leg(t1 + t2 + tc, f1 + f2 + profile.fuel_kg_h * tc / 3600.0, max(length, d1 + d2), route_xy, clearance)


@dataclass(slots=True)
class PlannedTask:
    """A task as the designer sees it: duration per UAV (s), window, UAVs doing it."""

    index: int
    duration_s: float
    uavs: list[int]
    window_s: tuple[float, float] | None = None

    @property
    def share_s(self) -> float:
        return self.duration_s / max(1, len(self.uavs))


@dataclass(slots=True)
class PlannedUav:
    """A UAV's part in the known plan: its tasks in order, the legs to each, the leg home.

    legs[i] leads to sequence[i]; task_burn_kg_h[i] is the burn while doing it.
    """

    index: int
    kind: UavType
    sequence: list[int]
    legs: list[Leg]
    home: Leg | None
    task_burn_kg_h: list[float]
    task_distance_nm: list[float]


@dataclass(frozen=True, slots=True)
class Schedule:
    """Estimated start and end (s) per task; per-UAV flight time (s), fuel (kg) and distance (NM)."""

    start_s: np.ndarray
    end_s: np.ndarray
    flight_time_s: dict[int, float]
    fuel_kg: dict[int, float]
    distance_nm: dict[int, float]
    converged: bool


def schedule(tasks: list[PlannedTask], uavs: list[PlannedUav],
             dependencies: list[tuple[int, Relation, int]]) -> Schedule:
    """Earliest start times by propagating the difference constraints to a fixed point."""
    n = len(tasks)
    start = np.zeros(n)
    for task in tasks:
        if task.window_s is not None:
            start[task.index] = task.window_s[0]
    dur = np.array([t.share_s for t in tasks])
    converged = False
    for _ in range(n + 2):
        before = start.copy()
        for uav in uavs:
            end_before = 0.0
            for t, leg in zip(uav.sequence, uav.legs):
                start[t] = max(start[t], end_before + leg.time_s)
                end_before = start[t] + dur[t]
        for a, relation, b in dependencies:
            ea, eb = start[a] + dur[a], start[b] + dur[b]
            if relation is Relation.BEFORE:
                start[b] = max(start[b], ea)
            elif relation is Relation.MEETS:
                start[b] = max(start[b], ea)
                start[a] = max(start[a], start[b] - dur[a])
            elif relation is Relation.STARTS:
                start[a] = start[b] = max(start[a], start[b])
            elif relation is Relation.EQUALS:
                start[a] = start[b] = max(start[a], start[b])
            elif relation is Relation.FINISHES:
                start[a] = max(start[a], eb - dur[a])
                start[b] = max(start[b], start[a] + dur[a] - dur[b])
            elif relation is Relation.DURING:
                start[a] = max(start[a], start[b])
                start[b] = max(start[b], start[a] + dur[a] - dur[b])
            elif relation is Relation.OVERLAPS:
                start[b] = max(start[b], start[a] + _STRICT_GAP_S, start[a] + dur[a] - dur[b] + _STRICT_GAP_S)
                start[a] = max(start[a], start[b] - dur[a] + _STRICT_GAP_S)
        if np.array_equal(before, start):
            converged = True
            break
    end = start + dur
    flight: dict[int, float] = {}
    fuel: dict[int, float] = {}
    distance: dict[int, float] = {}
    for uav in uavs:
        if not uav.sequence or uav.home is None:
            continue
        first = uav.sequence[0]
        take_off = start[first] - uav.legs[0].time_s
        burn = 0.0
        dist = 0.0
        previous_end: float | None = None
        for i, (t, leg) in enumerate(zip(uav.sequence, uav.legs)):
            burn += leg.fuel_kg + uav.task_burn_kg_h[i] * dur[t] / 3600.0
            dist += leg.distance_nm + uav.task_distance_nm[i]
            if previous_end is not None:
                wait = max(0.0, start[t] - leg.time_s - previous_end)
                burn += uav.kind.min_consumption.fuel_kg_h * wait / 3600.0
            previous_end = end[t]
        assert previous_end is not None
        landing = previous_end + uav.home.time_s
        burn += uav.home.fuel_kg
        dist += uav.home.distance_nm
        flight[uav.index] = landing - take_off
        fuel[uav.index] = burn
        distance[uav.index] = dist
    return Schedule(start, end, flight, fuel, distance, converged)
