"""Missions from GIS files and back (docs/GIS.md).

`build_mission` assembles GeoJSON features (`common.files.gis_features`), a fleet file
(`common.files.fleet_file`) and an optional DEM (`common.files.dem`) into a `wrnsga-mission/1`
document and puts it through the mission's own validation (`mission_from_dict`). Every problem,
whichever pass finds it, is reported in the file it comes from (`features.geojson:
features[3].properties.duration_s: ...`), all of them at once, in one `MissionBuildError`.
`export_mission` writes a mission as `features.geojson`, `fleet.json` and `terrain.tif`, which
build it again.
"""
from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from common.atomic import write_text_atomic
from common.errors import MissionBuildError, MissionError, Problem, SourcedProblem
from common.files.dem import Extent, VerticalUnit, read_dem, write_dem
from common.files.fleet_file import Fleet, UavSpec, fleet_to_dict, load_fleet
from common.files.gis_checks import FeatureSpot, named, outlier_warnings
from common.files.gis_features import GisFeature, Role, features_from_dict, mission_features
from common.files.mission_file import (
    DEFAULT_ANTENNA_FT,
    crossing_problems,
    json_path,
    mission_from_dict,
    mission_warnings,
    read_json,
)
from common.mission.model import MISSION_FORMAT, LonLat, Mission, Relation, VehicleRelation

__all__ = ["FEATURES_FILE", "FLEET_FILE", "TERRAIN_FILE", "BuiltMission", "build_mission", "export_mission"]

FEATURES_FILE = "features.geojson"
FLEET_FILE = "fleet.json"
TERRAIN_FILE = "terrain.tif"

Json = dict[str, object]
Where = tuple[str | int, ...]

# Ids given to features that have none, by role: the n-th task is t<n> unless that id is taken.
_ID_PREFIX = {Role.TASK: "t", Role.NO_FLY_ZONE: "nfz", Role.BASE: "base", Role.GROUND_STATION: "g"}
# Relations whose "a r b" is the constraint "b r a" too (MODEL.md: same, different, starts, finishes, equals).
_SYMMETRIC = frozenset({Relation.STARTS, Relation.FINISHES, Relation.EQUALS, VehicleRelation.SAME, VehicleRelation.DIFFERENT})


@dataclass(frozen=True, slots=True)
class BuiltMission:
    """A mission built from GIS files, with the warnings of the build (each in its file) and how
    the DEM's vertical unit was decided ("" without a DEM)."""

    mission: Mission
    warnings: list[SourcedProblem]
    terrain_unit: str = ""


@dataclass(frozen=True, slots=True)
class _Placed:
    """A feature and the file it was read from."""

    source: str
    feature: GisFeature
    id: str


@dataclass(slots=True)
class _Locator:
    """Where each part of the assembled mission document came from: mission JSON paths
    (`tasks[3].duration_s`) to (file, JSON path in that file)."""

    default_source: str
    exact: dict[str, tuple[str, str]] = field(default_factory=dict)
    prefix: dict[str, tuple[str, str]] = field(default_factory=dict)

    def add(self, mission_path: Where, source: str, file_path: Where, below: Where | None = None) -> None:
        """`mission_path` itself is at `file_path`; what lies under it, under `below` (default
        `file_path`): `tasks[3]` is the feature, `tasks[3].kind` is under its properties."""
        key = json_path(mission_path)
        self.exact[key] = (source, json_path(file_path))
        self.prefix[key] = (source, json_path(file_path if below is None else below))

    def locate(self, problem: Problem) -> SourcedProblem:
        path = problem.path
        if path in self.exact:
            source, target = self.exact[path]
            return SourcedProblem(source, Problem(target, problem.message))
        best = ""
        for key in self.prefix:
            if len(key) > len(best) and path.startswith(key) and path[len(key) : len(key) + 1] in (".", "["):
                best = key
        if not best:
            return SourcedProblem(self.default_source, problem)
        source, target = self.prefix[best]
        rest = path[len(best):]
        if not target and rest.startswith("."):
            rest = rest[1:]
        return SourcedProblem(source, Problem(target + rest, problem.message))


