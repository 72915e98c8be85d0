"""Tests of missions built from GIS files and exported to them (common/files/gis_mission.py):
the round trip of every bundled dataset, a geojson.io drawing, and bad input located in the
file it came from."""
from __future__ import annotations

import json
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.transform import Affine
from rasterio.warp import Resampling, calculate_default_transform, reproject

from common.errors import MissionBuildError
from common.files import (
    FEATURES_FILE,
    FLEET_FILE,
    TERRAIN_FILE,
    build_mission,
    export_mission,
    load_mission,
    load_plan,
)
from common.fitness.evaluator import OBJECTIVES, Fitness
from common.mission.model import Mission
from missions.catalog import site_names, uav_specs

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "tests" / "data" / "gis"
CATALOG = uav_specs()
DATASETS = list(range(1, 17))


def dataset(n: int) -> tuple[Path, Path]:
    return ROOT / "missions" / f"dataset-{n:02d}.json", ROOT / "missions" / f"dataset-{n:02d}.plan.json"


def same_but_dependency_order(a: Mission, b: Mission) -> bool:
    """Equal missions, dependencies compared as multisets (a map keeps no order between them)."""
    return (replace(a, time_dependencies=(), vehicle_dependencies=()) == replace(b, time_dependencies=(), vehicle_dependencies=())
            and Counter(a.time_dependencies) == Counter(b.time_dependencies)
            and Counter(a.vehicle_dependencies) == Counter(b.vehicle_dependencies))


def round_trip(mission: Mission, folder: Path) -> Mission:
    written = export_mission(mission, folder, CATALOG, site_names())
    dem = folder / TERRAIN_FILE if folder / TERRAIN_FILE in written else None
    built = build_mission([folder / FEATURES_FILE], folder / FLEET_FILE, CATALOG, dem)
    assert [str(w) for w in built.warnings] == []
    return built.mission


@pytest.mark.parametrize("n", DATASETS)
def test_every_bundled_dataset_comes_back_from_its_gis_files(n: int, tmp_path: Path) -> None:
    """Exported and built again, dataset n is the same mission (terrain included, up to the
    order of its dependencies), and its bundled plan has the same validity, the same violations
    and objectives within 1 % (measured: identical, the DEM's lattice is the mission's grid)."""
    mission_path, plan_path = dataset(n)
    original = load_mission(mission_path)
    rebuilt = round_trip(original, tmp_path)
    assert same_but_dependency_order(original, rebuilt)
    before = Fitness.of(original).evaluate(load_plan(original, plan_path))
    after = Fitness.of(rebuilt).evaluate(load_plan(rebuilt, plan_path))
    assert bool(after.valid[0]) == bool(before.valid[0]) is True
    np.testing.assert_array_equal(after.violations, before.violations)
    relative = np.abs(after.objectives[0] - before.objectives[0]) / np.abs(before.objectives[0])
    assert relative.max() <= 0.01, dict(zip(OBJECTIVES, relative))


def test_a_dataset_through_a_utm_dem_stays_valid_and_close(tmp_path: Path) -> None:
    """Dataset 4's terrain warped to UTM 30N at 1 km (bilinear) and built back through
    reprojection: the plan stays valid and every objective but risk is within 1 % (risk counts
    samples near the ground or out of sight, which twice-resampled ridges move: measured 0 %
    for dataset 4 at 1 km, up to 6.7 % on other datasets; docs/GIS.md, "The round trip")."""
    mission_path, plan_path = dataset(4)
    original = load_mission(mission_path)
    export_mission(original, tmp_path, CATALOG)
    with rasterio.open(tmp_path / TERRAIN_FILE) as source:
        to_utm, width, height = calculate_default_transform(source.crs, "EPSG:32630", source.width, source.height,
                                                            *source.bounds, resolution=1000.0)
        grid = np.full((height, width), -9999.0, dtype=np.float32)
        reproject(source.read(1), grid, src_transform=source.transform, src_crs=source.crs, dst_transform=to_utm,
                  dst_crs="EPSG:32630", dst_nodata=-9999.0, resampling=Resampling.bilinear)
    with rasterio.open(tmp_path / "utm.tif", "w", driver="GTiff", width=width, height=height, count=1, dtype="float32",
                       crs="EPSG:32630", transform=to_utm, nodata=-9999.0) as target:
        target.write(grid, 1)
        target.units = ("ft",)
    built = build_mission([tmp_path / FEATURES_FILE], tmp_path / FLEET_FILE, CATALOG, tmp_path / "utm.tif")
    assert built.mission.terrain is not None
    before = Fitness.of(original).evaluate(load_plan(original, plan_path))
    after = Fitness.of(built.mission).evaluate(load_plan(built.mission, plan_path))
    assert bool(after.valid[0])
    relative = np.abs(after.objectives[0] - before.objectives[0]) / np.abs(before.objectives[0])
    not_risk = [i for i, name in enumerate(OBJECTIVES) if name != "risk_pct"]
    assert relative[not_risk].max() <= 0.01


