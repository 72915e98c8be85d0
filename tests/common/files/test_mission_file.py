"""Tests of `common.files.mission_file`: the mission schema, the semantic checks, defaults, round trips
and warnings. Bad missions are made from `tests/data/tiny.json` by one edit each."""
from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from common.errors import MissionError, Problem
from common.files.mission_file import (
    crossing_problems,
    json_path,
    load_mission,
    mission_from_dict,
    mission_to_dict,
    mission_warnings,
    refuse_crossings,
)
from common.mission.model import Mission, Relation, Settings

DATA = Path(__file__).resolve().parents[2] / "data"
TINY = DATA / "tiny.json"
SCHEMAS = Path(__file__).resolve().parents[3] / "common" / "files" / "schemas"

Doc = dict[str, object]
Edit = Callable[[Doc], None]


def tiny_dict() -> Doc:
    return json.loads(TINY.read_text())


def problems_of(data: object) -> list[Problem]:
    """The problems `mission_from_dict` raises for `data` (fails the test if it loads)."""
    with pytest.raises(MissionError) as caught:
        mission_from_dict(data, "test")
    return caught.value.problems


def edited(edit: Edit) -> Doc:
    data = tiny_dict()
    edit(data)
    return data


def _set(path: list[str | int], value: object) -> Edit:
    def edit(data: Doc) -> None:
        node: object = data
        for key in path[:-1]:
            node = node[key]  # type: ignore[index]
        node[path[-1]] = value  # type: ignore[index]

    return edit


def _append(key: str, value: object) -> Edit:
    return lambda data: data[key].append(value)  # type: ignore[attr-defined]


def _pop_ring_end(task: int) -> Edit:
    return lambda data: data["tasks"][task]["zone"]["coordinates"][0].pop()  # type: ignore[index]


def _duplicate_first(key: str) -> Edit:
    return lambda data: data[key].append(copy.deepcopy(data[key][0]))  # type: ignore[index]


SQUARE = [[-3.62, 40.42], [-3.56, 40.42], [-3.56, 40.48], [-3.62, 40.48], [-3.62, 40.42]]
BOWTIE = [[-3.62, 40.42], [-3.56, 40.48], [-3.56, 40.42], [-3.62, 40.48], [-3.62, 40.42]]
IN_NFZ = [-3.59, 40.45]
NEAR_NFZ = [-3.555, 40.45]  # 0.005 deg (0.23 NM) east of the NFZ: inside its 0.5 NM margin

