"""Tests of `common.reports.qgc_plan`: the `.plan` documents checked against QGroundControl's
published plan format (tests/autopilot_checks.py, `plan_format_problems`), item by item
against the mission items, and the tiny mission's geofence worked out by hand."""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest

from autopilot_checks import plan_format_problems
from common.files.mission_file import load_mission
from common.files.plan_file import plan_from_dict
from common.fitness.evaluator import Fitness
from common.reports.autopilot import UavMission, plan_missions
from common.reports.qgc_plan import AltitudeMode, Firmware, geofence, plan_document, write_plan_files

ROOT = Path(__file__).resolve().parents[3]


def _reject_constant(name: str) -> float:
    raise AssertionError(f"{name} is not JSON")


@pytest.fixture(scope="module", params=[("tests/data/tiny.json", "tests/data/tiny_plan.json"),
                                        ("missions/dataset-12.json", "missions/dataset-12.plan.json")],
                ids=["tiny", "dataset-12"])
def exported(request: pytest.FixtureRequest) -> tuple[Fitness, list[UavMission]]:
    mission_path, plan_path = (ROOT / p for p in request.param)
    mission = load_mission(mission_path)
    fitness = Fitness.of(mission)
    genomes = plan_from_dict(mission, json.loads(plan_path.read_text()), str(plan_path))
    return fitness, plan_missions(fitness, genomes, 0)


def test_documents_follow_the_published_format(exported, tmp_path: Path):
    """Every UAV's file, read back as strict JSON (no NaN), has no problem against the format."""
    fitness, flights = exported
    paths = write_plan_files(tmp_path, fitness.mission, flights)
    assert [p.name for p in paths] == [f"{f.uav}.plan" for f in flights]
    for path in paths:
        document = json.loads(path.read_text(), parse_constant=_reject_constant)
        assert plan_format_problems(document) == []


def test_items_are_the_mission_items(exported):
    """Item k of the document is mission item k: same command, frame, param1-4 (NaN as null),
    position in params 5-7, absolute altitude mode on every item with a position."""
    fitness, flights = exported
    for flight in flights:
        document = plan_document(fitness.mission, flight, Firmware.ARDUPILOT)
        assert document["mission"]["firmwareType"] == 3
        items = document["mission"]["items"]
        assert len(items) == len(flight.items)
        for written, item in zip(items, flight.items):
            assert (written["command"], written["frame"]) == (int(item.command), int(item.frame))
            for value, expected in zip(written["params"][:4], item.params):
                assert (value is None) if math.isnan(expected) else value == pytest.approx(expected, abs=1e-8)
            if item.positional:
                assert written["params"][4:] == pytest.approx([item.latitude_deg, item.longitude_deg, item.altitude_m], abs=0.005)
                assert written["AltitudeMode"] == AltitudeMode.ABSOLUTE and written["frame"] == 0
            else:
                assert written["params"][4:] == [0, 0, 0] and "AltitudeMode" not in written
        home = document["mission"]["plannedHomePosition"]
        assert home == pytest.approx(list(flight.home), abs=0.005)


def test_tiny_geofence_is_its_no_fly_zone_clockwise():
    """n1 is drawn east then north (anticlockwise on a north-up map); as a fence it is the same
    four vertices as [lat, lon], clockwise, without the closing repeat, and an exclusion."""
    fence = geofence(load_mission(ROOT / "tests" / "data" / "tiny.json"))
    assert fence["version"] == 2 and fence["circles"] == []
    assert fence["polygons"] == [{
        "inclusion": False,
        "polygon": [[40.42, -3.62], [40.48, -3.62], [40.48, -3.56], [40.42, -3.56]],
        "version": 1,
    }]


def test_the_format_check_finds_what_breaks_the_format(exported):
    """The check is not vacuous: a missing fileType, six params, a wrong doJumpId, a lone
    Altitude key and an anticlockwise fence are each reported."""
    fitness, flights = exported
    good = plan_document(fitness.mission, flights[0])
    broken = copy.deepcopy(good)
    del broken["fileType"]
    broken["mission"]["items"][0]["params"] = broken["mission"]["items"][0]["params"][:6]
    broken["mission"]["items"][1]["doJumpId"] = 7
    item = next(i for i in broken["mission"]["items"] if i["frame"] == 2)
    item["Altitude"] = 10.0
    # As [lat, lon]: (0, 0), (0, 1), (1, 1), (1, 0) runs east, north, west: anticlockwise.
    broken["geoFence"]["polygons"] = [{"inclusion": False, "version": 1,
                                       "polygon": [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]}]
    problems = plan_format_problems(broken)
    assert any("fileType" in p for p in problems)
    assert any("items[0].params" in p for p in problems)
    assert any("items[1].doJumpId" in p for p in problems)
    assert any("all or none" in p for p in problems)
    assert any("clockwise" in p for p in problems)