def test_a_geojson_io_drawing_builds() -> None:
    """geojson.io writes no ids and every value its table holds as typed (here strings for
    numbers, lists and booleans): ids are given by role and place (t1..t3, nfz1, g1; UAVs u1..u3),
    the base is found by its name, values read as what they spell, and no terrain."""
    built = build_mission([DATA / "geojson_io.geojson"], DATA / "geojson_io.fleet.json", CATALOG)
    mission = built.mission
    assert mission.name == "drawn in geojson.io"
    assert mission.task_ids == ("t1", "t2", "t3") and mission.gcs_ids == ("g1",)
    assert [n.id for n in mission.no_fly_zones] == ["nfz1"]
    assert mission.uav_ids == ("u1", "u2", "u3")
    assert {u.base for u in mission.uavs} == {(-3.723, 40.294)}
    t1, t2, t3 = mission.tasks
    assert (t1.duration_s, t1.sensors, t1.zone.type) == (600.0, ("EOIR",), "Point")
    assert (t2.sensors, t2.multi_uav, t2.zone.type) == (("EOIR", "MPR"), True, "LineString")
    assert (t3.window_s, t3.zone.type) == ((0.0, 14400.0), "Polygon")
    (gcs,) = mission.ground_stations
    assert (gcs.max_uavs, gcs.uav_types, gcs.range_nm, gcs.antenna_ft) == (3, ("MALE", "URAV"), 120.0, 30.0)
    assert [u.sensors for u in mission.uavs][2] == CATALOG["URAV"].sensors[:1]
    assert mission.terrain is None and built.terrain_unit == ""


def write(path: Path, document: object) -> Path:
    path.write_text(json.dumps(document))
    return path


def feature(properties: dict[str, object], geometry: dict[str, object] | None) -> dict[str, object]:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def pt(lon: float, lat: float) -> dict[str, object]:
    return {"type": "Point", "coordinates": [lon, lat]}


def box(west: float, south: float, east: float, north: float) -> dict[str, object]:
    return {"type": "Polygon", "coordinates": [[[west, south], [east, south], [east, north], [west, north], [west, south]]]}


BASE = feature({"role": "base", "id": "getafe"}, pt(-3.723, 40.294))
GCS = feature({"role": "ground_station", "id": "g1", "max_uavs": 2, "uav_types": ["MALE"], "range_nm": 150}, pt(-3.71, 40.305))
TASK = {"role": "task", "kind": "photograph", "duration_s": 600, "sensors": ["EOIR"]}
FLEET = {"format": "wrnsga-fleet/1", "uavs": [{"type": "MALE", "base": "getafe", "count": 2}]}


def build(tmp_path: Path, features: list[dict[str, object]], fleet: dict[str, object] | None = None) -> Mission:
    path = write(tmp_path / "features.geojson", {"type": "FeatureCollection", "features": features})
    return build_mission([path], write(tmp_path / "fleet.json", fleet or FLEET), CATALOG).mission


def problems_of(tmp_path: Path, features: list[dict[str, object]], fleet: dict[str, object] | None = None) -> list[str]:
    with pytest.raises(MissionBuildError) as raised:
        build(tmp_path, features, fleet)
    return [str(p) for p in raised.value.problems]


