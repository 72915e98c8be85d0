"""The GeoJSON feature vocabulary of GIS missions (docs/GIS.md), both ways: reading a
FeatureCollection as QGIS or geojson.io write it into typed features, and writing a mission's
tasks, no-fly zones, bases and ground stations as one.

Each feature says what it is in its `role` property (`task`, `no_fly_zone`, `base`,
`ground_station`); the other properties are the mission format's own fields, flattened so that
a GIS attribute table can edit them (a task's window as `window_start_s` and `window_end_s`, its
time and vehicle dependencies as lists of task ids named by the relation). Values are taken the
way form fields give them: `null` and blank strings mean "not given", numbers and booleans may
be strings holding one, lists may be comma-separated strings.
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import Enum

from common.errors import Problem
from common.files.json_checks import json_path
from common.mission.model import LonLat, Mission, Relation, VehicleRelation

__all__ = [
    "Role",
    "GisFeature",
    "Link",
    "TIME_RELATION_PROPERTIES",
    "VEHICLE_RELATION_PROPERTIES",
    "ROLE_PROPERTIES",
    "features_from_dict",
    "mission_features",
]

Json = dict[str, object]
Where = tuple[str | int, ...]


class Role(str, Enum):
    """What a feature is in the mission (its `role` property)."""

    TASK = "task"
    NO_FLY_ZONE = "no_fly_zone"
    BASE = "base"
    GROUND_STATION = "ground_station"


# Geometry types a role accepts (a one-part Multi* geometry counts as its part).
_ROLE_GEOMETRIES: dict[Role, tuple[str, ...]] = {
    Role.TASK: ("Point", "LineString", "Polygon"),
    Role.NO_FLY_ZONE: ("Polygon",),
    Role.BASE: ("Point",),
    Role.GROUND_STATION: ("Point",),
}

# On task a, property `before: [b]` means "a before b" (MODEL.md's "a relation b"); `after: [b]`
# is the same as `before: [a]` on b, the way a planner often words it.
TIME_RELATION_PROPERTIES: dict[str, Relation] = {r.value: r for r in Relation}
_AFTER = "after"
VEHICLE_RELATION_PROPERTIES: dict[str, VehicleRelation] = {
    "same_uav": VehicleRelation.SAME,
    "different_uav": VehicleRelation.DIFFERENT,
}
# Properties every role may carry, and those GIS tools add for display (geojson.io's
# simplestyle, QGIS labels): read or left alone, never warned about.
_COMMON = ("role", "id", "name")
_DISPLAY = frozenset({"title", "description", "notes", "marker-color", "marker-size", "marker-symbol",
                      "stroke", "stroke-width", "stroke-opacity", "fill", "fill-opacity"})


class _Bad(Exception):
    """A property value that is not what the vocabulary expects (message: expected ..., got ...)."""


def _got(value: object) -> str:
    text = json.dumps(value, ensure_ascii=False)
    return text if len(text) <= 40 else text[:37] + "..."


def _blank(value: object) -> bool:
    return value is None or (isinstance(value, str) and not value.strip())


def _as_number(value: object, expected: str) -> float:
    if isinstance(value, bool):
        raise _Bad(f"expected {expected}, got {_got(value)}")
    if isinstance(value, (int, float)):
        number = float(value)
    elif isinstance(value, str):
        try:
            number = float(value.strip())
        except ValueError:
            raise _Bad(f"expected {expected}, got {_got(value)}") from None
    else:
        raise _Bad(f"expected {expected}, got {_got(value)}")
    if not math.isfinite(number):
        raise _Bad(f"expected {expected}, got {_got(value)} (not a finite number)")
    return number


def _number(minimum: float | None = None, strict: bool = False) -> Callable[[object, str], object]:
    def parse(value: object, expected: str) -> object:
        number = _as_number(value, expected)
        if minimum is not None and (number < minimum or (strict and number == minimum)):
            raise _Bad(f"expected {expected}, got {_got(value)}")
        return number

    return parse


def _integer(minimum: int) -> Callable[[object, str], object]:
    def parse(value: object, expected: str) -> object:
        number = _as_number(value, expected)
        if number != int(number) or number < minimum:
            raise _Bad(f"expected {expected}, got {_got(value)}")
        return int(number)

    return parse


def _boolean(value: object, expected: str) -> object:
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)) and value in (0, 1):
        return bool(value)
    if isinstance(value, str) and value.strip().lower() in ("true", "yes", "1", "false", "no", "0"):
        return value.strip().lower() in ("true", "yes", "1")
    raise _Bad(f"expected {expected}, got {_got(value)}")


def _text(value: object, expected: str) -> object:
    if isinstance(value, str):
        return value.strip()
    raise _Bad(f"expected {expected}, got {_got(value)}")


def _names(at_least: int = 0) -> Callable[[object, str], object]:
    """A list of names: a JSON array of strings (or integers) or a comma-separated string."""

    def parse(value: object, expected: str) -> object:
        if isinstance(value, str):
            items: list[object] = [part.strip() for part in value.split(",") if part.strip()]
        elif isinstance(value, list):
            items = list(value)
        else:
            raise _Bad(f"expected {expected}, got {_got(value)}")
        names: list[str] = []
        for item in items:
            if isinstance(item, int) and not isinstance(item, bool):
                item = str(item)
            if not isinstance(item, str) or not item.strip():
                raise _Bad(f"expected {expected}, got {_got(value)}")
            names.append(item.strip())
        if len(names) < at_least:
            raise _Bad(f"expected {expected}, got {_got(value)}")
        return names

    return parse


@dataclass(frozen=True, slots=True)
class _Property:
    """How a property is read: `parse(value, expected)` raises `_Bad` naming `expected`."""

    expected: str
    parse: Callable[[object, str], object]
    required: bool = False

    def read(self, value: object) -> object:
        return self.parse(value, self.expected)


_TASK_IDS = _Property('a list of task ids (["t2", "t3"] or "t2, t3")', _names())

# The vocabulary: role -> property -> how it is read. Units are in the names (docs/GIS.md).
ROLE_PROPERTIES: dict[Role, dict[str, _Property]] = {
    Role.TASK: {
        "kind": _Property("text (photograph, tracking, mapping...)", _text, required=True),
        "duration_s": _Property("a number of seconds >= 0", _number(minimum=0.0), required=True),
        "sensors": _Property('a list of sensor types (["EOIR", "SAR"] or "EOIR, SAR")', _names(at_least=1), required=True),
        "altitude_ft": _Property("an altitude in feet", _number()),
        "window_start_s": _Property("a number of seconds >= 0", _number(minimum=0.0)),
        "window_end_s": _Property("a number of seconds >= 0", _number(minimum=0.0)),
        "multi_uav": _Property("true or false", _boolean),
        **{name: _TASK_IDS for name in (*TIME_RELATION_PROPERTIES, _AFTER, *VEHICLE_RELATION_PROPERTIES)},
    },
    Role.NO_FLY_ZONE: {
        "floor_ft": _Property("an altitude in feet", _number()),
        "ceiling_ft": _Property("an altitude in feet", _number()),
    },
    Role.BASE: {},
    Role.GROUND_STATION: {
        "max_uavs": _Property("an integer >= 1", _integer(1), required=True),
        "uav_types": _Property('a list of UAV types (["MALE", "HALE"] or "MALE, HALE")', _names(), required=True),
        "range_nm": _Property("a distance in NM > 0", _number(minimum=0.0, strict=True), required=True),
        "antenna_ft": _Property("a height in feet >= 0", _number(minimum=0.0)),
    },
}
_ALL_PROPERTIES = {name for props in ROLE_PROPERTIES.values() for name in props}


@dataclass(frozen=True, slots=True)
class Link:
    """A dependency declared on a task feature: `relation` to task `target`, read from
    `properties.<prop>[index]`. `after` links are stored as `before` with `reverse` set."""

    relation: Relation | VehicleRelation
    target: str
    prop: str
    index: int
    reverse: bool = False


@dataclass(frozen=True, slots=True)
class GisFeature:
    """One feature read (or one part of a multi-part no-fly zone).

    index: its place in the file's `features[]`; part: its part of a Multi* geometry (None for
    a one-part geometry); id: the id it gives (`properties.id`, else the Feature's `id`), None
    when it gives none; geometry: a GeoJSON Point, LineString or Polygon with [lon, lat]
    positions; values: the role's properties read, in the units of their names; sound: False
    when some property or the geometry could not be read (the feature stays for id look-ups).
    """

    index: int
    role: Role
    id: str | None
    name: str | None
    geometry: Json | None
    part: int | None = None
    values: Mapping[str, object] = field(default_factory=dict)
    links: tuple[Link, ...] = ()
    sound: bool = True

    @property
    def where(self) -> Where:
        return ("features", self.index)

    @property
    def coordinates_path(self) -> Where:
        """Where the geometry's coordinates are in the file."""
        base: Where = ("features", self.index, "geometry", "coordinates")
        return base if self.part is None else (*base, self.part)


def _strip_positions(coordinates: object, depth: int) -> tuple[object, bool]:
    """Coordinates with any third (altitude) value of a position dropped; depth 0 = a position."""
    if not isinstance(coordinates, list):
        return coordinates, False
    if depth == 0:
        if len(coordinates) > 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in coordinates):
            return coordinates[:2], True
        return coordinates, False
    out, dropped = [], False
    for item in coordinates:
        stripped, was = _strip_positions(item, depth - 1)
        out.append(stripped)
        dropped = dropped or was
    return out, dropped


