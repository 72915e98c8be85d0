"""Tests of `common.reports.autopilot`: the mission items of the tiny mission's plan worked out
by hand, then every bundled mission's valid plan checked against its route, profiles, tasks
and no-fly zones (tests/autopilot_checks.py)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from autopilot_checks import FT_TO_M, assert_mission_follows_plan
from common.files.mission_file import load_mission
from common.files.plan_file import plan_from_dict
from common.fitness.evaluator import Fitness
from common.mission.encoding import Genomes
from common.reports.autopilot import (
    TAKEOFF_HEIGHT_FT,
    ItemRole,
    MavCmd,
    MavFrame,
    UavMission,
    file_names,
    plan_missions,
)

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "tests" / "data"
KN = 1852 / 3600  # m/s per knot


def _load(mission_path: Path, plan_path: Path) -> tuple[Fitness, Genomes]:
    mission = load_mission(mission_path)
    return Fitness.of(mission), plan_from_dict(mission, json.loads(plan_path.read_text()), str(plan_path))


@pytest.fixture(scope="module")
def tiny() -> tuple[Fitness, Genomes, dict[str, UavMission]]:
    fitness, genomes = _load(DATA / "tiny.json", DATA / "tiny_plan.json")
    return fitness, genomes, {m.uav: m for m in plan_missions(fitness, genomes, 0)}


def _of(flight: UavMission, role: ItemRole, task: str | None = None) -> list:
    return [it for it in flight.items if it.role == role and (task is None or it.task == task)]


def test_takeoff_and_landing_at_the_base_on_its_terrain(tiny):
    """u1's base (-3.80, 40.30) lies in the grid cell with corners 2000, 2100 (south) and
    2200, 2400 (north) ft: bilinear at 2/7 of the way east and 1/3 north, 2104.76 ft = 641.53 m.
    Take-off climbs to 500 ft above it (793.93 m); the landing is on it; home is it."""
    _, _, flights = tiny
    u1 = flights["u1"]
    ground_ft = 2028.5714 + (2257.1429 - 2028.5714) / 3
    takeoff, land = u1.items[0], u1.items[-1]
    assert takeoff.command == MavCmd.NAV_TAKEOFF and takeoff.frame == MavFrame.GLOBAL
    assert (takeoff.latitude_deg, takeoff.longitude_deg) == pytest.approx((40.30, -3.80), abs=1e-9)
    assert takeoff.altitude_m == pytest.approx((ground_ft + TAKEOFF_HEIGHT_FT) * FT_TO_M, abs=0.01)
    assert math.isnan(takeoff.params[3])  # yaw: keep the current heading
    assert land.command == MavCmd.NAV_LAND
    assert (land.latitude_deg, land.longitude_deg, land.altitude_m) == pytest.approx((40.30, -3.80, ground_ft * FT_TO_M), abs=0.01)
    assert u1.home == pytest.approx((40.30, -3.80, ground_ft * FT_TO_M), abs=0.01)
    assert land.start_s == pytest.approx(u1.landing_s) and takeoff.start_s == pytest.approx(u1.takeoff_s)


def test_point_task_is_a_loiter_for_its_duration(tiny):
    """u2 photographs t1 (Point -3.50, 40.50, 600 s, alone) at its min_consumption altitude
    40,000 ft = 12,192 m and speed 180 kn: a waypoint at the point, the change to 180 kn, then a
    600 s NAV_LOITER_TIME at the point (autopilot's loiter radius, param3 0)."""
    _, _, flights = tiny
    u2 = flights["u2"]
    k = next(n for n, it in enumerate(u2.items) if it.task == "t1" and it.role == ItemRole.TASK_PATH)
    entry, speed, loiter = u2.items[k:k + 3]
    for item in (entry, loiter):
        assert (item.latitude_deg, item.longitude_deg, item.altitude_m) == pytest.approx((40.50, -3.50, 12192.0), abs=1e-6)
    assert speed.command == MavCmd.DO_CHANGE_SPEED and speed.frame == MavFrame.MISSION
    assert speed.params == pytest.approx((0.0, 180 * KN, -1.0, 0.0))
    assert loiter.command == MavCmd.NAV_LOITER_TIME and loiter.params == pytest.approx((600.0, 0.0, 0.0, 0.0))
    assert loiter.end_s - loiter.start_s == pytest.approx(600.0)


def test_line_task_is_flown_along_its_line(tiny):
    """u1 flies t3 (LineString (-3.40, 40.45) -> (-3.30, 40.40), altitude 9,000 ft = 2,743.2 m)
    over its 900 s at its min_consumption speed 100 kn: two waypoints, 900 s apart."""
    _, _, flights = tiny
    line = _of(flights["u1"], ItemRole.TASK_PATH, "t3")
    lonlat = np.array([(it.longitude_deg, it.latitude_deg) for it in line])
    assert np.allclose(lonlat, [(-3.40, 40.45), (-3.30, 40.40)], atol=1e-9)
    assert all(it.altitude_m == pytest.approx(2743.2) for it in line)
    assert line[1].start_s - line[0].start_s == pytest.approx(900.0)
    k = flights["u1"].items.index(line[0])
    assert flights["u1"].items[k + 1].params[1] == pytest.approx(100 * KN)


def test_shared_area_task_is_surveyed_in_two_blocks(tiny):
    """t2 (Polygon 0.10 x 0.06 deg, 1800 s shared by u1 and u2: 900 s each) is 3.6 NM across:
    7 lanes 0.51 NM apart, split 4 + 3. Each UAV flies its lanes (at its own altitude: 12,000 ft
    for u1, 40,000 ft for u2) at its min_consumption speed (100 and 180 kn) within its 900 s,
    from the zone's representative point and back, then loiters there for the time left."""
    fitness, _, flights = tiny
    lanes = {}
    for uav, altitude_ft, speed_kn in (("u1", 12000, 100), ("u2", 40000, 180)):
        own = _of(flights[uav], ItemRole.TASK_PATH, "t2")
        loiter = _of(flights[uav], ItemRole.TASK_LOITER, "t2")
        assert len(loiter) == 1
        assert all(it.altitude_m == pytest.approx(altitude_ft * FT_TO_M) for it in own + loiter)
        path = np.array([[it.longitude_deg, it.latitude_deg] for it in own + loiter])
        entry = fitness.mission.tasks[1].zone.entry
        assert path[0] == pytest.approx(entry) and path[-1] == pytest.approx(entry)
        assert np.all((path[:, 0] >= -3.55) & (path[:, 0] <= -3.45) & (path[:, 1] >= 40.60) & (path[:, 1] <= 40.66))
        xy = fitness.geometry.projection.to_local(path)
        flown_s = float(np.hypot(*np.diff(xy, axis=0).T).sum()) / speed_kn * 3600
        assert flown_s + loiter[0].params[0] == pytest.approx(900.0, abs=1e-6)
        assert own[0].start_s == pytest.approx(1665.033, abs=1e-3) and loiter[0].end_s == pytest.approx(2565.033, abs=1e-3)
        lanes[uav] = {round(lat, 5) for lat in path[1:-1, 1]}
    assert len(lanes["u1"]) == 4 and len(lanes["u2"]) == 3 and not lanes["u1"] & lanes["u2"]
    spacing = np.diff(sorted(lanes["u1"] | lanes["u2"])) * 60
    assert spacing == pytest.approx(np.full(6, 3.6 / 7), abs=0.01)


def test_speeds_follow_the_profiles(tiny):
    """u1 leaves its base climbing (climb speed 90 kn), reaches its max_speed altitude 18,000 ft
    towards t2 and descends (descent 110 kn) to 12,000 ft; it comes home on its min profile."""
    _, _, flights = tiny
    speeds = [it.params[1] / KN for it in _of(flights["u1"], ItemRole.SPEED)]
    assert speeds[0] == pytest.approx(90.0)
    assert 110.0 in [round(s, 6) for s in speeds]
    top = _of(flights["u1"], ItemRole.LEG, "t2")[0]
    assert top.altitude_m == pytest.approx(18000 * FT_TO_M)


def test_the_tiny_plan_follows_its_route(tiny):
    """Every item of the tiny plan passes the shared checks (route vertices, altitudes, tasks,
    waits, speeds, no-fly zone n1)."""
    fitness, genomes, flights = tiny
    assert_mission_follows_plan(fitness, genomes, 0, list(flights.values()))


@pytest.mark.parametrize("dataset", [2, 5, 8, 12, 16])
def test_bundled_plans_follow_their_routes(dataset: int):
    """The bundled valid plan of datasets with no-fly zones and shared area tasks: every
    mission item where the route, profiles and tasks say, every straight leg out of every NFZ."""
    fitness, genomes = _load(ROOT / "missions" / f"dataset-{dataset:02d}.json",
                             ROOT / "missions" / f"dataset-{dataset:02d}.plan.json")
    missions = plan_missions(fitness, genomes, 0)
    assert missions and fitness.mission.no_fly_zones
    assert_mission_follows_plan(fitness, genomes, 0, missions)


def test_file_names_are_safe_and_distinct():
    """Ids become file names with unsafe characters replaced, and clashes numbered."""
    def named(uav: str) -> UavMission:
        return UavMission(uav, "g", 0.0, 0.0, (0.0, 0.0, 0.0), 1.0, (), np.zeros((0, 4)))

    flights = [named("u1"), named("u/1"), named("u?1"), named("../x")]
    assert file_names(flights, ".plan") == ["u1.plan", "u_1.plan", "u_1-2.plan", "_x.plan"]
