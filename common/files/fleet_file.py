"""The fleet file (`wrnsga-fleet/1`, docs/GIS.md): the UAVs of a mission built from GIS features,
the part of a mission a map does not hold.

A fleet lists groups of UAVs: a type named from a catalog (`UavSpec` by name) or given with its
full figures as in the mission format, a count or the UAVs' ids, and the base they fly from, named
by a base feature's id or name. It also carries the mission's name and settings. Figures are
checked by the mission's own validation once the mission is assembled (`common.files.gis_mission`);
this module checks what is the fleet's own (types, counts, ids, sensor names).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from common.errors import Problem
from common.files.json_checks import json_path, non_finite_problems, read_json, schema_problems
from common.files.mission_file import settings_to_dict
from common.mission.model import ClimbProfile, CruiseProfile, LonLat, Mission, Profiles, Sensor, Uav

__all__ = [
    "FLEET_FORMAT",
    "SPEC_FIELDS",
    "UavSpec",
    "FleetUav",
    "Fleet",
    "fleet_from_dict",
    "load_fleet",
    "fleet_to_dict",
]

FLEET_FORMAT = "wrnsga-fleet/1"
# A UAV's figures, as the mission format names them: everything but its id, type and base.
SPEC_FIELDS = ("fuel_kg", "cost_per_h", "max_flight_time_h", "range_nm", "max_altitude_ft", "sensors", "profiles")

Json = dict[str, object]


@dataclass(frozen=True, slots=True)
class UavSpec:
    """A UAV type's figures (units as in `Uav`: kg, cost units/h, h, NM, ft): a `Uav` without
    its id and base. `sensors` are those the type may carry; a fleet may pick some by name."""

    type: str
    fuel_kg: float
    cost_per_h: float
    max_flight_time_h: float
    range_nm: float
    max_altitude_ft: float
    sensors: tuple[Sensor, ...]
    profiles: Profiles

    @classmethod
    def of(cls, uav: Uav) -> "UavSpec":
        return cls(uav.type, uav.fuel_kg, uav.cost_per_h, uav.max_flight_time_h, uav.range_nm,
                   uav.max_altitude_ft, uav.sensors, uav.profiles)

    def fields(self) -> Json:
        """The `SPEC_FIELDS` as a mission file writes them."""
        return {
            "fuel_kg": self.fuel_kg,
            "cost_per_h": self.cost_per_h,
            "max_flight_time_h": self.max_flight_time_h,
            "range_nm": self.range_nm,
            "max_altitude_ft": self.max_altitude_ft,
            "sensors": [_sensor_dict(s) for s in self.sensors],
            "profiles": _profiles_dict(self.profiles),
        }

    def sensor(self, sensor_type: str) -> Sensor | None:
        return next((s for s in self.sensors if s.type == sensor_type), None)


def _sensor_dict(sensor: Sensor) -> Json:
    return {"type": sensor.type, "fuel_kg_h": sensor.fuel_kg_h, "cost_per_h": sensor.cost_per_h}


def _profiles_dict(profiles: Profiles) -> Json:
    def climb(c: ClimbProfile) -> Json:
        return {"speed_kn": c.speed_kn, "rate_ft_min": c.rate_ft_min, "fuel_kg_h": c.fuel_kg_h}

    def cruise(c: CruiseProfile) -> Json:
        return {"speed_kn": c.speed_kn, "altitude_ft": c.altitude_ft, "fuel_kg_h": c.fuel_kg_h}

    return {
        "climb": climb(profiles.climb),
        "descent": climb(profiles.descent),
        "min_consumption": cruise(profiles.min_consumption),
        "max_speed": cruise(profiles.max_speed),
    }


@dataclass(frozen=True, slots=True)
class FleetUav:
    """One UAV the fleet asks for. `document` is its mission-format `uavs[]` entry without the
    base; `base` names a base feature (id or name); `group` is its entry in the fleet's `uavs[]`,
    and `given` the figures that entry wrote (the rest came from the catalog)."""

    document: Json
    base: str
    group: int
    given: frozenset[str]


@dataclass(frozen=True, slots=True)
class Fleet:
    """A read fleet: the mission's name and settings when given, its UAVs in file order, and the
    base every group names, (group index, base), sound groups or not (to check them all)."""

    name: str | None
    settings: Json | None
    uavs: tuple[FleetUav, ...]
    bases: tuple[tuple[int, str], ...] = ()


def _catalog_names(catalog: Mapping[str, UavSpec]) -> str:
    return ", ".join(sorted(catalog)) or "none"


def _group_sensors(group: Mapping[str, object], spec: UavSpec | None, where: list[str | int]
                   ) -> tuple[list[Json] | None, list[Problem]]:
    """The group's `sensors` as mission-format objects: names pick the catalog type's figures."""
    sensors = group.get("sensors")
    if not isinstance(sensors, list):
        return None, []
    out: list[Json] = []
    problems: list[Problem] = []
    for j, item in enumerate(sensors):
        here = json_path([*where, "sensors", j])
        if isinstance(item, dict):
            out.append(dict(item))
        elif isinstance(item, str):
            if spec is None:
                problems.append(Problem(here, f"sensor '{item}' is named, but type '{group.get('type')}' is not in the "
                                              "catalog: give {type, fuel_kg_h, cost_per_h}"))
                continue
            known = spec.sensor(item)
            if known is None:
                carried = ", ".join(s.type for s in spec.sensors) or "none"
                problems.append(Problem(here, f"type '{spec.type}' carries no sensor '{item}' in the catalog ({carried}); "
                                              "give {type, fuel_kg_h, cost_per_h} to add one"))
                continue
            out.append(_sensor_dict(known))
    return out, problems


def _group_uavs(e: int, group: Mapping[str, object], catalog: Mapping[str, UavSpec]
                ) -> tuple[list[tuple[str | None, Json]], list[Problem]]:
    """(id or None, mission-format entry without base) for each UAV of group `e`, and problems."""
    where: list[str | int] = ["uavs", e]
    type_name = group.get("type")
    base = group.get("base")
    if not isinstance(type_name, str) or not type_name or not isinstance(base, str) or not base:
        return [], []  # the schema has said so
    spec = catalog.get(type_name)
    problems: list[Problem] = []
    given = {key for key in SPEC_FIELDS if key in group}
    if spec is None:
        missing = [key for key in SPEC_FIELDS if key not in given]
        if missing:
            problems.append(Problem(json_path(where), f"type '{type_name}' is not in the catalog ({_catalog_names(catalog)}): "
                                                      f"give its full figures (missing: {', '.join(missing)})"))
    fields: Json = spec.fields() if spec is not None else {}
    fields.update({key: group[key] for key in given if key != "sensors"})
    sensors, sensor_problems = _group_sensors(group, spec, where)
    problems += sensor_problems
    if sensors is not None:
        fields["sensors"] = sensors
    count = group.get("count")
    ids = group.get("ids")
    id_list = [i for i in ids if isinstance(i, str)] if isinstance(ids, list) else None
    if isinstance(count, int) and not isinstance(count, bool) and id_list is not None and len(id_list) != count:
        problems.append(Problem(json_path([*where, "ids"]), f"{len(id_list)} ids for a count of {count}"))
    if problems:
        return [], problems
    n = len(id_list) if id_list is not None else (count if isinstance(count, int) and count >= 1 else 1)
    names: list[str | None] = list(id_list) if id_list is not None else [None] * n
    return [(name, {"type": type_name, **fields}) for name in names], []


def fleet_from_dict(data: object, catalog: Mapping[str, UavSpec]) -> tuple[Fleet, list[Problem]]:
    """Read a parsed fleet document: (the fleet of every sound group, problems by JSON path).

    UAVs without ids get `u1`, `u2`, ... in fleet order, skipping ids the file gives; an id
    given twice is a problem.
    """
    if not isinstance(data, dict):
        return Fleet(None, None, ()), [Problem("", "expected a JSON object at the top level")]
    problems = non_finite_problems(data)
    found, _ = schema_problems("fleet.schema.json", data)
    problems += found
    groups = data.get("uavs")
    drafts: list[tuple[int, str | None, Json]] = []
    for e, group in enumerate(groups if isinstance(groups, list) else []):
        if isinstance(group, dict):
            group_uavs, group_problems = _group_uavs(e, group, catalog)
            problems += group_problems
            drafts += [(e, name, doc) for name, doc in group_uavs]
    first_group: dict[str, int] = {}
    for e, name, _ in drafts:
        if name is None:
            continue
        if name in first_group and first_group[name] != e:
            problems.append(Problem(json_path(["uavs", e, "ids"]), f"duplicate UAV id '{name}' (also uavs[{first_group[name]}])"))
        first_group.setdefault(name, e)
    taken = set(first_group)
    generated = 0
    uavs: list[FleetUav] = []
    for e, name, doc in drafts:
        if name is None:
            generated += 1
            while f"u{generated}" in taken:
                generated += 1
            name = f"u{generated}"
        group = groups[e]  # type: ignore[index]
        assert isinstance(group, dict)
        given = frozenset(key for key in SPEC_FIELDS if key in group)
        uavs.append(FleetUav({"id": name, **doc}, str(group["base"]), e, given))
    name = data.get("name")
    settings = data.get("settings")
    bases = tuple((e, g["base"]) for e, g in enumerate(groups if isinstance(groups, list) else [])
                  if isinstance(g, dict) and isinstance(g.get("base"), str) and g["base"])
    return Fleet(name if isinstance(name, str) else None, dict(settings) if isinstance(settings, dict) else None,
                 tuple(uavs), bases), problems


def load_fleet(path: str | Path, catalog: Mapping[str, UavSpec]) -> tuple[Fleet, list[Problem]]:
    """Read and check a fleet file; problems are located inside it (empty path: the file)."""
    data, problems = read_json(path)
    if problems:
        return Fleet(None, None, ()), problems
    return fleet_from_dict(data, catalog)


# ----------------------------------------------------------------------------- writing


def _group_entry(uav: Uav, base_id: str, catalog: Mapping[str, UavSpec]) -> Json:
    """A fleet group for one UAV: a catalog type with only the figures that differ from the
    catalog (sensors by name when the catalog's figures are theirs), or the full figures."""
    entry: Json = {"type": uav.type, "base": base_id}
    spec = UavSpec.of(uav)
    known = catalog.get(uav.type)
    if known is None:
        entry.update(spec.fields())
        return entry
    mine, theirs = spec.fields(), known.fields()
    for key in SPEC_FIELDS:
        if key != "sensors" and mine[key] != theirs[key]:
            entry[key] = mine[key]
    if all(known.sensor(s.type) == s for s in uav.sensors):
        if [s.type for s in uav.sensors] != [s.type for s in known.sensors]:
            entry["sensors"] = [s.type for s in uav.sensors]
    else:
        entry["sensors"] = mine["sensors"]
    return entry


def fleet_to_dict(mission: Mission, catalog: Mapping[str, UavSpec], base_ids: Mapping[LonLat, str]) -> Json:
    """The mission's fleet as a `wrnsga-fleet/1` document: consecutive UAVs that differ only by
    id form one group with their `ids`; `base_ids` names the base feature of each base position.
    The name and every setting are written, so that building it again gives the same mission."""
    groups: list[Json] = []
    for uav in mission.uavs:
        entry = _group_entry(uav, base_ids[uav.base], catalog)
        last = groups[-1] if groups else None
        if last is not None and {k: v for k, v in last.items() if k not in ("count", "ids")} == entry:
            ids = last["ids"]
            assert isinstance(ids, list)
            ids.append(uav.id)
            last["count"] = len(ids)
        else:
            groups.append({**entry, "count": 1, "ids": [uav.id]})
    return {
        "format": FLEET_FORMAT,
        "name": mission.name,
        "uavs": groups,
        "settings": settings_to_dict(mission.settings),
    }