_DEPTH = {"Point": 0, "LineString": 1, "Polygon": 2}


def _geometries(role: Role, geometry: object, where: Where
                ) -> tuple[list[tuple[int | None, Json]], list[Problem], list[Problem]]:
    """The feature's geometry as (part, single geometry) items, problems and warnings."""
    here = json_path((*where, "geometry"))
    allowed = _ROLE_GEOMETRIES[role]
    wanted = allowed[0] if len(allowed) == 1 else f"{', '.join(allowed[:-1])} or {allowed[-1]}"
    if geometry is None:
        return [], [Problem(here, f"missing geometry: a {role.value} is a {wanted}")], []
    kind = geometry.get("type") if isinstance(geometry, dict) else None
    coordinates = geometry.get("coordinates") if isinstance(geometry, dict) else None
    if not isinstance(kind, str):
        return [], [Problem(here, f"expected a GeoJSON geometry (a {wanted}), got {_got(geometry)}")], []
    parts: list[tuple[int | None, str, object]]
    if kind in _DEPTH:
        parts = [(None, kind, coordinates)]
    elif kind.startswith("Multi") and kind[5:] in _DEPTH and isinstance(coordinates, list):
        single = kind[5:]
        if len(coordinates) == 1:
            parts = [(0, single, coordinates[0])]
        elif role is Role.NO_FLY_ZONE and coordinates:
            parts = [(p, single, c) for p, c in enumerate(coordinates)]
        else:
            return [], [Problem(here, f"a {role.value} is one {wanted}, got a {kind} of {len(coordinates)} parts")], []
    else:
        return [], [Problem(here, f"a {role.value} is a {wanted}, got a {kind}")], []
    if parts[0][1] not in allowed:
        return [], [Problem(here, f"a {role.value} is a {wanted}, got a {kind}")], []
    out: list[tuple[int | None, Json]] = []
    dropped = False
    for part, single, coords in parts:
        stripped, was = _strip_positions(coords, _DEPTH[single])
        dropped = dropped or was
        out.append((part, {"type": single, "coordinates": stripped}))
    warnings = []
    if dropped:
        what = "the task's altitude_ft" if role is Role.TASK else "nothing"
        warnings.append(Problem(here, f"third coordinates (altitudes) are ignored; altitude comes from {what}"))
    return out, [], warnings