def _unique(problems: Iterable[SourcedProblem]) -> list[SourcedProblem]:
    """In order, each once: the UAVs of one fleet group share their group's problems."""
    return list(dict.fromkeys(problems))


def _assign_ids(placed: list[tuple[str, GisFeature]]) -> tuple[list[_Placed], list[SourcedProblem]]:
    """Every feature's id: its own, else the role's prefix and its place among that role's
    features (t1, t2, ...) unless taken. An id given twice within a role is a problem."""
    problems: list[SourcedProblem] = []
    first: dict[tuple[Role, str], tuple[str, int]] = {}
    kept: list[tuple[str, GisFeature]] = []
    for source, feature in placed:
        key = (feature.role, feature.id or "")
        if feature.id is not None and key in first and first[key] != (source, feature.index):
            where = first[key]
            problems.append(SourcedProblem(source, Problem(json_path((*feature.where, "properties", "id")),
                                                           f"duplicate {feature.role.value} id '{feature.id}' (also "
                                                           f"{where[0]}: features[{where[1]}])")))
            feature = replace(feature, sound=False)  # left out of the mission: its id is the first's
        elif feature.id is not None:
            first[key] = (source, feature.index)
        kept.append((source, feature))
    placed = kept
    taken = {ident for _, ident in first} | {f.id for _, f in placed if f.id is not None}
    out: list[_Placed] = []
    seen: dict[Role, int] = {}
    for source, feature in placed:
        seen[feature.role] = seen.get(feature.role, 0) + 1
        ident = feature.id
        if ident is None:
            n = seen[feature.role]
            while f"{_ID_PREFIX[feature.role]}{n}" in taken:
                n += 1
            ident = f"{_ID_PREFIX[feature.role]}{n}"
            taken.add(ident)
        out.append(_Placed(source, feature, ident))
    return out, problems


def _resolve_base(ref: str, by_id: Mapping[str, _Placed], by_name: Mapping[str, list[_Placed]], known: str
                  ) -> tuple[_Placed | None, str]:
    """The base feature a fleet group names (id first, then name), or None and why not."""
    if ref in by_id:
        return by_id[ref], ""
    named = by_name.get(ref, [])
    if len(named) == 1:
        return named[0], ""
    if named:
        places = ", ".join(f"features[{b.feature.index}]" for b in named)
        return None, f"base name '{ref}' names {len(named)} base features ({places}): use an id"
    return None, f"unknown base '{ref}': expected the id or name of a base feature (bases: {known})"


def _fleet_uavs(fleet: Fleet, fleet_source: str, bases: list[_Placed], locator: _Locator
                ) -> tuple[list[Json], list[SourcedProblem], set[str]]:
    """The mission's `uavs[]` (each at its base feature's position), problems (bases no feature
    answers to, in every group), and the ids of the bases named."""
    by_id: dict[str, _Placed] = {b.id: b for b in bases}
    by_name: dict[str, list[_Placed]] = {}
    for placed in bases:
        if placed.feature.name is not None:
            by_name.setdefault(placed.feature.name, []).append(placed)
    known = ", ".join(b.id + (f" ({b.feature.name})" if b.feature.name else "") for b in bases) or "none"
    problems: list[SourcedProblem] = []
    resolved: dict[int, _Placed] = {}
    for e, ref in fleet.bases:
        base, why = _resolve_base(ref, by_id, by_name, known)
        if base is None:
            problems.append(SourcedProblem(fleet_source, Problem(json_path(("uavs", e, "base")), why)))
        else:
            resolved[e] = base
    uavs: list[Json] = []
    for uav in fleet.uavs:
        base = resolved.get(uav.group)
        if base is None or not base.feature.sound or base.feature.geometry is None:
            continue
        group: Where = ("uavs", uav.group)
        k = len(uavs)
        uavs.append({**uav.document, "base": base.feature.geometry["coordinates"]})
        locator.add(("uavs", k), fleet_source, group)
        locator.add(("uavs", k, "id"), fleet_source, group)
        locator.add(("uavs", k, "base"), base.source, (*base.feature.where, "geometry"), base.feature.coordinates_path)
        for key in uav.document:
            if key in uav.given or key == "type":
                locator.add(("uavs", k, key), fleet_source, (*group, key))
            elif key != "id":
                # A figure the catalog supplied: the group's type chose it.
                locator.add(("uavs", k, key), fleet_source, (*group, "type"))
    return uavs, problems, {b.id for b in resolved.values()}


