"""Reading and writing `wrnsga-mission/1` files (docs/MODEL.md, "The mission file").

A mission is checked in three passes and every problem of every pass is reported together,
each located by its JSON path (`tasks[3].zone: polygon ring is not closed`):

1. the JSON Schema `common/files/schemas/mission.schema.json` (keys, types, enums, bounds, GeoJSON);
2. semantic checks on the raw document (ids, references, polygons, windows, terrain grid);
3. positional checks on the built mission (bases, GCSs and task entry/exit points outside the
   no-fly zones grown by their margin), run whenever the document is structurally sound.

Nothing is half-loaded: either a whole `Mission` comes back or one `MissionError` listing
every problem is raised. `mission_warnings` lists what is legal but will make plans violate
constraints. `crossing_problems` lists the tasks no plan can fly outside the no-fly zones: the
doors (`wrnsga validate`, `mission build`, `wrnsga.load_mission`) refuse them, `solve` warns.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import shapely

from common.errors import MissionError, Problem
from common.files.json_checks import json_path, json_type, non_finite_problems, read_json, schema_problems
from common.geometry.plane import MissionGeometry
from common.mission.model import (
    MISSION_FORMAT,
    ClimbProfile,
    CruiseProfile,
    GroundStation,
    LonLat,
    Mission,
    NoFlyZone,
    Profiles,
    Relation,
    Sensor,
    Settings,
    Task,
    Terrain,
    TimeDependency,
    Uav,
    VehicleDependency,
    VehicleRelation,
    Zone,
)

# json_path, read_json, schema_problems and non_finite_problems live in json_checks; named here
# too for the readers that still import them from this module.
__all__ = [
    "DEFAULT_ANTENNA_FT",
    "json_path",
    "read_json",
    "schema_problems",
    "non_finite_problems",
    "load_mission",
    "mission_from_dict",
    "mission_to_dict",
    "mission_warnings",
    "crossing_problems",
    "refuse_crossings",
    "settings_to_dict",
]

DEFAULT_ANTENNA_FT = 30.0

_ID_KINDS = ("uavs", "ground_stations", "tasks", "no_fly_zones")


# ----------------------------------------------------------------------------- semantic checks


def _objects(data: Mapping[str, object], key: str) -> list[tuple[int, Mapping[str, object]]]:
    items = data.get(key)
    if not isinstance(items, list):
        return []
    return [(i, item) for i, item in enumerate(items) if isinstance(item, dict)]


def _is_position(value: object) -> bool:
    return (
        isinstance(value, list)
        and len(value) == 2
        and all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in value)
    )


def _number(value: object) -> float | None:
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return None


def _id_problems(data: Mapping[str, object]) -> tuple[list[Problem], set[str]]:
    """Duplicate ids within each list; returns the set of task ids too."""
    problems: list[Problem] = []
    task_ids: set[str] = set()
    for kind in _ID_KINDS:
        first: dict[str, int] = {}
        for i, item in _objects(data, kind):
            ident = item.get("id")
            if not isinstance(ident, str):
                continue
            if ident in first:
                problems.append(Problem(json_path([kind, i, "id"]), f"duplicate id '{ident}' (also {kind}[{first[ident]}])"))
            else:
                first[ident] = i
        if kind == "tasks":
            task_ids = set(first)
    for i, uav in _objects(data, "uavs"):
        sensors = uav.get("sensors")
        seen: set[str] = set()
        for j, sensor in enumerate(sensors if isinstance(sensors, list) else []):
            stype = sensor.get("type") if isinstance(sensor, dict) else None
            if isinstance(stype, str):
                if stype in seen:
                    problems.append(Problem(json_path(["uavs", i, "sensors", j, "type"]), f"duplicate sensor type '{stype}' on this UAV"))
                seen.add(stype)
    return problems, task_ids


def _dependency_problems(data: Mapping[str, object], task_ids: set[str]) -> list[Problem]:
    problems: list[Problem] = []
    for kind in ("time_dependencies", "vehicle_dependencies"):
        for i, dep in _objects(data, kind):
            a, b = dep.get("a"), dep.get("b")
            for key, ref in (("a", a), ("b", b)):
                if isinstance(ref, str) and ref and ref not in task_ids:
                    problems.append(Problem(json_path([kind, i, key]), f"unknown task '{ref}'"))
            if isinstance(a, str) and a and a == b:
                problems.append(Problem(json_path([kind, i]), f"task '{a}' cannot depend on itself"))
    return problems


def _polygon_problems(polygon: object, where: list[str | int]) -> list[Problem]:
    """Checks of a GeoJSON Polygon the schema cannot make: holes, closure, validity."""
    if not isinstance(polygon, dict) or not isinstance(polygon.get("coordinates"), list):
        return []
    rings = polygon["coordinates"]
    here = json_path(where)
    problems: list[Problem] = []
    if len(rings) > 1:
        problems.append(Problem(here, f"polygon has {len(rings)} rings; only an outer ring is supported (no holes)"))
    if not rings or not isinstance(rings[0], list):
        return problems
    ring = rings[0]
    if len(ring) < 4 or not all(_is_position(p) for p in ring):
        return problems  # the schema has reported it
    if ring[0] != ring[-1]:
        problems.append(Problem(here, f"polygon ring is not closed: first position {ring[0]} differs from last {ring[-1]}"))
        return problems
    shape = shapely.Polygon(ring)
    if not shape.is_valid:
        problems.append(Problem(here, f"invalid polygon: {shapely.is_valid_reason(shape)}"))
    return problems


def _geometry_problems(data: Mapping[str, object]) -> tuple[list[Problem], set[int], set[int]]:
    """Polygon checks of NFZs and task zones; returns the indices of bad NFZs and bad zones."""
    problems: list[Problem] = []
    bad_nfz: set[int] = set()
    bad_zone: set[int] = set()
    for i, nfz in _objects(data, "no_fly_zones"):
        found = _polygon_problems(nfz.get("polygon"), ["no_fly_zones", i, "polygon"])
        if found:
            bad_nfz.add(i)
        problems += found
    for i, task in _objects(data, "tasks"):
        zone = task.get("zone")
        if isinstance(zone, dict) and zone.get("type") == "Polygon":
            found = _polygon_problems(zone, ["tasks", i, "zone"])
            if found:
                bad_zone.add(i)
            problems += found
    return problems, bad_nfz, bad_zone


def _window_problems(data: Mapping[str, object]) -> list[Problem]:
    problems: list[Problem] = []
    for i, task in _objects(data, "tasks"):
        window = task.get("window_s")
        if isinstance(window, list) and len(window) == 2:
            start, end = _number(window[0]), _number(window[1])
            if start is not None and end is not None and end < start:
                problems.append(Problem(json_path(["tasks", i, "window_s"]), f"window ends ({end:g} s) before it starts ({start:g} s)"))
    return problems


def _terrain_problems(data: Mapping[str, object]) -> list[Problem]:
    terrain = data.get("terrain")
    if not isinstance(terrain, dict):
        return []
    problems: list[Problem] = []
    for low, high in (("west", "east"), ("south", "north")):
        lo, hi = _number(terrain.get(low)), _number(terrain.get(high))
        if lo is not None and hi is not None and lo >= hi:
            problems.append(Problem("terrain", f"{low} ({lo:g}) must be less than {high} ({hi:g})"))
    grid = terrain.get("elevation_ft")
    if isinstance(grid, list):
        rows = [row for row in grid if isinstance(row, list)]
        if len(rows) == len(grid):
            width = len(rows[0]) if rows else 0
            for r, row in enumerate(rows[1:], start=1):
                if len(row) != width:
                    problems.append(
                        Problem(json_path(["terrain", "elevation_ft", r]), f"row has {len(row)} values, row 0 has {width}: the grid must be rectangular")
                    )
            if len(rows) < 2 or width < 2:
                problems.append(
                    Problem("terrain.elevation_ft", f"the grid needs at least 2 rows and 2 columns, got {len(rows)} x {width}")
                )
    return problems


# ----------------------------------------------------------------------------- building


def _lonlat(value: object) -> LonLat:
    assert isinstance(value, list)
    return (float(value[0]), float(value[1]))


def _float(value: object) -> float:
    assert isinstance(value, (int, float))
    return float(value)


def _climb(d: Mapping[str, object]) -> ClimbProfile:
    return ClimbProfile(_float(d["speed_kn"]), _float(d["rate_ft_min"]), _float(d["fuel_kg_h"]))


def _cruise(d: Mapping[str, object]) -> CruiseProfile:
    return CruiseProfile(_float(d["speed_kn"]), _float(d["altitude_ft"]), _float(d["fuel_kg_h"]))


def _sub(d: Mapping[str, object], key: str) -> Mapping[str, object]:
    value = d[key]
    assert isinstance(value, dict)
    return value


def _list(d: Mapping[str, object], key: str) -> list[object]:
    value = d.get(key, [])
    assert isinstance(value, list)
    return value


def _uav(d: Mapping[str, object]) -> Uav:
    profiles = _sub(d, "profiles")
    sensors = [s for s in _list(d, "sensors") if isinstance(s, dict)]
    return Uav(
        id=str(d["id"]),
        type=str(d["type"]),
        base=_lonlat(d["base"]),
        fuel_kg=_float(d["fuel_kg"]),
        cost_per_h=_float(d["cost_per_h"]),
        max_flight_time_h=_float(d["max_flight_time_h"]),
        range_nm=_float(d["range_nm"]),
        max_altitude_ft=_float(d["max_altitude_ft"]),
        sensors=tuple(Sensor(str(s["type"]), _float(s["fuel_kg_h"]), _float(s["cost_per_h"])) for s in sensors),
        profiles=Profiles(
            climb=_climb(_sub(profiles, "climb")),
            descent=_climb(_sub(profiles, "descent")),
            min_consumption=_cruise(_sub(profiles, "min_consumption")),
            max_speed=_cruise(_sub(profiles, "max_speed")),
        ),
    )


def _ground_station(d: Mapping[str, object]) -> GroundStation:
    return GroundStation(
        id=str(d["id"]),
        position=_lonlat(d["position"]),
        max_uavs=int(_float(d["max_uavs"])),
        uav_types=tuple(str(t) for t in _list(d, "uav_types")),
        range_nm=_float(d["range_nm"]),
        antenna_ft=_float(d.get("antenna_ft", DEFAULT_ANTENNA_FT)),
    )


def _zone(d: Mapping[str, object]) -> Zone:
    kind = str(d["type"])
    coordinates = d["coordinates"]
    assert isinstance(coordinates, list)
    if kind == "Point":
        return Zone(kind, (_lonlat(coordinates),))
    if kind == "LineString":
        return Zone(kind, tuple(_lonlat(p) for p in coordinates))
    ring = coordinates[0]
    assert isinstance(ring, list)
    return Zone(kind, tuple(_lonlat(p) for p in ring))


def _task(d: Mapping[str, object]) -> Task:
    window = d.get("window_s")
    altitude = d.get("altitude_ft")
    return Task(
        id=str(d["id"]),
        kind=str(d["kind"]),
        zone=_zone(_sub(d, "zone")),
        sensors=tuple(str(s) for s in _list(d, "sensors")),
        duration_s=_float(d["duration_s"]),
        multi_uav=bool(d.get("multi_uav", False)),
        altitude_ft=None if altitude is None else _float(altitude),
        window_s=None if not isinstance(window, list) else (_float(window[0]), _float(window[1])),
    )


def _no_fly_zone(d: Mapping[str, object]) -> NoFlyZone:
    polygon = _sub(d, "polygon")
    rings = polygon["coordinates"]
    assert isinstance(rings, list)
    return NoFlyZone(str(d["id"]), tuple(_lonlat(p) for p in rings[0]))


def _terrain(d: Mapping[str, object]) -> Terrain:
    return Terrain(
        west=_float(d["west"]),
        south=_float(d["south"]),
        east=_float(d["east"]),
        north=_float(d["north"]),
        elevation_ft=np.array(d["elevation_ft"], dtype=float),
    )


def _settings(d: Mapping[str, object]) -> Settings:
    return Settings(**{key: _float(value) for key, value in d.items()})


def _build(data: Mapping[str, object], with_terrain: bool = True) -> Mission:
    """A Mission from a document that passed the schema (structure assumed, values not)."""
    terrain = data.get("terrain")
    settings = data.get("settings")
    return Mission(
        name=str(data["name"]),
        uavs=tuple(_uav(d) for _, d in _objects(data, "uavs")),
        ground_stations=tuple(_ground_station(d) for _, d in _objects(data, "ground_stations")),
        tasks=tuple(_task(d) for _, d in _objects(data, "tasks")),
        no_fly_zones=tuple(_no_fly_zone(d) for _, d in _objects(data, "no_fly_zones")),
        time_dependencies=tuple(
            TimeDependency(str(d["a"]), Relation(d["relation"]), str(d["b"])) for _, d in _objects(data, "time_dependencies")
        ),
        vehicle_dependencies=tuple(
            VehicleDependency(str(d["a"]), str(d["b"]), VehicleRelation(d["relation"]))
            for _, d in _objects(data, "vehicle_dependencies")
        ),
        terrain=_terrain(terrain) if with_terrain and isinstance(terrain, dict) else None,
        settings=_settings(settings) if isinstance(settings, dict) else Settings(),
    )


def _nfz_naming(geometry: MissionGeometry, nfz_ids: Sequence[str], xy: np.ndarray) -> list[str | None]:
    """For each point (N, 2) in the local plane, the id of a grown NFZ it lies in, or None."""
    inside = geometry.inside_grown_nfz(xy)
    names: list[str | None] = [None] * len(inside)
    points = shapely.points(np.asarray(xy, dtype=float).reshape(-1, 2))
    for k, zone in enumerate(geometry.grown_nfz):
        hits = shapely.contains_properly(zone, points)
        for i in np.flatnonzero(hits & inside):
            if names[i] is None:
                names[i] = nfz_ids[k]
    return names


def _position_problems(data: Mapping[str, object], bad_nfz: set[int], bad_zone: set[int]) -> list[Problem]:
    """Bases, GCSs and task entry/exit points inside an NFZ grown by its margin."""
    mission = _build(data, with_terrain=False)
    nfz_keep = [i for i in range(len(mission.no_fly_zones)) if i not in bad_nfz]
    if not nfz_keep:
        return []
    task_keep = [i for i in range(len(mission.tasks)) if i not in bad_zone]
    geometry_mission = replace(
        mission,
        no_fly_zones=tuple(mission.no_fly_zones[i] for i in nfz_keep),
        tasks=tuple(mission.tasks[i] for i in task_keep),
    )
    geometry = MissionGeometry.of(geometry_mission)
    nfz_ids = [n.id for n in geometry_mission.no_fly_zones]
    margin = mission.settings.nfz_margin_nm
    grown = f"grown by its {margin:g} NM margin" if margin > 0 else "(margin 0)"
    problems: list[Problem] = []

    def report(where: list[str | int], what: str, xy: np.ndarray) -> None:
        for i, name in enumerate(_nfz_naming(geometry, nfz_ids, xy)):
            if name is not None:
                problems.append(Problem(json_path(where[:1] + [i] + where[1:]), f"{what} is inside no-fly zone '{name}' {grown}"))

    report(["uavs", "base"], "the base", geometry.base_xy)
    report(["ground_stations", "position"], "the ground station", geometry.gcs_xy)
    for k, i in enumerate(task_keep):
        zone = geometry_mission.tasks[k].zone
        entry = geometry.entry_xy[k : k + 1]
        exit_ = geometry.exit_xy[k : k + 1]
        label = {"Point": "the point", "Polygon": "the representative point"}.get(zone.type, "the entry point (first)")
        for name in _nfz_naming(geometry, nfz_ids, entry):
            if name is not None:
                problems.append(Problem(json_path(["tasks", i, "zone"]), f"{label} is inside no-fly zone '{name}' {grown}"))
        if zone.type == "LineString":
            for name in _nfz_naming(geometry, nfz_ids, exit_):
                if name is not None:
                    problems.append(
                        Problem(json_path(["tasks", i, "zone"]), f"the exit point (last) is inside no-fly zone '{name}' {grown}")
                    )
    return problems


# ----------------------------------------------------------------------------- public API


def mission_from_dict(data: object, source: str) -> Mission:
    """Check a parsed `wrnsga-mission/1` document and build its Mission.

    Raises `MissionError(source, problems)` listing every problem found, by JSON path.
    Defaults: `antenna_ft` 30, `multi_uav` false, no NFZs or dependencies, no terrain (sea
    level), `settings` as in `common.mission.model.Settings`.
    """
    if not isinstance(data, dict):
        raise MissionError(source, [Problem("", f"expected a JSON object at the top level, got {json_type(data)}")])
    non_finite = non_finite_problems(data)
    found, sound = schema_problems("mission.schema.json", data)
    problems = non_finite + found
    sound = sound and not non_finite
    id_found, task_ids = _id_problems(data)
    problems += id_found
    problems += _dependency_problems(data, task_ids)
    geometry_found, bad_nfz, bad_zone = _geometry_problems(data)
    problems += geometry_found
    problems += _window_problems(data)
    problems += _terrain_problems(data)
    if sound:
        problems += _position_problems(data, bad_nfz, bad_zone)
    if problems:
        raise MissionError(source, problems)
    return _build(data)


def load_mission(path: str | Path) -> Mission:
    """Read and check a mission file; raises `MissionError` (source = the path) on any problem,
    including a missing, unreadable or malformed file."""
    data, problems = read_json(path)
    if problems:
        raise MissionError(str(path), problems)
    return replace(mission_from_dict(data, str(path)), source=str(path))


def _position(p: LonLat) -> list[float]:
    return [p[0], p[1]]


def _zone_to_dict(zone: Zone) -> dict[str, object]:
    if zone.type == "Point":
        return {"type": "Point", "coordinates": _position(zone.coordinates[0])}
    if zone.type == "LineString":
        return {"type": "LineString", "coordinates": [_position(p) for p in zone.coordinates]}
    return {"type": "Polygon", "coordinates": [[_position(p) for p in zone.coordinates]]}


def _uav_to_dict(uav: Uav) -> dict[str, object]:
    p = uav.profiles

    def climb(c: ClimbProfile) -> dict[str, object]:
        return {"speed_kn": c.speed_kn, "rate_ft_min": c.rate_ft_min, "fuel_kg_h": c.fuel_kg_h}

    def cruise(c: CruiseProfile) -> dict[str, object]:
        return {"speed_kn": c.speed_kn, "altitude_ft": c.altitude_ft, "fuel_kg_h": c.fuel_kg_h}

    return {
        "id": uav.id,
        "type": uav.type,
        "base": _position(uav.base),
        "fuel_kg": uav.fuel_kg,
        "cost_per_h": uav.cost_per_h,
        "max_flight_time_h": uav.max_flight_time_h,
        "range_nm": uav.range_nm,
        "max_altitude_ft": uav.max_altitude_ft,
        "sensors": [{"type": s.type, "fuel_kg_h": s.fuel_kg_h, "cost_per_h": s.cost_per_h} for s in uav.sensors],
        "profiles": {
            "climb": climb(p.climb),
            "descent": climb(p.descent),
            "min_consumption": cruise(p.min_consumption),
            "max_speed": cruise(p.max_speed),
        },
    }


def _task_to_dict(task: Task) -> dict[str, object]:
    out: dict[str, object] = {
        "id": task.id,
        "kind": task.kind,
        "zone": _zone_to_dict(task.zone),
        "sensors": list(task.sensors),
        "duration_s": task.duration_s,
        "multi_uav": task.multi_uav,
    }
    if task.altitude_ft is not None:
        out["altitude_ft"] = task.altitude_ft
    if task.window_s is not None:
        out["window_s"] = [task.window_s[0], task.window_s[1]]
    return out


def mission_to_dict(mission: Mission) -> dict[str, object]:
    """The mission as a `wrnsga-mission/1` document, every default written out.

    `mission_from_dict(mission_to_dict(m), ...)` rebuilds an equal mission.
    """
    out: dict[str, object] = {
        "format": MISSION_FORMAT,
        "name": mission.name,
        "uavs": [_uav_to_dict(u) for u in mission.uavs],
        "ground_stations": [
            {
                "id": g.id,
                "position": _position(g.position),
                "max_uavs": g.max_uavs,
                "uav_types": list(g.uav_types),
                "range_nm": g.range_nm,
                "antenna_ft": g.antenna_ft,
            }
            for g in mission.ground_stations
        ],
        "tasks": [_task_to_dict(t) for t in mission.tasks],
        "no_fly_zones": [
            {"id": n.id, "polygon": {"type": "Polygon", "coordinates": [[_position(p) for p in n.ring]]}}
            for n in mission.no_fly_zones
        ],
        "time_dependencies": [{"a": d.a, "relation": d.relation.value, "b": d.b} for d in mission.time_dependencies],
        "vehicle_dependencies": [{"a": d.a, "b": d.b, "relation": d.relation.value} for d in mission.vehicle_dependencies],
    }
    if mission.terrain is not None:
        t = mission.terrain
        out["terrain"] = {
            "west": t.west,
            "south": t.south,
            "east": t.east,
            "north": t.north,
            "elevation_ft": [[float(v) for v in row] for row in t.elevation_ft],
        }
    out["settings"] = settings_to_dict(mission.settings)
    return out


def settings_to_dict(s: Settings) -> dict[str, float]:
    """A mission's `settings` as its file writes them (every key, defaults included)."""
    return {
        "nfz_margin_nm": s.nfz_margin_nm,
        "sample_s": s.sample_s,
        "min_separation_nm": s.min_separation_nm,
        "risk_separation_nm": s.risk_separation_nm,
        "risk_ground_clearance_ft": s.risk_ground_clearance_ft,
        "low_fuel_fraction": s.low_fuel_fraction,
    }