BAD_CASES: list[tuple[str, Edit, str, str]] = [
    ("duplicate uav id", _duplicate_first("uavs"), "uavs[2].id", "duplicate id 'u1'"),
    ("duplicate gcs id", _duplicate_first("ground_stations"), "ground_stations[1].id", "duplicate id 'g1'"),
    ("duplicate task id", _set(["tasks", 2, "id"], "t1"), "tasks[2].id", "duplicate id 't1'"),
    ("duplicate nfz id", _duplicate_first("no_fly_zones"), "no_fly_zones[1].id", "duplicate id 'n1'"),
    ("duplicate sensor on a uav", _set(["uavs", 0, "sensors", 1, "type"], "EOIR"), "uavs[0].sensors[1].type", "duplicate sensor type"),
    ("unknown task in time dependency", _set(["time_dependencies", 0, "b"], "t9"), "time_dependencies[0].b", "unknown task 't9'"),
    ("unknown task in vehicle dependency", _append("vehicle_dependencies", {"a": "t7", "b": "t1", "relation": "same"}), "vehicle_dependencies[0].a", "unknown task 't7'"),
    ("self time dependency", _set(["time_dependencies", 0, "b"], "t1"), "time_dependencies[0]", "cannot depend on itself"),
    ("self vehicle dependency", _append("vehicle_dependencies", {"a": "t2", "b": "t2", "relation": "different"}), "vehicle_dependencies[0]", "cannot depend on itself"),
    ("bad relation", _set(["time_dependencies", 0, "relation"], "after"), "time_dependencies[0].relation", "expected one of"),
    ("bad vehicle relation", _append("vehicle_dependencies", {"a": "t1", "b": "t2", "relation": "any"}), "vehicle_dependencies[0].relation", "expected one of"),
    ("unclosed zone ring", _pop_ring_end(1), "tasks[1].zone", "polygon ring is not closed"),
    ("self-crossing nfz", _set(["no_fly_zones", 0, "polygon", "coordinates"], [BOWTIE]), "no_fly_zones[0].polygon", "invalid polygon: Self-intersection"),
    ("self-crossing zone", _set(["tasks", 1, "zone", "coordinates"], [BOWTIE]), "tasks[1].zone", "invalid polygon: Self-intersection"),
    ("degenerate nfz", _set(["no_fly_zones", 0, "polygon", "coordinates"], [[[0, 0], [1, 1], [0, 0], [0, 0]]]), "no_fly_zones[0].polygon", "invalid polygon: Too few points"),
    ("ring too short", _set(["no_fly_zones", 0, "polygon", "coordinates"], [[[0, 0], [1, 1], [0, 0]]]), "no_fly_zones[0].polygon.coordinates[0]", "expected at least 4"),
    ("linestring too short", _set(["tasks", 2, "zone", "coordinates"], [[-3.4, 40.45]]), "tasks[2].zone.coordinates", "expected at least 2"),
    ("polygon with a hole", lambda d: d["tasks"][1]["zone"]["coordinates"].append(SQUARE), "tasks[1].zone", "no holes"),  # type: ignore[index]
    ("base inside nfz", _set(["uavs", 0, "base"], IN_NFZ), "uavs[0].base", "inside no-fly zone 'n1'"),
    ("base inside nfz margin", _set(["uavs", 1, "base"], NEAR_NFZ), "uavs[1].base", "inside no-fly zone 'n1' grown by its 0.5 NM margin"),
    ("gcs inside nfz", _set(["ground_stations", 0, "position"], IN_NFZ), "ground_stations[0].position", "inside no-fly zone 'n1'"),
    ("point task inside nfz", _set(["tasks", 0, "zone", "coordinates"], NEAR_NFZ), "tasks[0].zone", "the point is inside"),
    ("line task entry inside nfz", _set(["tasks", 2, "zone", "coordinates"], [IN_NFZ, [-3.3, 40.4]]), "tasks[2].zone", "the entry point (first) is inside"),
    ("line task exit inside nfz", _set(["tasks", 2, "zone", "coordinates"], [[-3.3, 40.4], IN_NFZ]), "tasks[2].zone", "the exit point (last) is inside"),
    ("negative duration", _set(["tasks", 0, "duration_s"], -1), "tasks[0].duration_s", "must be at least 0, got -1"),
    ("negative fuel", _set(["uavs", 0, "fuel_kg"], -5), "uavs[0].fuel_kg", "must be greater than 0, got -5"),
    ("negative sensor burn", _set(["uavs", 0, "sensors", 0, "fuel_kg_h"], -1), "uavs[0].sensors[0].fuel_kg_h", "must be at least 0"),
    ("zero speed", _set(["uavs", 1, "profiles", "climb", "speed_kn"], 0), "uavs[1].profiles.climb.speed_kn", "must be greater than 0"),
    ("window ends before start", _set(["tasks", 1, "window_s"], [3600, 600]), "tasks[1].window_s", "window ends (600 s) before it starts (3600 s)"),
    ("window of one number", _set(["tasks", 1, "window_s"], [3600]), "tasks[1].window_s", "too few items"),
    ("ragged terrain", lambda d: d["terrain"]["elevation_ft"][1].pop(), "terrain.elevation_ft[1]", "must be rectangular"),  # type: ignore[index]
    ("terrain one row", _set(["terrain", "elevation_ft"], [[1, 2, 3]]), "terrain.elevation_ft", "at least 2 rows and 2 columns, got 1 x 3"),
    ("terrain one column", _set(["terrain", "elevation_ft"], [[1], [2]]), "terrain.elevation_ft", "at least 2 rows and 2 columns, got 2 x 1"),
    ("terrain west >= east", _set(["terrain", "west"], -3.2), "terrain", "west (-3.2) must be less than east (-3.2)"),
    ("terrain south >= north", _set(["terrain", "south"], 41.0), "terrain", "south (41) must be less than north (40.8)"),
    ("longitude out of range", _set(["ground_stations", 0, "position"], [-183.0, 40.0]), "ground_stations[0].position[0]", "longitude: must be at least -180"),
    ("latitude out of range", _set(["tasks", 0, "zone", "coordinates"], [-3.5, 90.5]), "tasks[0].zone.coordinates[1]", "latitude: must be at most 90"),
    ("position with altitude", _set(["uavs", 0, "base"], [-3.8, 40.3, 100]), "uavs[0].base", "too many items"),
    ("wrong format", _set(["format"], "wrnsga-mission/2"), "format", 'expected "wrnsga-mission/1"'),
    ("unknown top-level key", _set(["colour"], "red"), "colour", "unknown key"),
    ("unknown uav key", _set(["uavs", 0, "speed"], 3), "uavs[0].speed", "unknown key"),
    ("missing required key", lambda d: d["tasks"][0].pop("sensors"), "tasks[0]", "missing required key 'sensors'"),  # type: ignore[index]
    ("wrong type", _set(["tasks", 0, "duration_s"], "600"), "tasks[0].duration_s", 'expected a number, got a string ("600")'),
    ("not a geojson type", _set(["tasks", 0, "zone", "type"], "Circle"), "tasks[0].zone.type", "expected one of"),
    ("fractional max_uavs", _set(["ground_stations", 0, "max_uavs"], 1.5), "ground_stations[0].max_uavs", "expected an integer"),
    ("no tasks", _set(["tasks"], []), "tasks", "too few items"),
    ("not finite", _set(["tasks", 0, "duration_s"], float("nan")), "tasks[0].duration_s", "not a finite number"),
    ("empty id", _set(["uavs", 0, "id"], ""), "uavs[0].id", "must not be empty"),
    ("repeated task sensor", _set(["tasks", 0, "sensors"], ["EOIR", "EOIR"]), "tasks[0].sensors", 'duplicate items: "EOIR"'),
]