def _task_document(task: _Placed, locator: _Locator, k: int) -> Json:
    values = task.feature.values
    assert task.feature.geometry is not None
    doc: Json = {
        "id": task.id,
        "kind": values["kind"],
        "zone": task.feature.geometry,
        "sensors": values["sensors"],
        "duration_s": values["duration_s"],
        "multi_uav": values.get("multi_uav", False),
    }
    if "altitude_ft" in values:
        doc["altitude_ft"] = values["altitude_ft"]
    if "window_end_s" in values:
        doc["window_s"] = [values.get("window_start_s", 0.0), values["window_end_s"]]
    where, props = task.feature.where, (*task.feature.where, "properties")
    locator.add(("tasks", k), task.source, where, props)
    locator.add(("tasks", k, "id"), task.source, (*props, "id") if task.feature.id is not None else where)
    locator.add(("tasks", k, "zone"), task.source, (*where, "geometry"))
    locator.add(("tasks", k, "zone", "coordinates"), task.source, task.feature.coordinates_path)
    locator.add(("tasks", k, "window_s"), task.source, (*props, "window_end_s"))
    locator.add(("tasks", k, "window_s", 0), task.source, (*props, "window_start_s"))
    locator.add(("tasks", k, "window_s", 1), task.source, (*props, "window_end_s"))
    return doc


def _dependencies(tasks: list[_Placed], sound_ids: set[str], locator: _Locator
                  ) -> tuple[list[Json], list[Json], list[SourcedProblem], list[SourcedProblem]]:
    """Time and vehicle dependencies from the tasks' relation properties: (time, vehicle,
    problems, warnings). Links to tasks whose features have problems are left out (those
    problems are reported on their own)."""
    all_ids = {t.id for t in tasks}
    time_deps: list[Json] = []
    vehicle_deps: list[Json] = []
    problems: list[SourcedProblem] = []
    warnings: list[SourcedProblem] = []
    declared: dict[tuple[str, str, str], str] = {}
    for task in tasks:
        if not task.feature.sound:
            continue
        for link in task.feature.links:
            here = (*task.feature.where, "properties", link.prop, link.index)
            if link.target not in all_ids:
                problems.append(SourcedProblem(task.source, Problem(json_path(here), f"unknown task '{link.target}'")))
                continue
            if link.target == task.id:
                problems.append(SourcedProblem(task.source, Problem(json_path(here), "a task cannot depend on itself")))
                continue
            if link.target not in sound_ids:
                continue
            a, b = (link.target, task.id) if link.reverse else (task.id, link.target)
            key = (a, link.relation.value, b)
            mirrored = (b, link.relation.value, a)
            if key in declared or (link.relation in _SYMMETRIC and mirrored in declared):
                earlier = declared.get(key) or declared[mirrored]
                warnings.append(SourcedProblem(task.source, Problem(json_path(here),
                                f"the same dependency is declared at {earlier}; counted once")))
                continue
            declared[key] = json_path(here)
            if isinstance(link.relation, Relation):
                locator.add(("time_dependencies", len(time_deps)), task.source, here)
                time_deps.append({"a": a, "relation": link.relation.value, "b": b})
            else:
                locator.add(("vehicle_dependencies", len(vehicle_deps)), task.source, here)
                vehicle_deps.append({"a": a, "b": b, "relation": link.relation.value})
    return time_deps, vehicle_deps, problems, warnings


