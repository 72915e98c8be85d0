"""The random design of one attempt: theatre, UAVs, ground-station sites and tasks drawn from the
attempt's generator (`Designer`), and the predicates the design steps ask of a task and a UAV
(altitude, capability, sensor, whether a schedule keeps a time relation)."""
from __future__ import annotations

import math

import numpy as np
import shapely

from common.mission.model import Relation
from common.geometry.projection import LocalProjection, geodesic_nm

from .catalog import AIRFIELDS, GCS_SITES, REGION_BOUNDS, UAV_TYPES, Site, elevation_at_ft
from .documents import DesignTask, DesignUav
from .spec import DesignSpec

__all__ = [
    "Designer",
    "irregular_ring",
    "slug",
    "task_altitude",
    "capable",
    "sensor_choice",
    "relation_holds",
]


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


def slug(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name.lower().replace("ñ", "n")).strip("-")


def irregular_ring(rng: np.random.Generator, centre_xy: np.ndarray, radius_nm: float, n: int) -> np.ndarray:
    """A star-shaped, non-self-crossing closed ring (n + 1, 2) NM around `centre_xy`."""
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(-0.25, 0.25, n) * (2 * np.pi / n)
    radii = radius_nm * rng.uniform(0.7, 1.15, n)
    ring = centre_xy + np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
    return np.vstack([ring, ring[:1]])


class Designer:
    """One design attempt: the random choices, the estimated flight and the documents."""

    def __init__(self, spec: DesignSpec, attempt: int) -> None:
        self.spec = spec
        self.attempt = attempt
        self.row = spec.row
        self.rng = np.random.default_rng([*spec.entropy, attempt])
        self.level = spec.level
        jitter = self.rng.normal(0.0, 0.04, 2)
        self.centre = np.array([-4.05 + jitter[0], 40.62 + jitter[1]])
        self.radius_nm = spec.radius_nm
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
        types = [_TYPE_PATTERN[i % len(_TYPE_PATTERN)] for i in range(n)]
        self.rng.shuffle(types)
        candidates = self._near(AIRFIELDS, self.radius_nm + 10.0)
        if len(candidates) < n:
            candidates = self._near(AIRFIELDS, 1e9)[: max(n, len(candidates))]
        if n <= len(candidates):
            picks = self.rng.choice(len(candidates), size=n, replace=False)
        else:  # more UAVs than airfields (sized missions): every airfield once, then shared
            picks = np.concatenate([self.rng.permutation(len(candidates)),
                                    self.rng.choice(len(candidates), size=n - len(candidates))])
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
                    coords = irregular_ring(self.rng, centre, self.rng.uniform(2.0, 4.5), int(self.rng.integers(5, 8)))
                lonlat = self.lonlat(coords)
                if not (west + 0.1 < lonlat[:, 0].min() and lonlat[:, 0].max() < east - 0.1
                        and south + 0.1 < lonlat[:, 1].min() and lonlat[:, 1].max() < north - 0.1):
                    continue
                geometry = shapely.Point(coords[0]) if zone_type == "Point" else (
                    shapely.LineString(coords) if zone_type == "LineString" else shapely.Polygon(coords))
                if taken and min(geometry.distance(shapely.Point(p)) for p in taken) < 5.0:
                    continue
                if any(geometry.distance(t_geom) < 5.0 for t_geom in self.task_geoms(tasks)):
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

    def task_geoms(self, tasks: list[DesignTask]) -> list[shapely.Geometry]:
        out: list[shapely.Geometry] = []
        for t in tasks:
            xy = self.xy(t.coords_lonlat)
            out.append(shapely.Point(xy[0]) if t.zone_type == "Point" else (
                shapely.LineString(xy) if t.zone_type == "LineString" else shapely.Polygon(xy)))
        return out


def task_altitude(task: DesignTask, uav: DesignUav) -> float:
    return task.altitude_ft if task.altitude_ft is not None else uav.kind.min_consumption.altitude_ft


def capable(task: DesignTask, uav: DesignUav) -> bool:
    return any(s in uav.sensors for s in task.sensors) and task_altitude(task, uav) <= uav.kind.max_altitude_ft


def sensor_choice(task: DesignTask, uav: DesignUav) -> str:
    specs = {s.type: s for s in uav.kind.sensors}
    usable = [s for s in task.sensors if s in uav.sensors]
    return min(usable, key=lambda s: (specs[s].fuel_kg_h, s))


def relation_holds(relation: Relation, sa: float, ea: float, sb: float, eb: float, tol: float = 1e-6) -> bool:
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