def test_schemas_are_valid_draft_2020_12() -> None:
    """Both published schemas are themselves valid draft 2020-12 schemas."""
    for name in ("mission.schema.json", "plan.schema.json"):
        schema = json.loads((SCHEMAS / name).read_text())
        assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
        jsonschema.Draft202012Validator.check_schema(schema)


def test_tiny_loads_with_defaults() -> None:
    """tiny.json loads whole, and the keys it leaves out take docs/MODEL.md's defaults."""
    mission = load_mission(TINY)
    assert mission.name == "tiny"
    assert mission.task_ids == ("t1", "t2", "t3")
    assert mission.uav_ids == ("u1", "u2")
    assert mission.gcs_ids == ("g1",)
    assert [t.multi_uav for t in mission.tasks] == [False, True, False]
    assert mission.ground_stations[0].antenna_ft == 30.0
    assert mission.settings == Settings(0.5, 30.0, 0.1, 2.0, 1000.0, 0.2)
    assert mission.tasks[0].altitude_ft is None and mission.tasks[0].window_s is None
    assert mission.tasks[1].window_s == (0.0, 10800.0)
    assert mission.tasks[2].altitude_ft == 9000.0
    assert mission.time_dependencies[0].relation is Relation.BEFORE
    assert mission.terrain is not None and mission.terrain.elevation_ft.shape == (3, 3)
    assert mission.terrain.elevation_ft[0, 2] == 3300.0  # row 0 north, column 2 east
    assert mission.tasks[0].zone.entry == (-3.5, 40.5)
    assert mission.tasks[2].zone.entry == (-3.4, 40.45) and mission.tasks[2].zone.exit == (-3.3, 40.4)
    assert len(mission.tasks[1].zone.coordinates) == 5  # the closed outer ring
    assert mission.sensor_types == ("EOIR", "SAR")