def _positions(doc: Json) -> np.ndarray:
    """Every readable [lon, lat] of the document (bases, stations, zones, no-fly zones), (N, 2)."""
    found: list[tuple[float, float]] = []

    def collect(value: object) -> None:
        if isinstance(value, list) and len(value) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in value
        ):
            if -180 <= value[0] <= 180 and -90 <= value[1] <= 90:
                found.append((float(value[0]), float(value[1])))
        elif isinstance(value, list):
            for item in value:
                collect(item)

    for key, inner in (("uavs", "base"), ("ground_stations", "position"), ("tasks", "zone"), ("no_fly_zones", "polygon")):
        items = doc.get(key)
        for item in items if isinstance(items, list) else []:
            value = item.get(inner) if isinstance(item, dict) else None
            collect(value.get("coordinates") if isinstance(value, dict) else value)
    return np.array(found, dtype=float).reshape(-1, 2)


@dataclass(slots=True)
class _Gathered:
    """What the build has found so far: problems and warnings, each in its file."""

    problems: list[SourcedProblem] = field(default_factory=list)
    warnings: list[SourcedProblem] = field(default_factory=list)

    def add(self, source: str, problems: Iterable[Problem] = (), warnings: Iterable[Problem] = ()) -> None:
        self.problems += [SourcedProblem(source, p) for p in problems]
        self.warnings += [SourcedProblem(source, w) for w in warnings]


def _read_feature_files(paths: Sequence[str | Path], gathered: _Gathered) -> tuple[list[tuple[str, GisFeature]], str | None, bool]:
    """Every feature of every file, in order; the first collection's `name`; whether some file
    could not be read at all."""
    placed: list[tuple[str, GisFeature]] = []
    name: str | None = None
    unreadable = False
    for path in paths:
        source = str(path)
        data, read_problems = read_json(path)
        if read_problems:
            gathered.add(source, read_problems)
            unreadable = True
            continue
        if name is None and isinstance(data, dict) and isinstance(data.get("name"), str):
            name = str(data["name"])
        found, problems, warnings = features_from_dict(data)
        placed += [(source, f) for f in found]
        gathered.add(source, problems, warnings)
    return placed, name, unreadable


def _area_documents(nfzs: list[_Placed], stations: list[_Placed], locator: _Locator) -> tuple[list[Json], list[Json]]:
    """The mission's `no_fly_zones[]` and `ground_stations[]` from sound features."""
    no_fly_zones: list[Json] = []
    for k, nfz in enumerate(nfzs):
        assert nfz.feature.geometry is not None
        where = nfz.feature.where
        no_fly_zones.append({"id": nfz.id, "polygon": nfz.feature.geometry})
        locator.add(("no_fly_zones", k), nfz.source, where, (*where, "properties"))
        locator.add(("no_fly_zones", k, "polygon"), nfz.source, (*where, "geometry"))
        locator.add(("no_fly_zones", k, "polygon", "coordinates"), nfz.source, nfz.feature.coordinates_path)
    ground_stations: list[Json] = []
    for k, gcs in enumerate(stations):
        assert gcs.feature.geometry is not None
        values, where = gcs.feature.values, gcs.feature.where
        ground_stations.append({"id": gcs.id, "position": gcs.feature.geometry["coordinates"], "max_uavs": values["max_uavs"],
                                "uav_types": values["uav_types"], "range_nm": values["range_nm"],
                                "antenna_ft": values.get("antenna_ft", DEFAULT_ANTENNA_FT)})
        locator.add(("ground_stations", k), gcs.source, where, (*where, "properties"))
        locator.add(("ground_stations", k, "position"), gcs.source, (*where, "geometry"), gcs.feature.coordinates_path)
    return no_fly_zones, ground_stations


