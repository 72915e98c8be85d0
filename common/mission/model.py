"""Immutable, typed mission data (`wrnsga-mission/1`, docs/MODEL.md "The mission file").

Everything here is plain data in the file's own units; the local plane, routes and leg tables
built from it live in `common.geometry.plane`, `common.geometry.routes` and `common.fitness.tables`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

__all__ = [
    "MISSION_FORMAT",
    "LonLat",
    "ClimbProfile",
    "CruiseProfile",
    "Profiles",
    "Sensor",
    "Uav",
    "GroundStation",
    "Zone",
    "Task",
    "NoFlyZone",
    "Relation",
    "TimeDependency",
    "VehicleRelation",
    "VehicleDependency",
    "Terrain",
    "Settings",
    "Mission",
]

MISSION_FORMAT = "wrnsga-mission/1"

LonLat = tuple[float, float]


@dataclass(frozen=True, slots=True)
class ClimbProfile:
    """Climb or descent: ground speed, vertical rate and burn while changing altitude."""

    speed_kn: float
    rate_ft_min: float
    fuel_kg_h: float


@dataclass(frozen=True, slots=True)
class CruiseProfile:
    """A cruise profile (min_consumption or max_speed): speed, altitude and burn."""

    speed_kn: float
    altitude_ft: float
    fuel_kg_h: float


@dataclass(frozen=True, slots=True)
class Profiles:
    climb: ClimbProfile
    descent: ClimbProfile
    min_consumption: CruiseProfile
    max_speed: CruiseProfile

    def cruise(self, profile: int) -> CruiseProfile:
        """Profile gene 0 is `min` (min_consumption), 1 is `max` (max_speed)."""
        return self.max_speed if profile == 1 else self.min_consumption


@dataclass(frozen=True, slots=True)
class Sensor:
    """A sensor on board: its type and the extra burn and cost while it is in use."""

    type: str
    fuel_kg_h: float
    cost_per_h: float


@dataclass(frozen=True, slots=True)
class Uav:
    id: str
    type: str
    base: LonLat
    fuel_kg: float
    cost_per_h: float
    max_flight_time_h: float
    range_nm: float
    max_altitude_ft: float
    sensors: tuple[Sensor, ...]
    profiles: Profiles

    def sensor(self, sensor_type: str) -> Sensor | None:
        return next((s for s in self.sensors if s.type == sensor_type), None)


@dataclass(frozen=True, slots=True)
class GroundStation:
    id: str
    position: LonLat
    max_uavs: int
    uav_types: tuple[str, ...]
    range_nm: float
    antenna_ft: float = 30.0


@dataclass(frozen=True, slots=True)
class Zone:
    """A task zone as GeoJSON: `Point`, `LineString` or `Polygon` (outer ring only)."""

    type: str
    coordinates: tuple[LonLat, ...]

    @property
    def entry(self) -> LonLat:
        """Where a UAV starts the task (docs/MODEL.md: entry and exit)."""
        if self.type == "Polygon":
            return _representative_point(self.coordinates)
        return self.coordinates[0]

    @property
    def exit(self) -> LonLat:
        if self.type == "LineString":
            return self.coordinates[-1]
        return self.entry


def _representative_point(ring: tuple[LonLat, ...]) -> LonLat:
    import shapely  # local: keeps this module importable without paying for shapely

    point = shapely.Polygon(ring).representative_point()
    return (float(point.x), float(point.y))


@dataclass(frozen=True, slots=True)
class Task:
    id: str
    kind: str
    zone: Zone
    sensors: tuple[str, ...]
    duration_s: float
    multi_uav: bool = False
    altitude_ft: float | None = None
    window_s: tuple[float, float] | None = None


@dataclass(frozen=True, slots=True)
class NoFlyZone:
    id: str
    ring: tuple[LonLat, ...]


class Relation(str, Enum):
    """Allen's interval relations that a time dependency may ask for (a RELATION b)."""

    BEFORE = "before"
    MEETS = "meets"
    OVERLAPS = "overlaps"
    STARTS = "starts"
    DURING = "during"
    FINISHES = "finishes"
    EQUALS = "equals"


@dataclass(frozen=True, slots=True)
class TimeDependency:
    a: str
    relation: Relation
    b: str


class VehicleRelation(str, Enum):
    SAME = "same"
    DIFFERENT = "different"


@dataclass(frozen=True, slots=True)
class VehicleDependency:
    a: str
    b: str
    relation: VehicleRelation


@dataclass(frozen=True, slots=True, eq=False)
class Terrain:
    """Elevation grid in feet: row 0 on the north edge, column 0 on the west edge."""

    west: float
    south: float
    east: float
    north: float
    elevation_ft: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        grid = np.array(self.elevation_ft, dtype=float)
        grid.setflags(write=False)
        object.__setattr__(self, "elevation_ft", grid)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Terrain):
            return NotImplemented
        return (self.west, self.south, self.east, self.north) == (other.west, other.south, other.east, other.north) \
            and np.array_equal(self.elevation_ft, other.elevation_ft)

    def __hash__(self) -> int:
        return hash((self.west, self.south, self.east, self.north, self.elevation_ft.tobytes()))


@dataclass(frozen=True, slots=True)
class Settings:
    nfz_margin_nm: float = 0.5
    sample_s: float = 30.0
    min_separation_nm: float = 0.1
    risk_separation_nm: float = 2.0
    risk_ground_clearance_ft: float = 1000.0
    low_fuel_fraction: float = 0.2


@dataclass(frozen=True, slots=True)
class Mission:
    name: str
    uavs: tuple[Uav, ...]
    ground_stations: tuple[GroundStation, ...]
    tasks: tuple[Task, ...]
    no_fly_zones: tuple[NoFlyZone, ...] = ()
    time_dependencies: tuple[TimeDependency, ...] = ()
    vehicle_dependencies: tuple[VehicleDependency, ...] = ()
    terrain: Terrain | None = None
    settings: Settings = Settings()
    source: str | None = field(default=None, compare=False)
    """The file the mission was read from (None when built in memory); not part of its content."""

    @property
    def task_ids(self) -> tuple[str, ...]:
        return tuple(t.id for t in self.tasks)

    @property
    def uav_ids(self) -> tuple[str, ...]:
        return tuple(u.id for u in self.uavs)

    @property
    def gcs_ids(self) -> tuple[str, ...]:
        return tuple(g.id for g in self.ground_stations)

    @property
    def sensor_types(self) -> tuple[str, ...]:
        """Every sensor type named by a UAV or a task, in order of first appearance."""
        seen: dict[str, None] = {}
        for uav in self.uavs:
            for sensor in uav.sensors:
                seen.setdefault(sensor.type, None)
        for task in self.tasks:
            for sensor_type in task.sensors:
                seen.setdefault(sensor_type, None)
        return tuple(seen)

    def task_index(self, task_id: str) -> int:
        return self.task_ids.index(task_id)

    def all_lonlat(self) -> np.ndarray:
        """Every coordinate that defines the mission's extent, (N, 2): bases, GCSs, zones, NFZs."""
        points: list[LonLat] = [u.base for u in self.uavs]
        points += [g.position for g in self.ground_stations]
        for task in self.tasks:
            points += list(task.zone.coordinates)
        for nfz in self.no_fly_zones:
            points += list(nfz.ring)
        return np.array(points, dtype=float)

    def capable(self, uav: Uav, task: Task) -> bool:
        """The paper's xi(u, t): the UAV carries a sensor that can do the task."""
        return any(uav.sensor(s) is not None for s in task.sensors)
