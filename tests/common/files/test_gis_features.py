"""Tests of the GeoJSON feature vocabulary (common/files/gis_features.py): what each role's
properties become, how bad values are located, geometry rules, and the way back."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from common.files.gis_features import Role, features_from_dict, mission_features
from common.files.mission_file import load_mission
from common.mission.model import Relation, VehicleRelation

TINY = Path(__file__).resolve().parents[2] / "data" / "tiny.json"


def feature(properties: dict[str, object] | None, geometry: dict[str, object] | None) -> dict[str, object]:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def point(lon: float = -3.7, lat: float = 40.4) -> dict[str, object]:
    return {"type": "Point", "coordinates": [lon, lat]}


SQUARE = {"type": "Polygon", "coordinates": [[[-3.8, 40.2], [-3.7, 40.2], [-3.7, 40.3], [-3.8, 40.3], [-3.8, 40.2]]]}
TASK = {"role": "task", "kind": "photograph", "duration_s": 600, "sensors": ["EOIR"]}


def collection(*features: dict[str, object]) -> dict[str, object]:
    return {"type": "FeatureCollection", "features": list(features)}


def test_form_field_values_are_read_in_the_units_of_their_names() -> None:
    """Strings holding numbers or booleans and comma-separated lists (what geojson.io's table
    and QGIS string fields give) read as the numbers, booleans and lists they spell."""
    found, problems, warnings = features_from_dict(collection(
        feature({"role": "task", "kind": " mapping ", "duration_s": "600", "sensors": "EOIR, SAR", "multi_uav": "yes",
                 "altitude_ft": "-50.5", "window_start_s": 0, "window_end_s": "3600"}, SQUARE),
        feature({"role": "ground_station", "id": 7, "max_uavs": "3", "uav_types": ["MALE", "HALE"], "range_nm": "120.5",
                 "antenna_ft": 0}, point()),
    ))
    assert problems == [] and warnings == []
    task, station = found
    assert task.role is Role.TASK and task.id is None
    assert dict(task.values) == {"kind": "mapping", "duration_s": 600.0, "sensors": ["EOIR", "SAR"], "multi_uav": True,
                                 "altitude_ft": -50.5, "window_start_s": 0.0, "window_end_s": 3600.0}
    assert station.id == "7"
    assert dict(station.values) == {"max_uavs": 3, "uav_types": ["MALE", "HALE"], "range_nm": 120.5, "antenna_ft": 0.0}


def test_null_and_blank_values_mean_not_given() -> None:
    """QGIS writes every column of a layer, null where a feature has no value: a base carrying
    null task columns, and a blank optional value, are neither read nor warned about."""
    found, problems, warnings = features_from_dict(collection(
        feature({"role": "base", "id": "b1", "kind": None, "duration_s": None, "sensors": None, "before": None}, point()),
        feature({**TASK, "altitude_ft": "  ", "window_start_s": None, "window_end_s": None}, point()),
    ))
    assert problems == [] and warnings == []
    assert dict(found[0].values) == {}
    assert "altitude_ft" not in found[1].values


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("duration_s", "ten", 'expected a number of seconds >= 0, got "ten"'),
        ("duration_s", -5, "expected a number of seconds >= 0, got -5"),
        ("duration_s", True, "expected a number of seconds >= 0, got true"),
        ("duration_s", "NaN", 'expected a number of seconds >= 0, got "NaN" (not a finite number)'),
        ("sensors", [], 'expected a list of sensor types (["EOIR", "SAR"] or "EOIR, SAR"), got []'),
        ("sensors", [1.5], 'expected a list of sensor types (["EOIR", "SAR"] or "EOIR, SAR"), got [1.5]'),
        ("multi_uav", "maybe", 'expected true or false, got "maybe"'),
        ("altitude_ft", [1], "expected an altitude in feet, got [1]"),
        ("kind", 3, "expected text (photograph, tracking, mapping...), got 3"),
        ("before", {"t2": 1}, 'expected a list of task ids (["t2", "t3"] or "t2, t3"), got {"t2": 1}'),
    ],
)
def test_a_bad_task_value_is_reported_at_its_property(key: str, value: object, message: str) -> None:
    """Each bad value is one problem at `features[i].properties.<key>` saying what was expected
    and what came; the feature is kept (for id look-ups) but marked unsound."""
    found, problems, _ = features_from_dict(collection(feature({"role": "base"}, point()), feature({**TASK, key: value}, point())))
    assert [str(p) for p in problems] == [f"features[1].properties.{key}: {message}"]
    assert found[1].sound is False and found[0].sound is True


def test_ground_station_bounds() -> None:
    """max_uavs is an integer >= 1 and range_nm strictly positive; a fraction or zero is refused."""
    _, problems, _ = features_from_dict(collection(
        feature({"role": "ground_station", "max_uavs": 1.5, "uav_types": "MALE", "range_nm": 0}, point()),
    ))
    assert [str(p) for p in problems] == [
        "features[0].properties.max_uavs: expected an integer >= 1, got 1.5",
        "features[0].properties.range_nm: expected a distance in NM > 0, got 0",
    ]


def test_missing_role_and_required_properties() -> None:
    """A feature without a role, with an unknown role, or a task without its duration and
    sensors: each a problem naming the property and what it must be."""
    _, problems, _ = features_from_dict(collection(
        feature({"kind": "x"}, point()),
        feature({"role": "waypoint"}, point()),
        feature({"role": "task", "kind": "photograph"}, point()),
    ))
    assert [str(p) for p in problems] == [
        "features[0].properties.role: missing property 'role': expected one of task, no_fly_zone, base, ground_station",
        'features[1].properties.role: expected one of task, no_fly_zone, base, ground_station, got "waypoint"',
        "features[2].properties.duration_s: missing property 'duration_s' of a task: a number of seconds >= 0",
        "features[2].properties.sensors: missing property 'sensors' of a task: "
        'a list of sensor types (["EOIR", "SAR"] or "EOIR, SAR")',
    ]


def test_window_rules() -> None:
    """A window needs its end; an end before the start is refused; an end alone is a window from 0."""
    found, problems, _ = features_from_dict(collection(
        feature({**TASK, "window_start_s": 60}, point()),
        feature({**TASK, "window_start_s": 600, "window_end_s": 60}, point()),
        feature({**TASK, "window_end_s": 60}, point()),
    ))
    assert [str(p) for p in problems] == [
        "features[0].properties.window_end_s: a window needs its latest end too (window_start_s is given)",
        "features[1].properties.window_end_s: the window ends (60 s) before it starts (600 s)",
    ]
    assert found[2].sound and found[2].values["window_end_s"] == 60.0


def test_geometry_rules() -> None:
    """A base must be a Point; a task one Point, LineString or Polygon (a one-part Multi*
    geometry is its part, located at coordinates[0]); several parts are refused for a task and
    split into numbered no-fly zones; a missing geometry is a problem."""
    multi_nfz = {"type": "MultiPolygon", "coordinates": [SQUARE["coordinates"], SQUARE["coordinates"]]}
    found, problems, _ = features_from_dict(collection(
        feature({"role": "base"}, SQUARE),
        feature(TASK, {"type": "MultiPoint", "coordinates": [[-3.7, 40.4]]}),
        feature(TASK, {"type": "MultiPoint", "coordinates": [[-3.7, 40.4], [-3.6, 40.4]]}),
        feature({"role": "no_fly_zone", "id": "z"}, multi_nfz),
        feature({"role": "ground_station", "max_uavs": 1, "uav_types": "MALE", "range_nm": 50}, None),
        feature(TASK, {"type": "GeometryCollection", "geometries": []}),
    ))
    assert [str(p) for p in problems] == [
        "features[0].geometry: a base is a Point, got a Polygon",
        "features[2].geometry: a task is one Point, LineString or Polygon, got a MultiPoint of 2 parts",
        "features[4].geometry: missing geometry: a ground_station is a Point",
        "features[5].geometry: a task is a Point, LineString or Polygon, got a GeometryCollection",
    ]
    one_part = found[1]
    assert one_part.sound and one_part.geometry == {"type": "Point", "coordinates": [-3.7, 40.4]}
    assert one_part.coordinates_path == ("features", 1, "geometry", "coordinates", 0)
    parts = [f for f in found if f.index == 3]
    assert [(p.id, p.part, p.geometry) for p in parts] == [("z_1", 0, SQUARE), ("z_2", 1, SQUARE)]


def test_altitudes_in_coordinates_are_dropped_with_a_warning() -> None:
    """[lon, lat, z] positions (QGIS layers with Z) keep lon and lat; the drop is warned about."""
    found, problems, warnings = features_from_dict(collection(
        feature(TASK, {"type": "LineString", "coordinates": [[-3.7, 40.4, 1000.0], [-3.6, 40.5, 1200.0]]}),
    ))
    assert problems == []
    assert found[0].geometry == {"type": "LineString", "coordinates": [[-3.7, 40.4], [-3.6, 40.5]]}
    assert [str(w) for w in warnings] == [
        "features[0].geometry: third coordinates (altitudes) are ignored; altitude comes from the task's altitude_ft"
    ]


def test_unknown_and_misplaced_properties_are_warned_display_ones_are_not() -> None:
    """A typo (`duraton_s`) and a property of another role are warned and ignored; geojson.io's
    styling and `name`, `description` are neither read nor warned about."""
    _, problems, warnings = features_from_dict(collection(
        feature({**TASK, "duraton_s": 5, "max_uavs": 2, "stroke": "#555555", "name": "bridge", "description": "x"}, point()),
    ))
    assert problems == []
    assert [str(w) for w in warnings] == [
        "features[0].properties.duraton_s: unknown property; ignored (docs/GIS.md lists the vocabulary)",
        "features[0].properties.max_uavs: not a property of a task; ignored",
    ]


def test_no_fly_zone_altitude_band_is_read_checked_and_ignored() -> None:
    """floor_ft and ceiling_ft are read (a ceiling under the floor is refused) and then warned
    about: the model's no-fly zones have no altitude band."""
    found, problems, warnings = features_from_dict(collection(
        feature({"role": "no_fly_zone", "floor_ft": 0, "ceiling_ft": "5000"}, SQUARE),
        feature({"role": "no_fly_zone", "floor_ft": 5000, "ceiling_ft": 100}, SQUARE),
    ))
    assert dict(found[0].values) == {"floor_ft": 0.0, "ceiling_ft": 5000.0}
    assert [str(p) for p in problems] == ["features[1].properties.ceiling_ft: the ceiling (100 ft) must be above the floor (5000 ft)"]
    assert "read and ignored" in str(warnings[0]) and warnings[0].path == "features[0].properties"