# ----------------------------------------------------------------------------- warnings


def mission_warnings(mission: Mission) -> list[Problem]:
    """What is legal but will make some or all plans violate a constraint, by JSON path.

    A task no UAV can serve (no sensor match), a task altitude above every capable UAV's
    ceiling, a task whose window is shorter than its duration even with the most UAVs it can
    have, a GCS that accepts no UAV type of the mission, a UAV type no GCS accepts, and a pair
    of tasks asked to be done by the same and by different UAVs. A LineString task that
    crosses a grown no-fly zone is no warning but a `crossing_problems` error.
    """
    warnings: list[Problem] = []
    uav_types = {u.type for u in mission.uavs}
    for i, task in enumerate(mission.tasks):
        capable = [u for u in mission.uavs if mission.capable(u, task)]
        if not capable:
            warnings.append(Problem(f"tasks[{i}]", f"no UAV carries any of its sensors ({', '.join(task.sensors)}): every plan violates the sensor constraint"))
            continue
        if task.altitude_ft is not None and all(task.altitude_ft > u.max_altitude_ft for u in capable):
            warnings.append(Problem(f"tasks[{i}].altitude_ft", f"{task.altitude_ft:g} ft is above the ceiling of every UAV that can do the task"))
        if task.window_s is not None:
            most = len(capable) if task.multi_uav else 1
            needed = task.duration_s / most
            length = task.window_s[1] - task.window_s[0]
            if needed > length:
                with_most = f"even with {most} UAVs" if most > 1 else "with one UAV"
                warnings.append(Problem(f"tasks[{i}].window_s", f"window of {length:g} s is shorter than the task's {needed:g} s {with_most}"))
    for i, gcs in enumerate(mission.ground_stations):
        if not uav_types & set(gcs.uav_types):
            accepted = ", ".join(gcs.uav_types) or "none"
            warnings.append(Problem(f"ground_stations[{i}].uav_types", f"no UAV of the mission is of a type it accepts ({accepted})"))
    accepted_types = {t for g in mission.ground_stations for t in g.uav_types}
    for i, uav in enumerate(mission.uavs):
        if uav.type not in accepted_types:
            warnings.append(Problem(f"uavs[{i}].type", f"no ground station accepts type '{uav.type}'"))
    pairs: dict[frozenset[str], set[VehicleRelation]] = {}
    for dep in mission.vehicle_dependencies:
        pairs.setdefault(frozenset((dep.a, dep.b)), set()).add(dep.relation)
    for pair, relations in pairs.items():
        if len(relations) > 1:
            a, b = sorted(pair)
            warnings.append(Problem("vehicle_dependencies", f"tasks '{a}' and '{b}' must be done by the same and by different UAVs"))
    return warnings


