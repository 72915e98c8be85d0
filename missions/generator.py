"""The mission generator behind the 16 datasets of the paper's Table 1 (section 4).

`generate_dataset(dataset_id, seed)` designs a mission in central Spain around a feasible plan
(assignment first; no-fly zones across its legs; dependencies, windows and ground stations set so
that this plan keeps to them with some slack), proves the plan valid with the real fitness and
returns both as `wrnsga-mission/1` and `wrnsga-plan/1` documents. Design attempts are drawn
from (dataset id, seed, attempt) in turn until one verifies, so the output is a pure function of
(dataset id, seed): same inputs, byte-identical files.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

from common.errors import WrnsgaError
from common.mission import MISSION_FORMAT, Relation
from common.projection import LocalProjection, geodesic_nm

from .catalog import (
    AIRFIELDS,
    GCS_SITES,
    REGION_BOUNDS,
    REGION_NAME,
    RESTRICTED_AREAS,
    UAV_TYPES,
    Site,
    elevation_at_ft,
    region_elevation_ft,
)
from .documents import (
    DesignTask,
    DesignUav,
    Json,
    closed_ring,
    lonlat_list,
    task_document,
    to_json,
    uav_document,
)
from .flight import Leg, PlannedTask, PlannedUav, RouteFinder, Schedule, leg_of, schedule

__all__ = [
    "DEFAULT_SEED",
    "TableRow",
    "TABLE_1",
    "GenerationError",
    "GeneratedDataset",
    "design_attempt",
    "generate_dataset",
    "to_json",
    "dataset_paths",
    "write_dataset",
]

log = logging.getLogger(__name__)

DEFAULT_SEED = 2024
MAX_ATTEMPTS = 400
NFZ_MARGIN_NM = 0.5
PLAN_FORMAT = "wrnsga-plan/1"



@dataclass(frozen=True, slots=True)
class TableRow:
    """One row of the paper's Table 1."""

    tasks: int
    multi_uav: int
    uavs: int
    gcs: int
    nfz: int
    time_dependencies: int


TABLE_1: dict[int, TableRow] = {
    1: TableRow(5, 0, 3, 1, 0, 0),
    2: TableRow(6, 1, 3, 1, 1, 0),
    3: TableRow(6, 1, 4, 2, 2, 1),
    4: TableRow(7, 1, 5, 2, 1, 2),
    5: TableRow(8, 2, 5, 2, 3, 1),
    6: TableRow(9, 2, 5, 2, 0, 2),
    7: TableRow(9, 2, 6, 2, 2, 2),
    8: TableRow(10, 2, 6, 2, 3, 3),
    9: TableRow(11, 3, 6, 2, 3, 2),
    10: TableRow(12, 3, 7, 3, 0, 2),
    11: TableRow(12, 3, 8, 3, 2, 3),
    12: TableRow(13, 4, 7, 3, 4, 4),
    13: TableRow(14, 4, 8, 3, 0, 3),
    14: TableRow(15, 4, 9, 3, 5, 4),
    15: TableRow(16, 4, 9, 3, 4, 4),
    16: TableRow(16, 5, 10, 3, 5, 5),
}


class GenerationError(WrnsgaError):
    """No design attempt for a dataset verified within the attempt budget."""


@dataclass(frozen=True, slots=True)
class GeneratedDataset:
    """A generated mission and its known valid plan, as JSON documents.

    objectives: the plan's seven objectives by name (`common.fitness.OBJECTIVES`).
    """

    dataset_id: int
    seed: int
    attempt: int
    mission: Json
    plan: Json
    objectives: dict[str, float]


# ----------------------------------------------------------------------------- task kinds