def test_dependencies_are_links_named_by_the_relation() -> None:
    """On task a, `before: [b]` is a before b, `after: [c]` is c before a, and `same_uav`,
    `different_uav` are vehicle dependencies; each link remembers its property and index."""
    found, problems, _ = features_from_dict(collection(
        feature({**TASK, "id": "a", "before": "b, c", "after": ["d"], "during": ["e"], "same_uav": ["b"],
                 "different_uav": "c"}, point()),
    ))
    assert problems == []
    links = [(link.relation, link.target, link.prop, link.index, link.reverse) for link in found[0].links]
    assert links == [
        (Relation.BEFORE, "b", "before", 0, False),
        (Relation.BEFORE, "c", "before", 1, False),
        (Relation.DURING, "e", "during", 0, False),
        (Relation.BEFORE, "d", "after", 0, True),
        (VehicleRelation.SAME, "b", "same_uav", 0, False),
        (VehicleRelation.DIFFERENT, "c", "different_uav", 0, False),
    ]


def test_not_a_feature_collection() -> None:
    """A lone Feature, a non-Feature item and a non-object properties member are refused by path."""
    assert [str(p) for p in features_from_dict(feature(TASK, point()))[1]][0].startswith("expected a GeoJSON FeatureCollection")
    _, problems, _ = features_from_dict(collection({"type": "Point"}, {"type": "Feature", "properties": [1], "geometry": None}))
    assert [p.path for p in problems] == ["features[0]", "features[1].properties"]


