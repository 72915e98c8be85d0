"""A plan as autopilot missions: per used UAV the typed list of MAVLink mission items that both
the QGroundControl `.plan` and the `QGC WPL 110` writers turn into text, so that the two never
disagree (docs/EXPORTS.md).

Built from the flight the fitness scores (`common.fitness.trajectory`, MODEL.md "How a plan
flies"): take-off at the base, every vertex of every leg (top of climb, route corners, top of
descent) as a waypoint at the altitude the model flies there, each task's own items (a loiter
for its duration at a Point, its line at a LineString, a lawnmower survey at a Polygon), a
loiter for every airborne wait, a speed change wherever the model changes speed, and a landing
at the base. Altitudes are metres above mean sea level (MAV_FRAME_GLOBAL): the model's altitudes
are feet AMSL, and an absolute frame keeps the vertical separation the plan was checked with
between UAVs whose bases lie at different heights.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from enum import Enum, IntEnum

import numpy as np

from common.fitness.evaluator import Fitness
from common.fitness.trajectory import Segment, UavTrajectory, plan_trajectories
from common.geometry.obstacles import ObstacleIndex
from common.mission.encoding import Genomes
from common.mission.model import Uav
from common.reports.survey import SurveyPattern, plan_survey

__all__ = [
    "METRES_PER_FOOT",
    "METRES_PER_NM",
    "TAKEOFF_HEIGHT_FT",
    "TAKEOFF_PITCH_DEG",
    "MavCmd",
    "MavFrame",
    "SpeedType",
    "ItemRole",
    "MissionItem",
    "UavMission",
    "plan_missions",
    "file_names",
]

METRES_PER_FOOT = 0.3048  # exact, by the 1959 international agreement
METRES_PER_NM = 1852.0  # exact
# The take-off item's target: the autopilot climbs out straight ahead to this height above
# the base and then turns towards the first waypoint, climbing on along the leg as the model
# does. Low, so that the climb-out stays near the base (and clear of no-fly zones, which are
# never within the NFZ margin of a base).
TAKEOFF_HEIGHT_FT = 500.0
# NAV_TAKEOFF param1 for fixed wings: the minimum pitch of the climb-out (QGroundControl's default).
TAKEOFF_PITCH_DEG = 15.0
# A speed change closer than this to the current speed is not worth an item.
_SPEED_TOLERANCE_M_S = 0.01
# Altitude steps below this count as level flight (the leg tables interpolate in floats).
_LEVEL_FT = 1e-6
# A remaining loiter shorter than this is dropped (the autopilot's own turn takes longer).
_MIN_LOITER_S = 1.0


class MavCmd(IntEnum):
    """MAVLink MAV_CMD values used by the exports (common.xml)."""

    NAV_WAYPOINT = 16
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    DO_CHANGE_SPEED = 178


class MavFrame(IntEnum):
    """MAVLink MAV_FRAME values: GLOBAL is lat/lon WGS84 with altitude in metres AMSL; MISSION
    marks an item without a position (a DO_ command); GLOBAL_RELATIVE_ALT (altitude above home)
    is not used by the exports but named for the docs and tests."""

    GLOBAL = 0
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3


class SpeedType(IntEnum):
    """DO_CHANGE_SPEED param1 (SPEED_TYPE). The model's speeds are over still air, so airspeed
    and ground speed coincide; airspeed is what a fixed wing's autopilot holds."""

    AIRSPEED = 0
    GROUNDSPEED = 1