# kind -> (zone type, sensor options, duration range s for one UAV)
_SINGLE_KINDS: tuple[tuple[str, str, tuple[tuple[str, ...], ...], tuple[float, float]], ...] = (
    ("photograph", "Point", (("EOIR",), ("EOIR", "SAR")), (300.0, 900.0)),
    ("tracking", "LineString", (("EOIR", "ISAR"), ("ISAR",), ("EOIR",)), (1800.0, 4200.0)),
    ("surveillance", "Polygon", (("SAR", "MPR"), ("EOIR", "SAR"), ("MPR",)), (2400.0, 5400.0)),
    ("patrol", "LineString", (("MPR", "SAR"), ("EOIR", "MPR")), (1800.0, 4200.0)),
)
_MULTI_KINDS: tuple[tuple[str, str, tuple[tuple[str, ...], ...], tuple[float, float]], ...] = (
    ("mapping", "Polygon", (("SAR",), ("EOIR", "SAR")), (4800.0, 9000.0)),
    ("surveillance", "Polygon", (("SAR", "MPR"), ("EOIR", "MPR")), (3600.0, 7200.0)),
)
_TYPE_PATTERN = ("MALE", "URAV", "UCAV", "HALE", "MALE", "URAV", "UCAV", "MALE", "URAV", "HALE")
_RELATIONS_EASY = (Relation.BEFORE, Relation.MEETS)
_RELATIONS_MID = (Relation.BEFORE, Relation.MEETS, Relation.STARTS, Relation.DURING)
_RELATIONS_ALL = tuple(Relation)


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name.lower().replace("ñ", "n")).strip("-")


def _irregular_ring(rng: np.random.Generator, centre_xy: np.ndarray, radius_nm: float, n: int) -> np.ndarray:
    """A star-shaped, non-self-crossing closed ring (n + 1, 2) NM around `centre_xy`."""
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(-0.25, 0.25, n) * (2 * np.pi / n)
    radii = radius_nm * rng.uniform(0.7, 1.15, n)
    ring = centre_xy + np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
    return np.vstack([ring, ring[:1]])