def _feature_id(feature: Mapping[str, object], properties: Mapping[str, object], where: Where
                ) -> tuple[str | None, list[Problem]]:
    for value, path in ((properties.get("id"), (*where, "properties", "id")), (feature.get("id"), (*where, "id"))):
        if _blank(value):
            continue
        if isinstance(value, int) and not isinstance(value, bool):
            return str(value), []
        if isinstance(value, str):
            return value.strip(), []
        return None, [Problem(json_path(path), f"expected an id (text or an integer), got {_got(value)}")]
    return None, []


def _read_feature(i: int, feature: object) -> tuple[list[GisFeature], list[Problem], list[Problem]]:
    """One `features[i]`: its features (several for a multi-part no-fly zone), problems, warnings."""
    where: Where = ("features", i)
    if not isinstance(feature, dict) or feature.get("type") != "Feature":
        return [], [Problem(json_path(where), f"expected a GeoJSON Feature, got {_got(feature)}")], []
    properties = feature.get("properties")
    if properties is None:
        properties = {}
    if not isinstance(properties, dict):
        return [], [Problem(json_path((*where, "properties")), f"expected an object, got {_got(properties)}")], []
    role_value = properties.get("role")
    roles = ", ".join(r.value for r in Role)
    if _blank(role_value):
        return [], [Problem(json_path((*where, "properties", "role")), f"missing property 'role': expected one of {roles}")], []
    try:
        role = Role(str(role_value).strip().lower())
    except ValueError:
        return [], [Problem(json_path((*where, "properties", "role")), f"expected one of {roles}, got {_got(role_value)}")], []
    problems: list[Problem] = []
    warnings: list[Problem] = []
    ident, id_problems = _feature_id(feature, properties, where)
    problems += id_problems
    name = properties.get("name")
    name = str(name).strip() if not _blank(name) and isinstance(name, (str, int)) else None
    vocabulary = ROLE_PROPERTIES[role]
    values: dict[str, object] = {}
    for key, value in properties.items():
        here = json_path((*where, "properties", key))
        if key in _COMMON or key in _DISPLAY:
            continue
        if key not in vocabulary:
            if _blank(value):
                continue  # QGIS writes every column of the layer, null where a feature has none
            if key in _ALL_PROPERTIES:
                warnings.append(Problem(here, f"not a property of a {role.value}; ignored"))
            else:
                warnings.append(Problem(here, "unknown property; ignored (docs/GIS.md lists the vocabulary)"))
            continue
        if _blank(value):
            continue
        try:
            values[key] = vocabulary[key].read(value)
        except _Bad as bad:
            problems.append(Problem(here, str(bad)))
    for key, spec in vocabulary.items():
        if spec.required and _blank(properties.get(key)):
            problems.append(Problem(json_path((*where, "properties", key)), f"missing property '{key}' of a {role.value}: "
                                    f"{spec.expected}"))
    problems += _role_value_problems(role, values, where)
    if role is Role.NO_FLY_ZONE and ("floor_ft" in values or "ceiling_ft" in values):
        warnings.append(Problem(json_path((*where, "properties")), "the altitude band (floor_ft, ceiling_ft) is read and "
                                "ignored: no-fly zones of the model extend from the ground up without limit"))
    links = tuple(_links(values)) if role is Role.TASK else ()
    parts, geometry_problems, geometry_warnings = _geometries(role, feature.get("geometry"), where)
    problems += geometry_problems
    warnings += geometry_warnings
    sound = not problems
    if not parts:
        return [GisFeature(i, role, ident, name, None, None, values, links, False)], problems, warnings
    features = []
    for part, geometry in parts:
        part_id = ident if ident is None or len(parts) == 1 else f"{ident}_{(part or 0) + 1}"
        features.append(GisFeature(i, role, part_id, name, geometry, part, values, links, sound))
    return features, problems, warnings