class ItemRole(str, Enum):
    """Why an item is in the mission: take-off, a vertex of a leg, a vertex of a task's own
    path (its entry, a LineString's vertices, a survey's lane ends), a loiter performing a task,
    a loiter waiting for the next task, a speed change, the landing."""

    TAKEOFF = "takeoff"
    LEG = "leg"
    TASK_PATH = "task_path"
    TASK_LOITER = "task_loiter"
    WAIT = "wait"
    SPEED = "speed"
    LAND = "land"


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One MAVLink mission item (MISSION_ITEM fields) with what it is for.

    params: param1..param4 (meaning per command; NaN where MAVLink says "NaN: use the current
    value", written `null` in a .plan and `nan` in a WPL file); latitude_deg, longitude_deg
    (WGS84) and altitude_m (metres AMSL in MAV_FRAME_GLOBAL; 0 for an item in MAV_FRAME_MISSION).
    role and task: why the item is there and the task it serves (for a leg: the task flown to,
    None on the way home). start_s, end_s: when the model reaches the item and leaves it, in
    seconds since mission start (they differ for loiters only).
    """

    command: MavCmd
    frame: MavFrame
    params: tuple[float, float, float, float]
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    role: ItemRole
    task: str | None
    start_s: float
    end_s: float

    @property
    def positional(self) -> bool:
        """True when the item has a position the UAV flies to (every frame but MISSION)."""
        return self.frame != MavFrame.MISSION


@dataclass(frozen=True, slots=True)
class UavMission:
    """One used UAV's autopilot mission.

    home: (latitude deg, longitude deg, altitude m AMSL) of its base, the altitude being the
    mission's terrain there (0 without terrain). items: the mission items in flight order
    (item k is mission sequence number k + 1; sequence 0 is home in a WPL file). track: (m, 4)
    [s since mission start, longitude deg, latitude deg, altitude m AMSL], the path these items
    fly with the model's times, from the base on the ground at take-off to the base at landing.
    cruise_speed_m_s: its min_consumption speed, the speed of its tasks.
    """

    uav: str
    gcs: str
    takeoff_s: float
    landing_s: float
    home: tuple[float, float, float]
    cruise_speed_m_s: float
    items: tuple[MissionItem, ...]
    track: np.ndarray


def _m_s(speed_kn: float) -> float:
    return speed_kn * METRES_PER_NM / 3600.0


class _Builder:
    """Appends the items of one UAV's flight, tracking the speed last commanded."""

    def __init__(self, fitness: Fitness, uav: Uav) -> None:
        self._to_lonlat = fitness.geometry.projection.to_lonlat
        self.uav = uav
        self.items: list[MissionItem] = []
        self.track: list[tuple[float, float, float, float]] = []
        self._speed_m_s: float | None = None

    def lonlat(self, xy: np.ndarray) -> tuple[float, float]:
        lon, lat = self._to_lonlat(np.asarray(xy, dtype=float))
        return float(lon), float(lat)

    def speed(self, speed_kn: float, task: str | None, time_s: float) -> None:
        speed = _m_s(speed_kn)
        if self._speed_m_s is not None and abs(speed - self._speed_m_s) < _SPEED_TOLERANCE_M_S:
            return
        self._speed_m_s = speed
        # param3 -1: leave the throttle alone; param4 0 (reserved in MAVLink).
        self.items.append(MissionItem(MavCmd.DO_CHANGE_SPEED, MavFrame.MISSION,
                                      (float(SpeedType.AIRSPEED), speed, -1.0, 0.0),
                                      0.0, 0.0, 0.0, ItemRole.SPEED, task, time_s, time_s))

    def place(self, command: MavCmd, params: tuple[float, float, float, float], xy: np.ndarray,
              altitude_ft: float, role: ItemRole, task: str | None, start_s: float,
              end_s: float | None = None) -> None:
        lon, lat = self.lonlat(xy)
        end = start_s if end_s is None else end_s
        altitude_m = altitude_ft * METRES_PER_FOOT
        self.items.append(MissionItem(command, MavFrame.GLOBAL, params, lat, lon, altitude_m,
                                      role, task, start_s, end))
        self.track.append((start_s, lon, lat, altitude_m))
        if end > start_s:
            self.track.append((end, lon, lat, altitude_m))

    def waypoint(self, point: np.ndarray, role: ItemRole, task: str | None) -> None:
        """A NAV_WAYPOINT at point [t s, x NM, y NM, z ft]: no hold (param1 0), the autopilot's
        acceptance radius (param2 0), pass through its centre (param3 0), yaw unchanged (NaN)."""
        self.place(MavCmd.NAV_WAYPOINT, (0.0, 0.0, 0.0, math.nan), point[1:3], float(point[3]),
                   role, task, float(point[0]))

    def loiter(self, point: np.ndarray, duration_s: float, role: ItemRole, task: str | None) -> None:
        """A NAV_LOITER_TIME of `duration_s` at point [t s, x NM, y NM, z ft]: no heading
        required before leaving (param2 0), the autopilot's loiter radius (param3 0), leave
        from the centre line (param4 0)."""
        self.place(MavCmd.NAV_LOITER_TIME, (float(duration_s), 0.0, 0.0, 0.0), point[1:3],
                   float(point[3]), role, task, float(point[0]), float(point[0]) + float(duration_s))

    def leg_speed(self, a: np.ndarray, b: np.ndarray, profile: str | None, task: str | None) -> None:
        """The speed the model flies from vertex a to vertex b: climb or descent speed while the
        altitude changes, else the leg's cruise profile."""
        profiles = self.uav.profiles
        dz = float(b[3] - a[3])
        if dz > _LEVEL_FT:
            speed_kn = profiles.climb.speed_kn
        elif dz < -_LEVEL_FT:
            speed_kn = profiles.descent.speed_kn
        else:
            speed_kn = profiles.cruise(1 if profile == "max" else 0).speed_kn
        self.speed(speed_kn, task, float(a[0]))


def _distinct(points: np.ndarray) -> np.ndarray:
    """The rows of `points` (k, 4) without those repeating the previous position (x, y, z)."""
    if len(points) < 2:
        return points
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(points[:, 1:], axis=0)) > 1e-9, axis=1)
    return points[keep]