class _Designer:
    """One design attempt: the random choices, the estimated flight and the documents."""

    def __init__(self, dataset_id: int, seed: int, attempt: int) -> None:
        self.dataset_id = dataset_id
        self.row = TABLE_1[dataset_id]
        self.rng = np.random.default_rng([dataset_id, seed, attempt])
        level = (dataset_id - 1) / 15.0  # 0 for dataset 1, 1 for dataset 16
        self.level = level
        jitter = self.rng.normal(0.0, 0.04, 2)
        self.centre = np.array([-4.05 + jitter[0], 40.62 + jitter[1]])
        self.radius_nm = 38.0 + 5.5 * (dataset_id - 1)
        self.projection = LocalProjection(float(self.centre[0]), float(self.centre[1]))

    # -- helpers
    def xy(self, lonlat: np.ndarray) -> np.ndarray:
        return self.projection.to_local(np.asarray(lonlat, dtype=float))

    def lonlat(self, xy: np.ndarray) -> np.ndarray:
        return self.projection.to_lonlat(np.asarray(xy, dtype=float))

    def _near(self, sites: tuple[Site, ...], radius_nm: float) -> list[Site]:
        dist = [float(geodesic_nm(np.array(s.lonlat), self.centre)) for s in sites]
        order = np.argsort(dist, kind="stable")
        return [sites[i] for i in order if dist[i] <= radius_nm]

    # -- vehicles, stations, tasks
    def uavs(self) -> list[DesignUav]:
        n = self.row.uavs
        types = list(_TYPE_PATTERN[:n])
        self.rng.shuffle(types)
        candidates = self._near(AIRFIELDS, self.radius_nm + 10.0)
        if len(candidates) < n:
            candidates = self._near(AIRFIELDS, 1e9)[: max(n, len(candidates))]
        picks = self.rng.choice(len(candidates), size=n, replace=False)
        result = []
        for i, (kind_name, pick) in enumerate(zip(types, picks)):
            kind = UAV_TYPES[kind_name]
            sensors = [kind.sensors[0].type] + [s.type for s in kind.sensors[1:] if self.rng.random() < 0.5]
            result.append(DesignUav(f"u{i + 1:02d}", kind, candidates[int(pick)], tuple(sensors)))
        return result

    def gcs_sites(self) -> list[Site]:
        candidates = self._near(GCS_SITES, self.radius_nm + 20.0)
        if len(candidates) < self.row.gcs:
            candidates = self._near(GCS_SITES, 1e9)[: self.row.gcs]
        picks = self.rng.choice(len(candidates), size=self.row.gcs, replace=False)
        return [candidates[int(p)] for p in sorted(picks)]

    def tasks(self, avoid_xy: np.ndarray) -> list[DesignTask] | None:
        row = self.row
        tasks: list[DesignTask] = []
        taken = [p for p in avoid_xy]
        west, south, east, north = REGION_BOUNDS
        for i in range(row.tasks):
            multi = i < row.multi_uav
            kinds = _MULTI_KINDS if multi else _SINGLE_KINDS
            kind, zone_type, options, (d_lo, d_hi) = kinds[int(self.rng.integers(len(kinds)))]
            sensors = options[int(self.rng.integers(len(options)))]
            duration = float(round(self.rng.uniform(d_lo, d_hi) / 60.0) * 60.0)
            for _ in range(200):
                r = self.radius_nm * math.sqrt(self.rng.uniform(0.04, 1.0))
                angle = self.rng.uniform(0, 2 * np.pi)
                centre = np.array([r * math.cos(angle), r * math.sin(angle)])
                if zone_type == "Point":
                    coords = centre[None, :]
                elif zone_type == "LineString":
                    length = self.rng.uniform(8.0, 22.0)
                    heading = self.rng.uniform(0, 2 * np.pi)
                    n_pts = int(self.rng.integers(3, 5))
                    steps = np.linspace(-0.5, 0.5, n_pts) * length
                    bend = self.rng.normal(0.0, 1.2, n_pts)
                    direction = np.array([math.cos(heading), math.sin(heading)])
                    normal = np.array([-direction[1], direction[0]])
                    coords = centre + steps[:, None] * direction + bend[:, None] * normal
                else:
                    coords = _irregular_ring(self.rng, centre, self.rng.uniform(2.0, 4.5), int(self.rng.integers(5, 8)))
                lonlat = self.lonlat(coords)
                if not (west + 0.1 < lonlat[:, 0].min() and lonlat[:, 0].max() < east - 0.1
                        and south + 0.1 < lonlat[:, 1].min() and lonlat[:, 1].max() < north - 0.1):
                    continue
                geometry = shapely.Point(coords[0]) if zone_type == "Point" else (
                    shapely.LineString(coords) if zone_type == "LineString" else shapely.Polygon(coords))
                if taken and min(geometry.distance(shapely.Point(p)) for p in taken) < 5.0:
                    continue
                if any(geometry.distance(t_geom) < 5.0 for t_geom in self._task_geoms(tasks)):
                    continue
                break
            else:
                return None
            task = DesignTask(f"t{i + 1:02d}", kind, zone_type, lonlat, tuple(sensors), duration, multi)
            if kind == "mapping" and sensors == ("SAR",) and self.rng.random() < 0.5:
                task.altitude_ft = 25000.0  # wide-area SAR mapping from high altitude
            elif kind == "photograph" and self.rng.random() < 0.35:
                ground = float(elevation_at_ft(lonlat[:, 0], lonlat[:, 1]).max())
                task.altitude_ft = float(math.ceil((ground + 3500.0) / 500.0) * 500.0)  # low-level photo
            tasks.append(task)
        return tasks

    def _task_geoms(self, tasks: list[DesignTask]) -> list[shapely.Geometry]:
        out: list[shapely.Geometry] = []
        for t in tasks:
            xy = self.xy(t.coords_lonlat)
            out.append(shapely.Point(xy[0]) if t.zone_type == "Point" else (
                shapely.LineString(xy) if t.zone_type == "LineString" else shapely.Polygon(xy)))
        return out


def _task_altitude(task: DesignTask, uav: DesignUav) -> float:
    return task.altitude_ft if task.altitude_ft is not None else uav.kind.min_consumption.altitude_ft


def _capable(task: DesignTask, uav: DesignUav) -> bool:
    return any(s in uav.sensors for s in task.sensors) and _task_altitude(task, uav) <= uav.kind.max_altitude_ft


