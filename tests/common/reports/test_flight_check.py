"""The check every autopilot export passes (`common.reports.flight_check`): the bundled plans of
all 16 datasets pass it; an item moved into a no-fly zone, an item under the terrain, a plan
that breaks `path` or that front.json calls valid against another mission are refused."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from common.files.mission_file import load_mission
from common.files.plan_file import load_plan
from common.fitness.evaluator import Fitness
from common.mission.encoding import Genomes
from common.reports.autopilot import ItemRole, UavMission, plan_missions
from common.reports.flight_check import check_flights

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "tests" / "data"


def _bundled(n: int) -> tuple[Fitness, Genomes, list[UavMission]]:
    mission = load_mission(ROOT / "missions" / f"dataset-{n:02d}.json")
    genomes = load_plan(mission, ROOT / "missions" / f"dataset-{n:02d}.plan.json")
    fitness = Fitness.of(mission)
    return fitness, genomes, plan_missions(fitness, genomes, 0)


@pytest.mark.slow
@pytest.mark.parametrize("n", range(1, 17))
def test_every_bundled_datasets_exported_plan_passes(n: int) -> None:
    """The bundled valid plan of each dataset, exported, passes: re-scored valid, no item's
    piece in a grown no-fly zone (legs, task lines, survey lanes), no item under the terrain."""
    fitness, genomes, flights = _bundled(n)
    check = check_flights(fitness, genomes, 0, flights, claimed_valid=True)
    assert check.problems == ()
    assert check.warnings == ()  # every bundled dataset has terrain


def _moved(flight: UavMission, k: int, **changes: float) -> UavMission:
    items = list(flight.items)
    items[k] = replace(items[k], **changes)
    return replace(flight, items=tuple(items))


def test_an_item_inside_a_no_fly_zone_is_refused_naming_uav_item_and_zone() -> None:
    """A leg waypoint moved to the middle of a no-fly zone: both pieces touching it enter the
    zone; each problem names the UAV, the item (MAVLink sequence number) and the zone."""
    fitness, genomes, flights = _bundled(2)
    zone = fitness.mission.no_fly_zones[0]
    lon, lat = np.asarray(zone.ring[:-1]).mean(axis=0)
    flight = flights[0]
    k = next(i for i, item in enumerate(flight.items) if item.role is ItemRole.LEG)
    flights[0] = _moved(flight, k, longitude_deg=float(lon), latitude_deg=float(lat))
    check = check_flights(fitness, genomes, 0, flights)
    assert not check.ok
    entered = [p for p in check.problems if p.zone == zone.id]
    assert [p.item for p in entered][:1] == [k + 1]
    assert all(p.uav == flight.uav for p in entered)
    assert str(entered[0]).startswith(f"UAV '{flight.uav}', mission item {k + 1} (leg ")
    assert f"enters no-fly zone '{zone.id}'" in str(entered[0])


def test_an_item_under_the_terrain_is_refused() -> None:
    """A waypoint lowered under the ground: refused, naming the UAV, the item and both heights."""
    fitness, genomes, flights = _bundled(2)
    flight = flights[0]
    k = next(i for i, item in enumerate(flight.items) if item.role is ItemRole.LEG)
    flights[0] = _moved(flight, k, altitude_m=-100.0)
    (problem,) = check_flights(fitness, genomes, 0, flights).problems
    assert (problem.uav, problem.item, problem.zone) == (flight.uav, k + 1, None)
    assert "altitude -100.0 m AMSL is below the terrain there" in problem.message


def test_a_plan_called_valid_that_the_mission_finds_invalid_is_refused() -> None:
    """A plan whose sensor the UAV lacks breaks `sensor` only: with front.json calling it valid
    it is refused (it was scored against another mission); marked invalid it is exported with
    a warning, as planned."""
    fitness, genomes, _ = _bundled(1)
    sensor = genomes.sensor.copy()
    assigned = np.argwhere(genomes.assign[0])
    t, u = (int(v) for v in assigned[0])
    lacking = [s for s in range(len(fitness.mission.sensor_types)) if not fitness.tables.sensor_ok[t, u, s]]
    sensor[0, t, u] = lacking[0]
    broken = replace(genomes, sensor=sensor)
    flights = plan_missions(fitness, broken, 0)
    (problem,) = check_flights(fitness, broken, 0, flights, claimed_valid=True).problems
    assert "the front says it is valid" in problem.message and "sensor (1)" in problem.message
    check = check_flights(fitness, broken, 0, flights, claimed_valid=False)
    assert check.ok and "breaks sensor (1)" in check.warnings[0]


def test_without_terrain_the_export_warns_altitudes_are_from_sea_level() -> None:
    """A mission without terrain: the check warns that altitudes are from sea level; nothing else."""
    mission = replace(load_mission(DATA / "tiny.json"), terrain=None)
    genomes = load_plan(mission, DATA / "tiny_plan.json")
    fitness = Fitness.of(mission)
    check = check_flights(fitness, genomes, 0, plan_missions(fitness, genomes, 0))
    assert check.ok
    assert any("altitudes are from sea level" in w for w in check.warnings)