def test_optional_sections_may_be_left_out() -> None:
    """A mission without NFZs, dependencies, terrain or settings loads with empty defaults."""
    data = tiny_dict()
    for key in ("no_fly_zones", "time_dependencies", "vehicle_dependencies", "terrain"):
        del data[key]
    mission = mission_from_dict(data, "test")
    assert mission.no_fly_zones == () and mission.time_dependencies == () and mission.vehicle_dependencies == ()
    assert mission.terrain is None
    assert mission.settings == Settings()


def test_settings_are_read() -> None:
    """Explicit settings replace the defaults, and unset ones keep theirs."""
    mission = mission_from_dict(edited(_set(["settings"], {"nfz_margin_nm": 1.5, "sample_s": 10})), "test")
    assert mission.settings == Settings(nfz_margin_nm=1.5, sample_s=10.0)


@pytest.mark.parametrize(("edit", "path", "message"), [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES])
def test_each_kind_of_problem_is_reported_at_its_path(edit: Edit, path: str, message: str) -> None:
    """One edit of tiny.json makes it invalid, with a problem at exactly that JSON path."""
    problems = problems_of(edited(edit))
    hits = [p for p in problems if p.path == path and message in p.message]
    assert hits, f"no problem at {path!r} containing {message!r}; got {[str(p) for p in problems]}"


def test_nfz_margin_setting_moves_the_boundary() -> None:
    """A point 0.23 NM outside the NFZ is refused with the 0.5 NM default margin, accepted
    with a 0.1 NM margin."""
    near = _set(["uavs", 1, "base"], NEAR_NFZ)
    assert problems_of(edited(near))
    data = edited(near)
    data["settings"] = {"nfz_margin_nm": 0.1}
    assert mission_from_dict(data, "test").uavs[1].base == tuple(NEAR_NFZ)


def test_every_problem_is_reported_at_once() -> None:
    """bad_mission.json breaks the format eight ways; all eight come back in one MissionError."""
    with pytest.raises(MissionError) as caught:
        load_mission(DATA / "bad_mission.json")
    error = caught.value
    assert error.source == str(DATA / "bad_mission.json")
    paths = {p.path for p in error.problems}
    assert paths == {
        "uavs[1].id",
        "uavs[0].base",
        "time_dependencies[0].b",
        "tasks[1].zone",
        "tasks[0].duration_s",
        "tasks[1].window_s",
        "terrain.elevation_ft[2]",
        "ground_stations[0].position[1]",
    }
    assert len(error.problems) == 8
    assert "tasks[1].zone: polygon ring is not closed" in str(error)


def test_structural_errors_do_not_hide_semantic_ones() -> None:
    """A wrong type elsewhere does not stop duplicate ids and reversed windows being reported."""
    data = tiny_dict()
    data["uavs"][0]["fuel_kg"] = "lots"  # type: ignore[index]
    data["tasks"][2]["id"] = "t1"  # type: ignore[index]
    data["tasks"][1]["window_s"] = [10, 5]  # type: ignore[index]
    paths = {p.path for p in problems_of(data)}
    assert {"uavs[0].fuel_kg", "tasks[2].id", "tasks[1].window_s"} <= paths


def test_top_level_must_be_an_object() -> None:
    """A JSON array at the top level is refused with one problem, not a crash."""
    problems = problems_of([1, 2])
    assert len(problems) == 1 and "expected a JSON object" in problems[0].message


def test_malformed_json_reports_line_and_column() -> None:
    """A JSON syntax error is a MissionError naming its line and column."""
    with pytest.raises(MissionError) as caught:
        load_mission(DATA / "malformed.json")
    (problem,) = caught.value.problems
    assert problem.message.startswith("invalid JSON at line 4, column 3")