def _role_value_problems(role: Role, values: Mapping[str, object], where: Where) -> list[Problem]:
    problems: list[Problem] = []
    if role is Role.TASK:
        start, end = values.get("window_start_s"), values.get("window_end_s")
        if start is not None and end is None:
            problems.append(Problem(json_path((*where, "properties", "window_end_s")),
                                    "a window needs its latest end too (window_start_s is given)"))
        if isinstance(start, float) and isinstance(end, float) and end < start:
            problems.append(Problem(json_path((*where, "properties", "window_end_s")),
                                    f"the window ends ({end:g} s) before it starts ({start:g} s)"))
    if role is Role.NO_FLY_ZONE:
        floor, ceiling = values.get("floor_ft"), values.get("ceiling_ft")
        if isinstance(floor, float) and isinstance(ceiling, float) and ceiling <= floor:
            problems.append(Problem(json_path((*where, "properties", "ceiling_ft")),
                                    f"the ceiling ({ceiling:g} ft) must be above the floor ({floor:g} ft)"))
    return problems


def _links(values: Mapping[str, object]) -> Iterator[Link]:
    relations: tuple[tuple[str, Relation | VehicleRelation], ...] = (
        *TIME_RELATION_PROPERTIES.items(), (_AFTER, Relation.BEFORE), *VEHICLE_RELATION_PROPERTIES.items())
    for prop, relation in relations:
        targets = values.get(prop)
        if isinstance(targets, list):
            for j, target in enumerate(targets):
                yield Link(relation, str(target), prop, j, reverse=prop == _AFTER)