def test_a_crs_member_naming_utm_is_reprojected() -> None:
    """A collection saved by QGIS in EPSG:32630 (UTM 30N, metres) reads as [lon, lat]: easting
    500 000 m is the zone's central meridian, 3 deg W, and northing 4 427 757.22 m is 0.9996 x
    the WGS 84 meridian arc to 40 deg N (4 429 529.03 m), so the point is (-3, 40)."""
    data = collection(feature({"role": "base"}, {"type": "Point", "coordinates": [500000.0, 4427757.22]}))
    data["crs"] = {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32630"}}
    found, problems, warnings = features_from_dict(data)
    assert problems == []
    lon, lat = found[0].geometry["coordinates"]  # type: ignore[index]
    assert math.isclose(lon, -3.0, abs_tol=1e-7) and math.isclose(lat, 40.0, abs_tol=1e-7)
    assert "reprojected" in str(warnings[0])
    data["crs"] = {"type": "name", "properties": {"name": "urn:ogc:def:crs:OGC:1.3:CRS84"}}
    assert features_from_dict(data)[0][0].geometry == {"type": "Point", "coordinates": [500000.0, 4427757.22]}
    data["crs"] = {"type": "name", "properties": {"name": "EPSG:999999"}}
    assert [p.path for p in features_from_dict(data)[1]] == ["crs.properties.name"]


def test_mission_features_read_back_as_the_mission() -> None:
    """Writing tiny.json's map and reading it again gives its tasks' values and geometries, its
    dependencies on the task named first, one base per distinct base position, and its GCS."""
    mission = load_mission(TINY)
    base_ids = {u.base: f"b{k + 1}" for k, u in enumerate(mission.uavs)}
    found, problems, warnings = features_from_dict(mission_features(mission, base_ids, {mission.uavs[0].base: "Getafe"}))
    assert problems == [] and warnings == []
    tasks = [f for f in found if f.role is Role.TASK]
    assert [f.id for f in tasks] == list(mission.task_ids)
    for read, task in zip(tasks, mission.tasks):
        assert read.values["duration_s"] == task.duration_s and read.values["sensors"] == list(task.sensors)
        assert read.values.get("multi_uav") == task.multi_uav
        assert read.values.get("altitude_ft") == task.altitude_ft
    dependency = mission.time_dependencies[0]
    source = next(f for f in tasks if f.id == dependency.a)
    assert [(link.relation, link.target) for link in source.links] == [(dependency.relation, dependency.b)]
    bases = [f for f in found if f.role is Role.BASE]
    assert [(b.id, b.name, tuple(b.geometry["coordinates"])) for b in bases] == [  # type: ignore[index]
        ("b1", "Getafe", mission.uavs[0].base), ("b2", None, mission.uavs[1].base)
    ]
    (station,) = [f for f in found if f.role is Role.GROUND_STATION]
    gcs = mission.ground_stations[0]
    assert (station.id, station.values["max_uavs"], station.values["range_nm"]) == (gcs.id, gcs.max_uavs, gcs.range_nm)