def test_missing_file_is_a_mission_error(tmp_path: Path) -> None:
    """A path that does not exist, or a directory, is refused with a clear MissionError."""
    with pytest.raises(MissionError, match="no such file"):
        load_mission(tmp_path / "absent.json")
    with pytest.raises(MissionError, match="directory"):
        load_mission(tmp_path)


def test_non_utf8_file_is_a_mission_error(tmp_path: Path) -> None:
    """Bytes that are not UTF-8 are refused, not decoded with a guess."""
    path = tmp_path / "latin1.json"
    path.write_bytes('{"name": "Cádiz"}'.encode("latin-1"))
    with pytest.raises(MissionError, match="not UTF-8"):
        load_mission(path)


def _assert_same_mission(a: Mission, b: Mission) -> None:
    assert (a.terrain is None) == (b.terrain is None)
    if a.terrain is not None and b.terrain is not None:
        assert np.array_equal(a.terrain.elevation_ft, b.terrain.elevation_ft)
        assert (a.terrain.west, a.terrain.south, a.terrain.east, a.terrain.north) == (
            b.terrain.west, b.terrain.south, b.terrain.east, b.terrain.north)
    # Terrain holds an array, so compare the rest field by field (Mission.__eq__ would compare arrays).
    for name in ("name", "uavs", "ground_stations", "tasks", "no_fly_zones", "time_dependencies", "vehicle_dependencies", "settings"):
        assert getattr(a, name) == getattr(b, name), name


def test_mission_round_trips_through_dict() -> None:
    """mission -> dict -> mission gives the same mission, and the dict is stable and valid JSON."""
    mission = load_mission(TINY)
    data = mission_to_dict(mission)
    again = mission_from_dict(json.loads(json.dumps(data)), "round trip")
    _assert_same_mission(mission, again)
    assert mission_to_dict(again) == data


def test_round_trip_without_terrain_and_with_dependencies() -> None:
    """Vehicle dependencies, windows, settings and a missing terrain survive the round trip."""
    data = tiny_dict()
    del data["terrain"]
    data["vehicle_dependencies"] = [{"a": "t1", "b": "t3", "relation": "different"}]
    data["settings"] = {"min_separation_nm": 0.3}
    mission = mission_from_dict(data, "test")
    again = mission_from_dict(mission_to_dict(mission), "again")
    _assert_same_mission(mission, again)
    assert again.vehicle_dependencies[0].relation.value == "different"


def test_json_path_formatting() -> None:
    """Keys join with dots, indices with brackets, and odd keys are quoted."""
    assert json_path(["tasks", 3, "zone"]) == "tasks[3].zone"
    assert json_path([0, "a"]) == "[0].a"
    assert json_path(["tasks", "t 1", "uavs", 0]) == 'tasks["t 1"].uavs[0]'
    assert json_path([]) == ""


# ----------------------------------------------------------------------------- warnings


def warnings_of(edit: Edit) -> list[str]:
    return [str(w) for w in mission_warnings(mission_from_dict(edited(edit), "test"))]


def test_tiny_has_no_warnings() -> None:
    """tiny.json is a clean mission: every task can be served and every window fits."""
    assert mission_warnings(load_mission(TINY)) == []


def test_warning_task_no_uav_can_serve() -> None:
    """A task whose sensors no UAV carries is a warning (not an error) at the task's path."""
    warnings = warnings_of(_set(["tasks", 0, "sensors"], ["LIDAR"]))
    assert any(w.startswith("tasks[0]: no UAV carries any of its sensors (LIDAR)") for w in warnings)


def test_warning_gcs_no_uav_type_fits_and_uav_no_gcs() -> None:
    """A GCS accepting no type of the mission, and UAV types no GCS accepts, are warnings."""
    warnings = warnings_of(_set(["ground_stations", 0, "uav_types"], ["UCAV"]))
    assert any(w.startswith("ground_stations[0].uav_types: no UAV") for w in warnings)
    assert any(w.startswith("uavs[0].type: no ground station accepts type 'MALE'") for w in warnings)
    assert any(w.startswith("uavs[1].type:") for w in warnings)