def _add_terrain(document: Json, dem: str | Path, unit: VerticalUnit | None, gathered: _Gathered, locator: _Locator) -> str:
    """Put the DEM's grid over the document's extent into it; returns how the unit was decided."""
    source = str(dem)
    points = _positions(document)
    reading = read_dem(dem, Extent.around(points) if len(points) else None, unit)
    gathered.add(source, reading.problems, reading.warnings)
    if reading.terrain is not None:
        t = reading.terrain
        document["terrain"] = {"west": t.west, "south": t.south, "east": t.east, "north": t.north,
                               "elevation_ft": t.elevation_ft.tolist()}
        locator.add(("terrain",), source, ())
    return reading.unit


def build_mission(
    features: Sequence[str | Path],
    fleet: str | Path,
    catalog: Mapping[str, UavSpec],
    dem: str | Path | None = None,
    dem_unit: VerticalUnit | None = None,
) -> BuiltMission:
    """Build a mission from GeoJSON feature files (one or more, read in order), a fleet file
    whose types are named from `catalog` or given in full, and an optional DEM (`dem_unit`
    overrides the unit the file states).

    Raises `MissionBuildError` listing every problem of every file (feature index and property,
    fleet entry, DEM), including those the mission's own validation finds, located back in the
    GIS files. Nothing is written here.
    """
    if not features:
        raise ValueError("build_mission: at least one features file is needed")
    first_source = str(features[0])
    gathered = _Gathered()
    placed, collection_name, unreadable = _read_feature_files(features, gathered)
    located, id_problems = _assign_ids(placed)
    gathered.problems += id_problems
    by_role = {role: [p for p in located if p.feature.role is role] for role in Role}
    for role, noun in ((Role.TASK, "task"), (Role.GROUND_STATION, "ground station")):
        if not by_role[role] and not unreadable:
            gathered.add(first_source, [Problem("features", f"no feature with role '{role.value}': a mission needs at "
                                                            f"least one {noun}")])
    fleet_source = str(fleet)
    fleet_read, fleet_problems = load_fleet(fleet, catalog)
    gathered.add(fleet_source, fleet_problems)

    locator = _Locator(first_source)
    sound = {role: [p for p in items if p.feature.sound] for role, items in by_role.items()}
    tasks = [_task_document(t, locator, k) for k, t in enumerate(sound[Role.TASK])]
    no_fly_zones, ground_stations = _area_documents(sound[Role.NO_FLY_ZONE], sound[Role.GROUND_STATION], locator)
    uavs, base_problems, used_bases = _fleet_uavs(fleet_read, fleet_source, by_role[Role.BASE], locator)
    gathered.problems += base_problems
    for base in by_role[Role.BASE]:
        if base.id not in used_bases and fleet_read.bases:
            gathered.add(base.source, warnings=[Problem(json_path(base.feature.where), f"no UAV of the fleet flies from base '{base.id}'")])
    time_deps, vehicle_deps, dep_problems, dep_warnings = _dependencies(by_role[Role.TASK], {t.id for t in sound[Role.TASK]}, locator)
    gathered.problems += dep_problems
    gathered.warnings += dep_warnings
    document: Json = {
        "format": MISSION_FORMAT,
        "name": fleet_read.name or collection_name or Path(first_source).stem,
        "uavs": uavs,
        "ground_stations": ground_stations,
        "tasks": tasks,
        "no_fly_zones": no_fly_zones,
        "time_dependencies": time_deps,
        "vehicle_dependencies": vehicle_deps,
    }
    if fleet_read.settings is not None:
        document["settings"] = fleet_read.settings
        locator.add(("settings",), fleet_source, ("settings",))
    locator.add(("name",), fleet_source, ("name",))
    terrain_unit = _add_terrain(document, dem, dem_unit, gathered, locator) if dem is not None else ""

    gathered.warnings += outlier_warnings(_spots(located))
    mission: Mission | None = None
    try:
        mission = mission_from_dict(document, first_source)
    except MissionError as error:
        # An empty list here is the consequence of features or groups already reported.
        emptied = {key for key in ("uavs", "ground_stations", "tasks") if not document[key]}
        gathered.problems += [locator.locate(p) for p in error.problems if p.path not in emptied]
    if mission is not None:
        gathered.problems += [locator.locate(p) for p in crossing_problems(mission)]
    labels = _labels(located)
    if gathered.problems or mission is None:
        raise MissionBuildError(named(_unique(gathered.problems), labels), named(_unique(gathered.warnings), labels))
    gathered.warnings += [locator.locate(w) for w in mission_warnings(mission)]
    return BuiltMission(mission, named(_unique(gathered.warnings), labels), terrain_unit)