def _sensor_choice(task: DesignTask, uav: DesignUav) -> str:
    specs = {s.type: s for s in uav.kind.sensors}
    usable = [s for s in task.sensors if s in uav.sensors]
    return min(usable, key=lambda s: (specs[s].fuel_kg_h, s))


def _relation_holds(relation: Relation, sa: float, ea: float, sb: float, eb: float, tol: float = 1e-6) -> bool:
    if relation is Relation.BEFORE:
        return sb >= ea - tol
    if relation is Relation.MEETS:
        return abs(sb - ea) <= tol
    if relation is Relation.OVERLAPS:
        return sa < sb and sb < ea and ea < eb
    if relation is Relation.STARTS:
        return abs(sa - sb) <= tol
    if relation is Relation.DURING:
        return sb <= sa + tol and ea <= eb + tol
    if relation is Relation.FINISHES:
        return abs(ea - eb) <= tol
    return abs(sa - sb) <= tol and abs(ea - eb) <= tol


@dataclass(slots=True)
class _Design:
    """The documents of one attempt, before the real fitness has checked the plan."""

    mission: Json
    plan: Json


def _place_no_fly_zones(d: _Designer, legs_straight: list[shapely.LineString],
                        protected: list[shapely.Geometry]) -> list[tuple[str, np.ndarray]] | None:
    """Restricted areas of the catalog that lie across a leg of the plan, then temporary reserved
    areas across random legs, all clear of `protected` by the margin + 1.5 NM; (id, ring NM)."""
    nfz_rings: list[tuple[str, np.ndarray]] = []
    catalog = [s for s in RESTRICTED_AREAS if float(geodesic_nm(np.array(s.lonlat), d.centre)) < d.radius_nm + 10]
    d.rng.shuffle(catalog)  # type: ignore[arg-type]

    def fits(ring: np.ndarray) -> bool:
        polygon = shapely.Polygon(ring)
        if not polygon.is_valid:
            return False
        grown = polygon.buffer(NFZ_MARGIN_NM + 1.5)
        if any(grown.intersects(p) for p in protected):
            return False
        return all(not polygon.buffer(1.5).intersects(shapely.Polygon(other)) for _, other in nfz_rings)

    for site in catalog:
        if len(nfz_rings) >= d.row.nfz:
            break
        ring = _irregular_ring(d.rng, d.xy(np.array(site.lonlat)), site.radius_nm, 8)
        polygon = shapely.Polygon(ring)
        if any(polygon.intersects(leg) for leg in legs_straight) and fits(ring):
            nfz_rings.append((f"nfz-{_slug(site.name)}", ring))
    tries = 0
    while len(nfz_rings) < d.row.nfz and tries < 300:
        tries += 1
        if not legs_straight:
            return None
        leg = legs_straight[int(d.rng.integers(len(legs_straight)))]
        centre = np.asarray(leg.interpolate(d.rng.uniform(0.3, 0.7), normalized=True).coords[0])
        centre = centre + d.rng.normal(0.0, 1.0, 2)
        ring = _irregular_ring(d.rng, centre, d.rng.uniform(2.5, 3.5 + 3.0 * d.level), int(d.rng.integers(6, 9)))
        if shapely.Polygon(ring).intersects(leg) and fits(ring):
            nfz_rings.append((f"nfz-tra-{len(nfz_rings) + 1}", ring))
    return nfz_rings if len(nfz_rings) == d.row.nfz else None


