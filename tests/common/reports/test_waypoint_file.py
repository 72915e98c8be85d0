"""Tests of `common.reports.waypoint_file`: WPL lines worked out by hand, and the files read
back with pymavlink's own loader (`mavwp.MAVWPLoader`), item by item against the mission items
and the `.plan` of the same UAV, and their legs against the no-fly zones."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavwp

from autopilot_checks import assert_legs_clear
from common.files.mission_file import load_mission
from common.files.plan_file import plan_from_dict
from common.fitness.evaluator import Fitness
from common.reports.autopilot import plan_missions
from common.reports.qgc_plan import write_plan_files
from common.reports.waypoint_file import WPL_HEADER, waypoint_line, write_waypoint_files

ROOT = Path(__file__).resolve().parents[3]


def _close(a: float, b: float, tol: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol


def test_a_line_by_hand():
    """Tab-separated: index, current, frame, command, param1-4 (NaN as `nan`), lat, lon (8
    decimals), alt (6), autocontinue."""
    line = waypoint_line(3, False, 0, 19, (600.0, 0.0, 0.0, math.nan), 40.5, -3.5, 12192.0)
    assert line == "3\t0\t0\t19\t600.000000\t0.000000\t0.000000\tnan\t40.50000000\t-3.50000000\t12192.000000\t1"


@pytest.fixture(scope="module", params=["tiny", "dataset-12"])
def exported(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    mission_path, plan_path = {
        "tiny": (ROOT / "tests/data/tiny.json", ROOT / "tests/data/tiny_plan.json"),
        "dataset-12": (ROOT / "missions/dataset-12.json", ROOT / "missions/dataset-12.plan.json"),
    }[request.param]
    mission = load_mission(mission_path)
    fitness = Fitness.of(mission)
    genomes = plan_from_dict(mission, json.loads(plan_path.read_text()), str(plan_path))
    flights = plan_missions(fitness, genomes, 0)
    out = tmp_path_factory.mktemp(request.param)
    return fitness, flights, write_waypoint_files(out / "wpl", flights), write_plan_files(out / "qgc", mission, flights)


def test_pymavlink_loads_every_item(exported):
    """pymavlink reads as many items as the mission has plus home; item 0 is the base (current,
    NAV_WAYPOINT, MAV_FRAME_GLOBAL, m AMSL); item k is mission item k, field by field; the index
    column counts 0, 1, 2... (pymavlink renumbers, so it is read from the text)."""
    _, flights, wpl_paths, _ = exported
    for flight, path in zip(flights, wpl_paths):
        assert path.name == f"{flight.uav}.waypoints"
        lines = path.read_text().splitlines()
        assert lines[0] == WPL_HEADER
        assert [int(line.split("\t")[0]) for line in lines[1:]] == list(range(len(flight.items) + 1))
        loader = mavwp.MAVWPLoader()
        assert loader.load(str(path)) == len(flight.items) + 1
        home = loader.wp(0)
        assert (home.current, home.frame, home.command) == (1, 0, 16)
        assert (home.x, home.y, home.z) == pytest.approx(flight.home, abs=1e-6)
        for k, item in enumerate(flight.items, start=1):
            wp = loader.wp(k)
            assert (wp.command, wp.frame, wp.current, wp.autocontinue) == (int(item.command), int(item.frame), 0, 1)
            for got, expected in zip((wp.param1, wp.param2, wp.param3, wp.param4), item.params):
                assert _close(got, expected, 1e-6)
            assert (wp.x, wp.y) == pytest.approx((item.latitude_deg, item.longitude_deg), abs=1e-8)
            assert wp.z == pytest.approx(item.altitude_m, abs=1e-6)


def test_waypoint_file_and_plan_agree(exported):
    """Read back from disk, the WPL file and the .plan of each UAV hold the same items: same
    command, frame and the seven values (null in the .plan where the WPL says nan)."""
    _, _, wpl_paths, plan_paths = exported
    for wpl_path, plan_path in zip(wpl_paths, plan_paths):
        loader = mavwp.MAVWPLoader()
        loader.load(str(wpl_path))
        items = json.loads(plan_path.read_text())["mission"]["items"]
        assert len(items) == loader.count() - 1
        for k, written in enumerate(items, start=1):
            wp = loader.wp(k)
            assert (written["command"], written["frame"], written["doJumpId"]) == (wp.command, wp.frame, k)
            values = [wp.param1, wp.param2, wp.param3, wp.param4, wp.x, wp.y, wp.z]
            for in_plan, in_wpl in zip(written["params"], values):
                assert _close(math.nan if in_plan is None else in_plan, in_wpl, 0.005)


def test_waypoint_legs_stay_out_of_no_fly_zones(exported):
    """From the base through every item with a position, as pymavlink reads them, no straight
    leg meets a no-fly zone as drawn."""
    fitness, flights, wpl_paths, _ = exported
    assert fitness.mission.no_fly_zones
    for path in wpl_paths:
        loader = mavwp.MAVWPLoader()
        loader.load(str(path))
        positions = [(w.y, w.x) for w in loader.wpoints if w.frame == 0]
        assert_legs_clear(fitness, np.array(positions), path.name)