class _Surveys:
    """The survey pattern of each Polygon task, planned once for all the UAVs that share it."""

    def __init__(self, fitness: Fitness, flights: list[UavTrajectory]) -> None:
        self._fitness = fitness
        self._obstacles = ObstacleIndex.of(fitness.geometry.grown_nfz)
        self._sharing: dict[str, list[str]] = {}
        for flight in flights:
            for segment in flight.segments:
                if segment.kind == "task" and segment.task is not None:
                    self._sharing.setdefault(segment.task, []).append(flight.uav)
        self._patterns: dict[str, SurveyPattern | None] = {}

    def path(self, task_id: str, uav_id: str, task_time_s: float) -> np.ndarray | None:
        """The (m, 2) NM path `uav_id` flies over `task_id`, or None (loiter at the entry)."""
        if task_id not in self._patterns:
            mission = self._fitness.mission
            uavs = {u.id: u for u in mission.uavs}
            t = mission.task_index(task_id)
            zone_xy = self._fitness.geometry.projection.to_local(np.array(mission.tasks[t].zone.coordinates))
            budgets = [uavs[u].profiles.min_consumption.speed_kn * task_time_s / 3600.0
                       for u in self._sharing[task_id]]
            self._patterns[task_id] = plan_survey(zone_xy, self._fitness.geometry.entry_xy[t],
                                                  self._obstacles, budgets)
        pattern = self._patterns[task_id]
        if pattern is None:
            return None
        return pattern.paths[self._sharing[task_id].index(uav_id)]


def _task_items(builder: _Builder, fitness: Fitness, segment: Segment, surveys: _Surveys) -> None:
    """The items of performing one task: a waypoint at its entry, the change to the task's
    speed (min_consumption: a DO_ item acts when the item before it is reached, so it must come
    after the entry, not before), then a loiter for its duration at a Point; the rest of its
    vertices at a LineString; at a Polygon the survey and a loiter for the time left, or a
    loiter for the whole duration when no survey fits."""
    task_id = segment.task
    assert task_id is not None
    zone_type = fitness.mission.tasks[fitness.mission.task_index(task_id)].zone.type
    points = _distinct(segment.points)
    entry, start_s, end_s = points[0], float(segment.points[0, 0]), float(segment.points[-1, 0])
    builder.waypoint(entry, ItemRole.TASK_PATH, task_id)
    builder.speed(builder.uav.profiles.min_consumption.speed_kn, task_id, start_s)
    if zone_type == "LineString":
        for point in points[1:]:
            builder.waypoint(point, ItemRole.TASK_PATH, task_id)
        return
    path = surveys.path(task_id, builder.uav.id, end_s - start_s) if zone_type == "Polygon" else None
    if path is None:
        builder.loiter(np.array([start_s, *entry[1:]]), end_s - start_s, ItemRole.TASK_LOITER, task_id)
        return
    speed_kn = builder.uav.profiles.min_consumption.speed_kn
    flown_nm = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    times = start_s + flown_nm / speed_kn * 3600.0
    z = float(entry[3])
    for (x, y), time_s in zip(path[1:-1], times[1:-1]):
        builder.waypoint(np.array([time_s, x, y, z]), ItemRole.TASK_PATH, task_id)
    back = np.array([times[-1], *path[-1], z])
    left_s = end_s - float(times[-1])
    if left_s >= _MIN_LOITER_S:
        builder.loiter(back, left_s, ItemRole.TASK_LOITER, task_id)
    else:
        builder.waypoint(back, ItemRole.TASK_PATH, task_id)