def test_every_problem_of_every_file_is_reported_at_once(tmp_path: Path) -> None:
    """Bad values, an unknown dependency, a polygon the mission's validation refuses and a fleet
    group naming an unknown base: all reported together, each with its file, feature index and
    property (or fleet path)."""
    features = [
        BASE,
        GCS,
        feature({**TASK, "duration_s": "ten"}, pt(-3.9, 40.5)),
        feature({**TASK, "id": "t2", "after": ["t9"]}, pt(-3.5, 40.6)),
        feature({**TASK, "id": "t3"}, {"type": "Polygon", "coordinates": [[[-3.5, 40.5], [-3.4, 40.5], [-3.4, 40.6], [-3.5, 40.6]]]}),
    ]
    fleet = {"format": "wrnsga-fleet/1", "uavs": [{"type": "MALE", "base": "getafe"}, {"type": "HALE", "base": "Barajas"}]}
    found = problems_of(tmp_path, features, fleet)
    f, g = tmp_path / "features.geojson", tmp_path / "fleet.json"
    assert found == [
        f"{f}: features[2] (task 't1').properties.duration_s: expected a number of seconds >= 0, got \"ten\"",
        f"{g}: uavs[1].base: unknown base 'Barajas': expected the id or name of a base feature (bases: getafe)",
        f"{f}: features[3] (task 't2').properties.after[0]: unknown task 't9'",
        f"{f}: features[4] (task 't3').geometry: polygon ring is not closed: first position [-3.5, 40.5] differs from last [-3.5, 40.6]",
    ]


def test_the_missions_positional_checks_are_located_on_the_features(tmp_path: Path) -> None:
    """A base, a ground station and a task inside a no-fly zone grown by its margin are the
    mission validation's findings, reported on each feature's geometry (the base once, though
    two UAVs fly from it)."""
    features = [BASE, GCS, feature(TASK, pt(-3.9, 40.5)), feature({"role": "no_fly_zone", "id": "z"}, box(-3.95, 40.25, -3.70, 40.55))]
    assert problems_of(tmp_path, features) == [
        f"{tmp_path / 'features.geojson'}: features[0] (base 'getafe').geometry: the base is inside no-fly zone 'z' grown by its 0.5 NM margin",
        f"{tmp_path / 'features.geojson'}: features[1] (ground station 'g1').geometry: the ground station is inside no-fly zone 'z' grown by its "
        "0.5 NM margin",
        f"{tmp_path / 'features.geojson'}: features[2] (task 't1').geometry: the point is inside no-fly zone 'z' grown by its 0.5 NM margin",
    ]


def test_figures_the_mission_refuses_are_located_in_the_fleet(tmp_path: Path) -> None:
    """A figure written in a fleet group that the mission schema refuses (negative fuel) and a
    setting out of bounds are reported at the fleet's own paths, once per group."""
    fleet = {"format": "wrnsga-fleet/1", "uavs": [{"type": "MALE", "base": "getafe", "count": 3, "fuel_kg": -1}],
             "settings": {"sample_s": 0}}
    assert problems_of(tmp_path, [BASE, GCS, feature(TASK, pt(-3.9, 40.5))], fleet) == [
        f"{tmp_path / 'fleet.json'}: settings.sample_s: must be greater than 0, got 0",
        f"{tmp_path / 'fleet.json'}: uavs[0].fuel_kg: must be greater than 0, got -1",
    ]


def test_ids_bases_and_missing_roles(tmp_path: Path) -> None:
    """An id twice within a role, a base name two bases share, and a map without any task or
    ground station are problems."""
    twice = [BASE, GCS, feature({**TASK, "id": "a"}, pt(-3.9, 40.5)), feature({**TASK, "id": "a"}, pt(-3.8, 40.5))]
    assert problems_of(tmp_path, twice) == [
        f"{tmp_path / 'features.geojson'}: features[3] (task 'a').properties.id: duplicate task id 'a' "
        f"(also {tmp_path / 'features.geojson'}: features[2])"
    ]
    shared = [feature({"role": "base", "name": "Getafe"}, pt(-3.72, 40.29)), feature({"role": "base", "name": "Getafe"}, pt(-3.73, 40.30)),
              GCS, feature(TASK, pt(-3.9, 40.5))]
    fleet = {"format": "wrnsga-fleet/1", "uavs": [{"type": "MALE", "base": "Getafe"}]}
    assert problems_of(tmp_path, shared, fleet) == [
        f"{tmp_path / 'fleet.json'}: uavs[0].base: base name 'Getafe' names 2 base features (features[0], features[1]): use an id"
    ]
    assert problems_of(tmp_path, [BASE]) == [
        f"{tmp_path / 'features.geojson'}: features: no feature with role 'task': a mission needs at least one task",
        f"{tmp_path / 'features.geojson'}: features: no feature with role 'ground_station': a mission needs at least one "
        "ground station",
    ]