def _ground_stations(d: _Designer, uavs: list[DesignUav], sites: list[Site], used: list[int],
                     trajectories: dict[int, list[np.ndarray]]) -> tuple[list[Json], dict[int, int]]:
    """Each used UAV under the station that covers its whole trajectory best; each station's
    types, capacity and range fitted to what it was given. Returns the documents and UAV -> station."""
    n_u = len(uavs)
    required = np.zeros((n_u, len(sites)))
    for u in range(n_u):
        pts = np.array(trajectories[u])
        for g, site in enumerate(sites):
            gxy = d.xy(np.array(site.lonlat))
            required[u, g] = float(np.hypot(*(pts - gxy).T).max())
    cap_limit = math.ceil(len(used) / len(sites)) + 1
    gcs_of: dict[int, int] = {}
    counts = np.zeros(len(sites), dtype=int)
    for u in sorted(used, key=lambda u: (-required[u].min(), u)):
        choices = sorted((required[u, g] + d.rng.uniform(0, 8.0), g) for g in range(len(sites)) if counts[g] < cap_limit)
        g = choices[0][1]
        gcs_of[u] = g
        counts[g] += 1
    stations: list[Json] = []
    type_names = list(UAV_TYPES)
    for g, site in enumerate(sites):
        mine = [u for u in used if gcs_of[u] == g]
        types = {uavs[u].kind.name for u in mine}
        if not mine:
            types = {type_names[int(i)] for i in d.rng.choice(len(type_names), size=2, replace=False)}
            range_nm = float(d.rng.integers(12, 19) * 5)
            capacity = 1 + int(d.rng.integers(0, 2))
        else:
            if d.rng.random() < 0.6 - 0.4 * d.level:
                extra = type_names[int(d.rng.integers(len(type_names)))]
                types.add(extra)
            need = max(required[u, g] for u in mine)
            range_nm = float(math.ceil((need + 12.0 + 10.0 * (1 - d.level)) / 5.0) * 5.0)
            capacity = len(mine) + (1 if d.rng.random() < 0.7 - 0.6 * d.level else 0)
        stations.append({
            "id": f"gcs-{_slug(site.name)}",
            "position": lonlat_list(np.array(site.lonlat)),
            "max_uavs": int(capacity),
            "uav_types": sorted(types),
            "range_nm": range_nm,
            "antenna_ft": float(d.rng.integers(3, 11) * 10),
        })

    return stations, gcs_of


def _vehicle_dependencies(d: _Designer, tasks: list[DesignTask], assigned: list[list[int]]) -> list[Json]:
    """`different` between tasks of disjoint UAVs and `same` between single-UAV tasks of one UAV,
    alternately, from dataset 4 on."""
    n_t = len(tasks)
    n_vehicle = 0 if d.dataset_id < 4 else 1 + (d.dataset_id - 4) // 4
    vehicle: list[Json] = []
    seen_pairs: set[tuple[int, int]] = set()
    for i in range(n_vehicle):
        want_same = i % 2 == 1
        pairs = [(a, b) for a in range(n_t) for b in range(a + 1, n_t) if (a, b) not in seen_pairs]
        d.rng.shuffle(pairs)  # type: ignore[arg-type]
        for a, b in pairs:
            if want_same and len(assigned[a]) == 1 and assigned[a] == assigned[b]:
                relation = "same"
            elif not want_same and not set(assigned[a]) & set(assigned[b]):
                relation = "different"
            else:
                continue
            vehicle.append({"a": tasks[a].id, "b": tasks[b].id, "relation": relation})
            seen_pairs.add((a, b))
            break

    return vehicle