def crossing_problems(mission: Mission) -> list[Problem]:
    """Tasks that cannot be performed outside the no-fly zones, one problem per (task, zone):
    a LineString task whose line enters a zone grown by `settings.nfz_margin_nm`
    (`MissionGeometry.task_crossings`). Every plan would break `path` once per UAV doing it."""
    if not mission.no_fly_zones:
        return []
    geometry = MissionGeometry.of(mission)
    margin = mission.settings.nfz_margin_nm
    grown = f"grown by its {margin:g} NM margin" if margin > 0 else "(margin 0)"
    problems: list[Problem] = []
    for t, k, j in geometry.task_crossings():
        task, nfz = mission.tasks[t], mission.no_fly_zones[k]
        a, b = task.zone.coordinates[j], task.zone.coordinates[j + 1]
        problems.append(Problem(
            json_path(["tasks", t, "zone"]),
            f"task '{task.id}' crosses no-fly zone '{nfz.id}' {grown}: its segment {j} "
            f"({a[0]:.5f}, {a[1]:.5f}) -> ({b[0]:.5f}, {b[1]:.5f}) enters the zone, so no plan can fly it; "
            f"move or split the line so that it stays outside the zone, or change the zone or settings.nfz_margin_nm",
        ))
    return problems


def refuse_crossings(mission: Mission, source: str) -> Mission:
    """The mission itself, or `MissionError(source, crossing_problems)` when some task cannot
    be flown outside the no-fly zones (the check of `validate`, `mission build` and the API)."""
    problems = crossing_problems(mission)
    if problems:
        raise MissionError(source, problems)
    return mission