def _uav_mission(fitness: Fitness, flight: UavTrajectory, surveys: _Surveys) -> UavMission:
    uav = next(u for u in fitness.mission.uavs if u.id == flight.uav)
    builder = _Builder(fitness, uav)
    base = flight.segments[0].points[0]
    home_lon, home_lat = builder.lonlat(base[1:3])
    home_m = float(base[3]) * METRES_PER_FOOT
    first_leg = _distinct(flight.segments[0].points)
    # Climb out to TAKEOFF_HEIGHT_FT, or less when the first leg tops out lower.
    top_ft = float(first_leg[:, 3].max())
    takeoff_ft = float(base[3]) + TAKEOFF_HEIGHT_FT
    if top_ft > base[3]:
        takeoff_ft = min(takeoff_ft, top_ft)
    builder.items.append(MissionItem(MavCmd.NAV_TAKEOFF, MavFrame.GLOBAL, (TAKEOFF_PITCH_DEG, 0.0, 0.0, math.nan),
                                     home_lat, home_lon, takeoff_ft * METRES_PER_FOOT, ItemRole.TAKEOFF, None,
                                     flight.takeoff_s, flight.takeoff_s))
    builder.track.append((flight.takeoff_s, home_lon, home_lat, home_m))
    for segment in flight.segments:
        if segment.kind == "leg":
            points = _distinct(segment.points)
            home_bound = segment.task is None
            for j in range(1, len(points)):
                builder.leg_speed(points[j - 1], points[j], segment.profile, segment.task)
                if j < len(points) - 1:  # the leg's end is the task's entry or the landing
                    builder.waypoint(points[j], ItemRole.LEG, segment.task)
            if home_bound:
                end = points[-1]
                # param1 0: no abort altitude; param2 0: no precision landing; yaw unchanged.
                builder.place(MavCmd.NAV_LAND, (0.0, 0.0, 0.0, math.nan), end[1:3], float(end[3]),
                              ItemRole.LAND, None, float(end[0]))
        elif segment.kind == "task":
            _task_items(builder, fitness, segment, surveys)
        elif segment.kind == "wait":
            point = segment.points[0]
            builder.loiter(point, float(segment.points[-1, 0] - point[0]), ItemRole.WAIT, segment.task)
    return UavMission(
        uav=flight.uav, gcs=flight.gcs, takeoff_s=flight.takeoff_s, landing_s=flight.landing_s,
        home=(home_lat, home_lon, home_m), cruise_speed_m_s=_m_s(uav.profiles.min_consumption.speed_kn),
        items=tuple(builder.items), track=np.asarray(builder.track, dtype=float).reshape(-1, 4),
    )


def plan_missions(fitness: Fitness, genomes: Genomes, i: int = 0) -> list[UavMission]:
    """Plan i of `genomes` as one autopilot mission per used UAV, in mission order."""
    flights = plan_trajectories(fitness, genomes, i)
    surveys = _Surveys(fitness, flights)
    return [_uav_mission(fitness, flight, surveys) for flight in flights]


def file_names(missions: list[UavMission], suffix: str) -> list[str]:
    """One file name per mission, `<uav id><suffix>`: characters other than letters, digits,
    `.`, `-` and `_` become `_` (an id is free text), and a name already taken gets `-2`,
    `-3`... so that no UAV's file overwrites another's."""
    names: list[str] = []
    for flight in missions:
        stem = re.sub(r"[^A-Za-z0-9._-]", "_", flight.uav).lstrip(".") or "uav"
        name, n = f"{stem}{suffix}", 1
        while name in names:
            n += 1
            name = f"{stem}-{n}{suffix}"
        names.append(name)
    return names