def design_attempt(dataset_id: int, seed: int, attempt: int) -> _Design | None:
    """Draw one design for `dataset_id`; None when this attempt's draws cannot be made to fit."""
    d = _Designer(dataset_id, seed, attempt)
    rng = d.rng
    row = d.row
    uavs = d.uavs()
    sites = d.gcs_sites()
    avoid = np.vstack([d.xy(np.array([u.base.lonlat for u in uavs])), d.xy(np.array([s.lonlat for s in sites]))])
    tasks = d.tasks(avoid)
    if tasks is None:
        return None
    # Every task needs capable UAVs: one, or at least two for a multi-UAV task.
    for task in tasks:
        need = 2 if task.multi else 1
        if sum(_capable(task, u) for u in uavs) < need:
            return None

    # ---- the known assignment: nearest capable UAVs, balancing load and endurance
    n_t, n_u = len(tasks), len(uavs)
    base_xy = d.xy(np.array([u.base.lonlat for u in uavs]))
    entry_xy = np.array([d.xy(t.entry) for t in tasks])
    exit_xy = np.array([d.xy(t.exit) for t in tasks])
    load_h = np.zeros(n_u)
    assigned: list[list[int]] = [[] for _ in range(n_t)]
    order_of_design = [i for i in range(n_t) if tasks[i].multi] + [
        int(i) for i in rng.permutation([i for i in range(n_t) if not tasks[i].multi])]
    for t in order_of_design:
        task = tasks[t]
        k = 1
        if task.multi:
            k = 3 if (sum(_capable(task, u) for u in uavs) >= 3 and rng.random() < 0.3 and dataset_id >= 6) else 2
        scores = []
        for u, uav in enumerate(uavs):
            if not _capable(task, uav):
                continue
            dist = float(np.hypot(*(entry_xy[t] - base_xy[u])))
            speed = uav.kind.min_consumption.speed_kn
            add_h = 2.0 * dist / speed + task.duration_s / k / 3600.0
            if load_h[u] + add_h > 0.5 * uav.kind.max_flight_time_h:
                continue
            scores.append((dist / speed + load_h[u] * 0.8 + rng.uniform(0.0, 0.4), u, add_h))
        if len(scores) < k:
            return None
        scores.sort()
        for _, u, add_h in scores[:k]:
            assigned[t].append(u)
            load_h[u] += add_h
        assigned[t].sort()

    # ---- per-UAV sequences: nearest neighbour from the base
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
    used = [u for u in range(n_u) if sequences[u]]

    # ---- no-fly zones across the plan's legs, clear of every base, station and task point
    legs_straight: list[shapely.LineString] = []
    for u in used:
        points = [base_xy[u]]
        for t in sequences[u]:
            points += [entry_xy[t], exit_xy[t]]
        points.append(base_xy[u])
        for a, b in zip(points[:-1], points[1:]):
            if float(np.hypot(*(b - a))) > 12.0:
                legs_straight.append(shapely.LineString([a, b]))
    protected = [shapely.Point(p) for p in np.vstack([avoid, entry_xy, exit_xy])] + d._task_geoms(tasks)
    nfz_rings = _place_no_fly_zones(d, legs_straight, protected)
    if nfz_rings is None:
        return None
    finder = RouteFinder([shapely.Polygon(r).buffer(NFZ_MARGIN_NM + 0.35, quad_segs=4) for _, r in nfz_rings])

    # ---- profiles and legs
    base_ft = [float(elevation_at_ft(np.array(u.base.lon), np.array(u.base.lat))) for u in uavs]
    path_profile: dict[tuple[int, int], int] = {}
    return_profile: dict[int, int] = {}
    planned_uavs: list[PlannedUav] = []
    trajectories: dict[int, list[np.ndarray]] = {}
    p_max = 0.25
    for u in range(n_u):
        uav = uavs[u]
        legs: list[Leg] = []
        burns: list[float] = []
        dists: list[float] = []
        here, here_ft = base_xy[u], base_ft[u]
        points: list[np.ndarray] = [base_xy[u]]
        specs = {s.type: s for s in uav.kind.sensors}
        try:
            for t in sequences[u]:
                route = finder.route(here, entry_xy[t])
                to_ft = _task_altitude(tasks[t], uav)
                profile = 1 if rng.random() < p_max else 0
                leg = leg_of(uav.kind, route, here_ft, profile, to_ft, d.projection)
                if leg.min_clearance_ft < 700.0 and profile == 1:
                    profile = 0
                    leg = leg_of(uav.kind, route, here_ft, profile, to_ft, d.projection)
                if leg.min_clearance_ft < 400.0:
                    return None
                path_profile[(t, u)] = profile
                legs.append(leg)
                burns.append(uav.kind.min_consumption.fuel_kg_h + specs[_sensor_choice(tasks[t], uav)].fuel_kg_h)
                dists.append(uav.kind.min_consumption.speed_kn * tasks[t].duration_s / len(assigned[t]) / 3600.0)
                points += list(route) + list(d.xy(tasks[t].coords_lonlat))
                here, here_ft = exit_xy[t], to_ft
            home: Leg | None = None
            if sequences[u]:
                route = finder.route(here, base_xy[u])
                profile = 1 if rng.random() < p_max else 0
                home = leg_of(uav.kind, route, here_ft, profile, base_ft[u], d.projection)
                if home.min_clearance_ft < 700.0 and profile == 1:
                    profile = 0
                    home = leg_of(uav.kind, route, here_ft, profile, base_ft[u], d.projection)
                if home.min_clearance_ft < 400.0:
                    return None
                return_profile[u] = profile
                points += list(route)
        except ValueError:
            return None
        trajectories[u] = points
        planned_uavs.append(PlannedUav(u, uav.kind, sequences[u], legs, home, burns, dists))

    planned_tasks = [PlannedTask(t, tasks[t].duration_s, assigned[t]) for t in range(n_t)]

    def fits_limits(sched: Schedule) -> bool:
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

    dependencies: list[tuple[int, Relation, int]] = []
    sched = schedule(planned_tasks, planned_uavs, dependencies)
    if not fits_limits(sched):
        return None

    # ---- time dependencies that the plan keeps
    pool = _RELATIONS_EASY if dataset_id <= 4 else (_RELATIONS_MID if dataset_id <= 8 else _RELATIONS_ALL)
    in_dependency: set[int] = set()
    for i in range(row.time_dependencies):
        relation = pool[int(rng.integers(len(pool)))] if i else pool[(dataset_id + attempt) % len(pool)]
        pairs = [(a, b) for a in range(n_t) for b in range(n_t) if a != b
                 and a not in in_dependency and b not in in_dependency]
        rng.shuffle(pairs)  # type: ignore[arg-type]
        accepted = False
        for a, b in pairs[:60]:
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
            holds = trial.converged and _relation_holds(
                relation, trial.start_s[a], trial.end_s[a], trial.start_s[b], trial.end_s[b])
            if holds and fits_limits(trial):
                dependencies.append((a, relation, b))
                in_dependency.update((a, b))
                sched = trial
                accepted = True
                break
            planned_tasks[a].duration_s, planned_tasks[b].duration_s, tasks[a].duration_s, tasks[b].duration_s = saved
        if not accepted:
            return None

    # ---- windows: some tasks may not start before a given time; latest ends set after calibration
    n_windows = min(n_t, round(n_t * (0.3 + 0.6 * d.level)))
    windowed = sorted(int(t) for t in rng.choice(n_t, size=n_windows, replace=False))
    delayed: dict[int, float] = {}
    n_delay = min(len(windowed), 1 + dataset_id // 4)
    for t in [int(x) for x in rng.permutation(windowed)[:n_delay]]:
        earliest = float(math.ceil((sched.start_s[t] + rng.uniform(600.0, 2400.0)) / 60.0) * 60.0)
        planned_tasks[t].window_s = (earliest, 1e9)
        trial = schedule(planned_tasks, planned_uavs, dependencies)
        if trial.converged and fits_limits(trial) and all(
                _relation_holds(r, trial.start_s[a], trial.end_s[a], trial.start_s[b], trial.end_s[b])
                for a, r, b in dependencies):
            delayed[t] = earliest
            sched = trial
        else:
            planned_tasks[t].window_s = None

    # ---- ground stations: each used UAV under the station that covers it best
    stations, gcs_of = _ground_stations(d, uavs, sites, used, trajectories)

    # ---- vehicle dependencies (from dataset 4 on)
    vehicle = _vehicle_dependencies(d, tasks, assigned)

    # ---- the documents
    points_lonlat = np.vstack([np.array([u.base.lonlat for u in uavs]), np.array([s.lonlat for s in sites])]
                              + [t.coords_lonlat for t in tasks] + [d.lonlat(r) for _, r in nfz_rings])
    west, south = points_lonlat.min(axis=0) - 0.25
    east, north = points_lonlat.max(axis=0) + 0.25
    t_w, t_s, t_e, t_n, grid = region_elevation_ft(float(west), float(south), float(east), float(north))
    mission: Json = {
        "format": MISSION_FORMAT,
        "name": f"dataset-{dataset_id:02d} (Table 1 of the paper): {REGION_NAME}",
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
        earliest = delayed.get(t, max(0.0, math.floor((sched.start_s[t] - slack) / 60.0) * 60.0))
        latest = math.ceil((sched.end_s[t] + slack) / 60.0) * 60.0
        tasks[t].window = (float(earliest), float(latest))
    mission["tasks"] = [task_document(t) for t in tasks]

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
                "sensors": [_sensor_choice(tasks[t], uavs[u]) for u in assigned[t]],
            }
            for t in range(n_t)
        },
        "order": [tasks[t].id for t in order],
        "gcs": plan_gcs,
        "return_profiles": {uavs[u].id: names[return_profile.get(u, 0)] for u in range(n_u)},
    }
    return _Design(mission, plan)