def test_warning_window_shorter_than_duration_with_most_uavs() -> None:
    """The multi-UAV task t2 (1800 s, 2 capable UAVs) fits a 900 s window but not an 899 s one;
    the single-UAV task t1 (600 s) does not fit a 599 s window."""
    assert not [w for w in warnings_of(_set(["tasks", 1, "window_s"], [100, 1000])) if "window" in w]
    short = warnings_of(_set(["tasks", 1, "window_s"], [100, 999]))
    assert any(w.startswith("tasks[1].window_s: window of 899 s is shorter than the task's 900 s even with 2 UAVs") for w in short)
    single = warnings_of(_set(["tasks", 0, "window_s"], [0, 599]))
    assert any(w.startswith("tasks[0].window_s:") and "with one UAV" in w for w in single)


def test_warning_altitude_above_ceiling() -> None:
    """A task altitude above the ceiling of every UAV able to do it is a warning."""
    warnings = warnings_of(_set(["tasks", 2, "altitude_ft"], 30000))
    assert any(w.startswith("tasks[2].altitude_ft:") for w in warnings)


def _crossing_mission(coordinates: list[list[float]], margin_nm: float | None = None) -> Mission:
    data = edited(_set(["tasks", 2, "zone", "coordinates"], coordinates))
    if margin_nm is not None:
        data["settings"] = {"nfz_margin_nm": margin_nm}
    return mission_from_dict(data, "test")


def test_line_task_crossing_nfz_is_an_error_not_a_warning() -> None:
    """A LineString task whose line crosses a grown NFZ (both ends outside it) loads as a
    mission, but `crossing_problems` names the task, the zone, the segment and what to change,
    and `refuse_crossings` raises it as a `MissionError`; it is no longer a warning."""
    mission = _crossing_mission([[-3.65, 40.45], [-3.50, 40.45]])
    (problem,) = crossing_problems(mission)
    assert problem.path == "tasks[2].zone"
    assert problem.message.startswith("task 't3' crosses no-fly zone 'n1' grown by its 0.5 NM margin: its segment 0 "
                                      "(-3.65000, 40.45000) -> (-3.50000, 40.45000) enters the zone")
    assert "move or split the line" in problem.message
    assert not any("n1" in str(w) for w in mission_warnings(mission))
    with pytest.raises(MissionError) as caught:
        refuse_crossings(mission, "tiny")
    assert caught.value.problems == [problem]


def test_crossing_names_the_first_segment_that_enters() -> None:
    """The problem names the segment that enters the zone, not the line's first one."""
    mission = _crossing_mission([[-3.70, 40.36], [-3.65, 40.36], [-3.65, 40.45], [-3.50, 40.45]])
    (problem,) = crossing_problems(mission)
    assert "its segment 2 (-3.65000, 40.45000) -> (-3.50000, 40.45000)" in problem.message


def test_line_along_a_zone_edge_or_through_a_vertex_does_not_cross() -> None:
    """DE-9IM interior rule, as for route legs: with margin 0 a line along one of the zone's
    edges (its two corners) or touching a corner only is no crossing; the diagonal is."""
    assert crossing_problems(_crossing_mission([[-3.62, 40.42], [-3.56, 40.42]], 0.0)) == []
    assert crossing_problems(_crossing_mission([[-3.62, 40.40], [-3.56, 40.42], [-3.50, 40.40]], 0.0)) == []
    assert len(crossing_problems(_crossing_mission([[-3.62, 40.42], [-3.56, 40.48]], 0.0))) == 1
    assert crossing_problems(mission_from_dict(tiny_dict(), "tiny")) == []


def test_warning_same_and_different() -> None:
    """Two tasks asked to share a UAV and to use different ones is a warning."""
    deps = [{"a": "t1", "b": "t3", "relation": "same"}, {"a": "t3", "b": "t1", "relation": "different"}]
    warnings = warnings_of(_set(["vehicle_dependencies"], deps))
    assert any("'t1' and 't3'" in w for w in warnings)