def test_dependencies_from_relation_properties(tmp_path: Path) -> None:
    """`before` on a, `after` on c naming b, and `same_uav` declared from both sides: two time
    dependencies and one vehicle dependency (the mirror is warned about, not counted twice)."""
    features = [BASE, GCS,
                feature({**TASK, "id": "a", "before": "b", "same_uav": ["b"]}, pt(-3.9, 40.5)),
                feature({**TASK, "id": "b", "same_uav": ["a"]}, pt(-3.8, 40.5)),
                feature({**TASK, "id": "c", "after": ["b"]}, pt(-3.6, 40.5))]
    path = write(tmp_path / "features.geojson", {"type": "FeatureCollection", "features": features})
    built = build_mission([path], write(tmp_path / "fleet.json", FLEET), CATALOG)
    mission = built.mission
    assert [(d.a, d.relation.value, d.b) for d in mission.time_dependencies] == [("a", "before", "b"), ("b", "before", "c")]
    assert [(d.a, d.relation.value, d.b) for d in mission.vehicle_dependencies] == [("a", "same", "b")]
    assert [str(w) for w in built.warnings] == [
        f"{path}: features[3] (task 'b').properties.same_uav[0]: the same dependency is declared at features[2].properties.same_uav[0]; counted once"
    ]


def test_several_feature_files_make_one_mission(tmp_path: Path) -> None:
    """Points in one file and polygons in another (one QGIS layer each) build the mission one
    file holding them all builds, in file order."""
    points = [BASE, GCS, feature({**TASK, "id": "p"}, pt(-3.9, 40.5))]
    polygons = [feature({**TASK, "id": "q", "kind": "mapping"}, box(-3.6, 40.1, -3.5, 40.2))]
    fleet = write(tmp_path / "fleet.json", FLEET)
    one = build_mission([write(tmp_path / "all.geojson", {"type": "FeatureCollection", "features": points + polygons})], fleet, CATALOG)
    two = build_mission([write(tmp_path / "points.geojson", {"type": "FeatureCollection", "features": points}),
                         write(tmp_path / "polygons.geojson", {"type": "FeatureCollection", "features": polygons})], fleet, CATALOG)
    assert replace(one.mission, name="") == replace(two.mission, name="")
    assert two.mission.task_ids == ("p", "q")


def test_a_dem_in_feet_and_the_same_in_metres(tmp_path: Path) -> None:
    """Built with a DEM whose band says `ft` the terrain holds its values; with no unit the same
    values are metres, 3.28084 times as many feet."""
    grid = np.full((40, 40), 1000.0, dtype=np.float32)
    profile = {"driver": "GTiff", "width": 40, "height": 40, "count": 1, "dtype": "float32", "crs": "EPSG:4326",
               "transform": Affine(0.05, 0.0, -4.8, 0.0, -0.05, 41.4)}
    for name, unit in (("feet.tif", "ft"), ("metres.tif", None)):
        with rasterio.open(tmp_path / name, "w", **profile) as target:
            target.write(grid, 1)
            if unit:
                target.units = (unit,)
    features = write(tmp_path / "features.geojson", {"type": "FeatureCollection", "features": [BASE, GCS, feature(TASK, pt(-3.9, 40.5))]})
    fleet = write(tmp_path / "fleet.json", FLEET)
    feet = build_mission([features], fleet, CATALOG, tmp_path / "feet.tif")
    metres = build_mission([features], fleet, CATALOG, tmp_path / "metres.tif")
    assert feet.mission.terrain is not None and metres.mission.terrain is not None
    assert np.all(feet.mission.terrain.elevation_ft == 1000.0)
    assert np.all(metres.mission.terrain.elevation_ft == 3280.84)
    assert metres.terrain_unit == "m (no unit in the file)"