def _labels(located: list[_Placed]) -> dict[tuple[str, int], str]:
    """How a user names each feature: its role and id (`task 'coast-road'`), by (file, index)."""
    labels: dict[tuple[str, int], str] = {}
    for placed in located:
        labels.setdefault((placed.source, placed.feature.index), f"{placed.feature.role.value.replace('_', ' ')} '{placed.id}'")
    return labels


def _spots(located: list[_Placed]) -> list[FeatureSpot]:
    """Every sound feature's positions, the parts of a multi-part no-fly zone together."""
    positions: dict[tuple[str, int], list[np.ndarray]] = {}
    labels = _labels(located)
    for placed in located:
        geometry = placed.feature.geometry
        if not placed.feature.sound or geometry is None:
            continue
        points = np.asarray(geometry.get("coordinates"), dtype=float).reshape(-1, 2)
        positions.setdefault((placed.source, placed.feature.index), []).append(points)
    return [FeatureSpot(source, index, labels[(source, index)], np.concatenate(parts))
            for (source, index), parts in positions.items()]


def _dumps(value: object, indent: int = 0) -> str:
    """JSON with objects one key a line and arrays without objects (positions, ids) on one line,
    so that a text editor shows one property a line."""
    pad, inner = "  " * indent, "  " * (indent + 1)
    if isinstance(value, dict) and value:
        items = [f"{inner}{json.dumps(k, ensure_ascii=False)}: {_dumps(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}"
    if isinstance(value, list) and any(isinstance(v, dict) for v in value):
        return "[\n" + ",\n".join(f"{inner}{_dumps(v, indent + 1)}" for v in value) + f"\n{pad}]"
    return json.dumps(value, ensure_ascii=False, allow_nan=False)


def _base_ids(mission: Mission) -> dict[LonLat, str]:
    """b1, b2, ... for the distinct UAV base positions, in the order of the UAVs."""
    ids: dict[LonLat, str] = {}
    for uav in mission.uavs:
        ids.setdefault(uav.base, f"b{len(ids) + 1}")
    return ids


def export_mission(mission: Mission, out_dir: str | Path, catalog: Mapping[str, UavSpec],
                   names: Mapping[LonLat, str] | None = None) -> list[Path]:
    """Write the mission as `features.geojson`, `fleet.json` and, when it has terrain,
    `terrain.tif` in `out_dir` (each atomically); returns the paths written. `catalog` decides
    which UAV types the fleet names instead of listing their figures; `names` labels bases and
    ground stations at known positions."""
    out = Path(out_dir)
    base_ids = _base_ids(mission)
    written = [
        write_text_atomic(out / FEATURES_FILE, _dumps(mission_features(mission, base_ids, names)) + "\n"),
        write_text_atomic(out / FLEET_FILE, _dumps(fleet_to_dict(mission, catalog, base_ids)) + "\n"),
    ]
    if mission.terrain is not None:
        written.append(write_dem(out / TERRAIN_FILE, mission.terrain))
    return written