# ----------------------------------------------------------------------------- calibration


def _verify(design: _Design, source: str) -> tuple[Json, dict[str, float]] | None:
    """Fly the designed plan with the real fitness: its canonical plan document and objectives
    when it violates nothing, else None."""
    from common.fitness import OBJECTIVES, Fitness
    from common.loading import mission_from_dict
    from common.planfile import plan_from_dict, plan_to_dict

    mission = mission_from_dict(design.mission, source)
    genomes = plan_from_dict(mission, design.plan, source)
    evaluation = Fitness.of(mission).evaluate(genomes)
    if int(evaluation.total[0]) != 0:
        from common.fitness import FAMILIES

        by_family = {f: int(v) for f, v in zip(FAMILIES, evaluation.violations[0]) if v}
        log.debug("attempt rejected source=%s violations=%s", source, by_family)
        return None
    objectives = {name: float(v) for name, v in zip(OBJECTIVES, evaluation.objectives[0])}
    return plan_to_dict(mission, genomes), objectives


def generate_dataset(dataset_id: int, seed: int = DEFAULT_SEED, max_attempts: int = MAX_ATTEMPTS) -> GeneratedDataset:
    """The mission and known valid plan of Table 1's dataset `dataset_id`, made from `seed`.

    Raises `GenerationError` if no attempt verifies within `max_attempts`.
    """
    if dataset_id not in TABLE_1:
        raise GenerationError(f"dataset id: expected one of 1..16 (the paper's Table 1), got {dataset_id}")
    for attempt in range(max_attempts):
        design = design_attempt(dataset_id, seed, attempt)
        if design is None:
            continue
        result = _verify(design, f"dataset-{dataset_id:02d} (seed {seed}, attempt {attempt})")
        if result is None:
            continue
        plan, objectives = result
        log.info("generated dataset=%d seed=%d attempt=%d", dataset_id, seed, attempt)
        return GeneratedDataset(dataset_id, seed, attempt, design.mission, plan, objectives)
    raise GenerationError(f"dataset {dataset_id}: no valid design within {max_attempts} attempts (seed {seed})")


# ----------------------------------------------------------------------------- files


def dataset_paths(out_dir: Path, dataset_id: int) -> tuple[Path, Path]:
    """`dataset-NN.json` and `dataset-NN.plan.json` in `out_dir`."""
    return out_dir / f"dataset-{dataset_id:02d}.json", out_dir / f"dataset-{dataset_id:02d}.plan.json"


def write_dataset(generated: GeneratedDataset, mission_path: Path, plan_path: Path | None) -> None:
    """Write the mission (and, if `plan_path` is given, its known valid plan with objectives)."""
    mission_path.parent.mkdir(parents=True, exist_ok=True)
    mission_path.write_text(to_json(generated.mission), encoding="utf-8")
    if plan_path is not None:
        plan = dict(generated.plan)
        plan["objectives"] = {k: round(v, 3) for k, v in generated.objectives.items()}
        plan["generated"] = {"dataset": generated.dataset_id, "seed": generated.seed, "attempt": generated.attempt}
        plan_path.parent.mkdir(parents=True, exist_ok=True)
        plan_path.write_text(to_json(plan), encoding="utf-8")