def features_from_dict(data: object) -> tuple[list[GisFeature], list[Problem], list[Problem]]:
    """Read a parsed GeoJSON FeatureCollection: (features in file order, problems, warnings),
    each located by its JSON path in the file (`features[3].properties.duration_s`).

    Positions are [lon, lat] (RFC 7946). A legacy `crs` member naming another CRS than WGS 84
    lon/lat (as QGIS writes for a layer saved in its own CRS) is honoured: coordinates are
    reprojected to [lon, lat] and a warning says so.
    """
    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        return [], [Problem("", f"expected a GeoJSON FeatureCollection, got {_got(data)}")], []
    items = data.get("features")
    if not isinstance(items, list):
        return [], [Problem("features", f"expected an array of features, got {_got(items)}")], []
    reproject, crs_problems, crs_warnings = _crs_transform(data.get("crs"))
    if crs_problems:
        return [], crs_problems, []
    features: list[GisFeature] = []
    problems: list[Problem] = []
    warnings: list[Problem] = list(crs_warnings)
    for i, item in enumerate(items):
        found, item_problems, item_warnings = _read_feature(i, item)
        if reproject is not None:
            found = [_reprojected(f, reproject) for f in found]
        features += found
        problems += item_problems
        warnings += item_warnings
    return features, problems, warnings


# ----------------------------------------------------------------------------- legacy `crs` member

_LONLAT_CRS = frozenset({"urn:ogc:def:crs:ogc:1.3:crs84", "urn:ogc:def:crs:ogc::crs84", "ogc:crs84", "crs84",
                         "epsg:4326", "urn:ogc:def:crs:epsg::4326", "urn:ogc:def:crs:epsg:6.6:4326"})

_Transform = Callable[[list[float], list[float]], tuple[list[float], list[float]]]


def _crs_transform(member: object) -> tuple[_Transform | None, list[Problem], list[Problem]]:
    """A function taking xs, ys in the collection's CRS to lons, lats; None when already lon/lat."""
    if member is None:
        return None, [], []
    name = member.get("properties", {}).get("name") if isinstance(member, dict) else None
    if not isinstance(name, str):
        return None, [Problem("crs", f"expected a named CRS ({{\"type\": \"name\", \"properties\": {{\"name\": ...}}}}), got {_got(member)}")], []
    if name.strip().lower() in _LONLAT_CRS:
        return None, [], []
    from rasterio.crs import CRS  # lazy: rasterio (GDAL) is only needed for files in another CRS
    from rasterio.errors import CRSError
    from rasterio.warp import transform

    try:
        source = CRS.from_user_input(name)
    except CRSError as error:
        return None, [Problem("crs.properties.name", f"unknown CRS {_got(name)}: {error}")], []

    def to_lonlat(xs: list[float], ys: list[float]) -> tuple[list[float], list[float]]:
        lons, lats = transform(source, "EPSG:4326", xs, ys)
        return list(lons), list(lats)

    return to_lonlat, [], [Problem("crs", f"coordinates are in {name}: reprojected to [lon, lat] (WGS 84)")]