def test_the_example_of_docs_gis_md_builds(tmp_path: Path) -> None:
    """The first two JSON blocks of docs/GIS.md, the example map and fleet, build a mission
    with the tasks, dependencies and UAVs the page describes, without warnings."""
    text = (ROOT / "docs" / "GIS.md").read_text(encoding="utf-8")
    blocks = [block.split("```", 1)[0] for block in text.split("```json\n")[1:3]]
    features = write(tmp_path / "features.geojson", json.loads(blocks[0]))
    fleet = write(tmp_path / "fleet.json", json.loads(blocks[1]))
    built = build_mission([features], fleet, CATALOG)
    assert [str(w) for w in built.warnings] == []
    mission = built.mission
    assert mission.task_ids == ("bridge", "road", "fields") and mission.uav_ids == ("u1", "u2", "q1")
    assert [(d.a, d.relation.value, d.b) for d in mission.time_dependencies] == [("bridge", "before", "road")]
    assert [(d.a, d.relation.value, d.b) for d in mission.vehicle_dependencies] == [("fields", "different", "road")]
    assert [s.type for s in mission.uavs[0].sensors] == ["EOIR", "MPR"] and mission.uavs[2].type == "Quad"


def as_qgis_saves(collection: dict[str, object], layer: str) -> dict[str, object]:
    """A FeatureCollection the way QGIS (OGR's GeoJSON driver) saves a layer: every column on
    every feature, null where the feature has no value, polygons promoted to one-part
    MultiPolygons (a multi-polygon layer), and the `name` and legacy `crs` members."""
    features = collection["features"]
    assert isinstance(features, list)
    columns: dict[str, None] = {}
    for item in features:
        columns.update(dict.fromkeys(item["properties"]))
    saved = []
    for item in features:
        geometry = item["geometry"]
        if geometry["type"] == "Polygon":
            geometry = {"type": "MultiPolygon", "coordinates": [geometry["coordinates"]]}
        saved.append({"type": "Feature", "properties": {c: item["properties"].get(c) for c in columns}, "geometry": geometry})
    return {"type": "FeatureCollection", "name": layer,
            "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:OGC:1.3:CRS84"}}, "features": saved}


@pytest.mark.parametrize("n", [4, 16])
def test_features_as_qgis_saves_them_build_the_same_mission(n: int, tmp_path: Path) -> None:
    """Dataset n's exported features, saved as QGIS saves a layer, build the same mission as
    the export itself (up to dependency order), without warnings."""
    original = load_mission(dataset(n)[0])
    export_mission(original, tmp_path, CATALOG)
    exported = json.loads((tmp_path / FEATURES_FILE).read_text())
    saved = write(tmp_path / "saved.geojson", as_qgis_saves(exported, "features"))
    built = build_mission([saved], tmp_path / FLEET_FILE, CATALOG, tmp_path / TERRAIN_FILE)
    assert [str(w) for w in built.warnings] == []
    assert same_but_dependency_order(original, built.mission)


def test_the_missions_warnings_are_located_on_features_and_fleet(tmp_path: Path) -> None:
    """`validate`'s warnings of the built mission point at the GIS files: a task no UAV has a
    sensor for at its feature, a UAV type no station accepts at its fleet group's type."""
    features = [BASE, GCS, feature({**TASK, "sensors": ["LIDAR"]}, pt(-3.9, 40.5))]
    fleet = {"format": "wrnsga-fleet/1", "uavs": [{"type": "MALE", "base": "getafe"}, {"type": "HALE", "base": "getafe"}]}
    path = write(tmp_path / "features.geojson", {"type": "FeatureCollection", "features": features})
    built = build_mission([path], write(tmp_path / "fleet.json", fleet), CATALOG)
    assert [str(w) for w in built.warnings] == [
        f"{path}: features[2] (task 't1'): no UAV carries any of its sensors (LIDAR): every plan violates the sensor constraint",
        f"{tmp_path / 'fleet.json'}: uavs[1].type: no ground station accepts type 'HALE'",
    ]