def _reprojected(feature: GisFeature, to_lonlat: _Transform) -> GisFeature:
    if feature.geometry is None:
        return feature
    positions: list[list[float]] = []

    def collect(c: object) -> None:
        if isinstance(c, list) and len(c) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in c):
            positions.append(c)  # type: ignore[arg-type]
        elif isinstance(c, list):
            for item in c:
                collect(item)

    coordinates = feature.geometry.get("coordinates")
    collect(coordinates)
    if not positions:
        return feature
    lons, lats = to_lonlat([float(p[0]) for p in positions], [float(p[1]) for p in positions])
    mapping = iter(zip(lons, lats))

    def rebuild(c: object) -> object:
        if isinstance(c, list) and len(c) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in c):
            lon, lat = next(mapping)
            return [round(float(lon), 9), round(float(lat), 9)]
        if isinstance(c, list):
            return [rebuild(item) for item in c]
        return c

    return replace(feature, geometry={**feature.geometry, "coordinates": rebuild(coordinates)})


# ----------------------------------------------------------------------------- writing


def _position(p: LonLat) -> list[float]:
    return [p[0], p[1]]


def _zone_geometry(kind: str, coordinates: Sequence[LonLat]) -> Json:
    if kind == "Point":
        return {"type": "Point", "coordinates": _position(coordinates[0])}
    if kind == "LineString":
        return {"type": "LineString", "coordinates": [_position(p) for p in coordinates]}
    return {"type": "Polygon", "coordinates": [[_position(p) for p in coordinates]]}


def _feature(properties: Json, geometry: Json) -> Json:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def mission_features(mission: Mission, base_ids: Mapping[LonLat, str], names: Mapping[LonLat, str] | None = None) -> Json:
    """The mission's map as a GeoJSON FeatureCollection in the vocabulary above: tasks (with
    their dependencies on the task named first), no-fly zones, one base per distinct UAV base
    position (ids from `base_ids`), ground stations. `names` labels bases and stations by position."""
    labels = names or {}
    links: dict[str, dict[str, list[str]]] = {t.id: {} for t in mission.tasks}
    for dep in mission.time_dependencies:
        links[dep.a].setdefault(dep.relation.value, []).append(dep.b)
    vehicle_names = {relation: name for name, relation in VEHICLE_RELATION_PROPERTIES.items()}
    for vdep in mission.vehicle_dependencies:
        links[vdep.a].setdefault(vehicle_names[vdep.relation], []).append(vdep.b)
    features: list[Json] = []
    for task in mission.tasks:
        properties: Json = {"role": Role.TASK.value, "id": task.id, "kind": task.kind, "duration_s": task.duration_s,
                            "sensors": list(task.sensors), "multi_uav": task.multi_uav}
        if task.altitude_ft is not None:
            properties["altitude_ft"] = task.altitude_ft
        if task.window_s is not None:
            properties["window_start_s"], properties["window_end_s"] = task.window_s
        properties.update(links[task.id])
        features.append(_feature(properties, _zone_geometry(task.zone.type, task.zone.coordinates)))
    for nfz in mission.no_fly_zones:
        features.append(_feature({"role": Role.NO_FLY_ZONE.value, "id": nfz.id}, _zone_geometry("Polygon", nfz.ring)))
    written: set[LonLat] = set()
    for uav in mission.uavs:
        if uav.base in written:
            continue
        written.add(uav.base)
        properties = {"role": Role.BASE.value, "id": base_ids[uav.base]}
        if uav.base in labels:
            properties["name"] = labels[uav.base]
        features.append(_feature(properties, _zone_geometry("Point", [uav.base])))
    for gcs in mission.ground_stations:
        properties = {"role": Role.GROUND_STATION.value, "id": gcs.id}
        if gcs.position in labels:
            properties["name"] = labels[gcs.position]
        properties.update({"max_uavs": gcs.max_uavs, "uav_types": list(gcs.uav_types), "range_nm": gcs.range_nm,
                           "antenna_ft": gcs.antenna_ft})
        features.append(_feature(properties, _zone_geometry("Point", [gcs.position])))
    return {"type": "FeatureCollection", "features": features}
