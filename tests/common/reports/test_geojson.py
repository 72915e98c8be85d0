"""Tests of `common.fitness.trajectory` and `common.reports.geojson` on plans solved from the tiny mission."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from typer.testing import CliRunner

from common.mission.encoding import PlanBatch
from common.fitness.evaluator import Fitness
from common.reports.geojson import plan_feature_collection
from common.files.mission_file import load_mission
from common.search.strategies import StrategyMix
from common.fitness.trajectory import plan_trajectories
from island.engine import Engine, EngineSettings
from wrnsga.cli import app
import wrnsga

DATA = Path(__file__).resolve().parents[2] / "data"


@pytest.fixture(scope="module")
def solved() -> tuple[Fitness, PlanBatch]:
    fitness = Fitness.of(load_mission(DATA / "tiny.json"))
    engine = Engine(fitness, StrategyMix(), EngineSettings(max_generations=30), seed=3)
    while not engine.finished:
        engine.step()
    return fitness, engine.front()


def _check_position(position: object) -> None:
    assert isinstance(position, list) and len(position) == 3
    lon, lat, _ = position
    assert -180 <= lon <= 180 and -90 <= lat <= 90


def test_feature_collection_is_valid_geojson(solved: tuple[Fitness, PlanBatch]) -> None:
    """RFC 7946 structure: a FeatureCollection of Features with LineString geometries of at
    least two [lon, lat, alt] positions, one per used UAV, times per vertex non-decreasing,
    from take-off to landing; the document survives a JSON round trip (no NaN)."""
    fitness, front = solved
    assert (front.violations == 0).all()
    for i in range(min(len(front), 5)):
        collection = json.loads(json.dumps(plan_feature_collection(fitness, front.genomes, i), allow_nan=False))
        assert collection["type"] == "FeatureCollection"
        used = int(round(front.objectives[i, 3]))
        assert len(collection["features"]) == used
        for feature in collection["features"]:
            assert feature["type"] == "Feature" and isinstance(feature["properties"], dict)
            geometry = feature["geometry"]
            assert geometry["type"] == "LineString" and len(geometry["coordinates"]) >= 2
            for position in geometry["coordinates"]:
                _check_position(position)
            props = feature["properties"]
            times = props["times_s"]
            assert len(times) == len(geometry["coordinates"])
            assert all(b >= a - 1e-6 for a, b in zip(times, times[1:]))
            assert times[0] == pytest.approx(props["takeoff_s"], abs=0.1)
            assert times[-1] == pytest.approx(props["landing_s"], abs=0.1)
            assert set(props["profiles"]) <= {"min", "max"}
            assert len(props["legs"]) == len(props["tasks"]) + 1


def test_routes_avoid_the_grown_no_fly_zones(solved: tuple[Fitness, PlanBatch]) -> None:
    """Every exported route, projected back to the local plane, stays out of the interior of
    every NFZ grown by the margin (touching its boundary is allowed)."""
    fitness, front = solved
    zones = [zone.buffer(-1e-3) for zone in fitness.geometry.grown_nfz]
    assert zones, "the tiny mission has a no-fly zone"
    for i in range(len(front)):
        for feature in plan_feature_collection(fitness, front.genomes, i)["features"]:
            lonlat = np.array(feature["geometry"]["coordinates"])[:, :2]
            line = shapely.LineString(fitness.geometry.projection.to_local(lonlat))
            assert not any(zone.intersects(line) for zone in zones)


def test_trajectory_ends_where_the_timeline_says(solved: tuple[Fitness, PlanBatch]) -> None:
    """Each flight starts and ends at its UAV's base, and each task segment spans the
    timeline's start and end of that task."""
    fitness, front = solved
    timeline = fitness.timeline(front.genomes, 0)["timeline"]
    flights = plan_trajectories(fitness, front.genomes, 0)
    base = {u.id: k for k, u in enumerate(fitness.mission.uavs)}
    for flight, entry in zip(flights, timeline):
        assert flight.uav == entry["uav"]
        home = fitness.geometry.base_xy[base[flight.uav]]
        assert np.allclose(flight.points[0, 1:3], home) and np.allclose(flight.points[-1, 1:3], home)
        tasks = [s for s in flight.segments if s.kind == "task"]
        for segment, done in zip(tasks, entry["tasks"]):
            assert segment.points[0, 0] == pytest.approx(done["start_s"])
            assert segment.points[-1, 0] == pytest.approx(done["end_s"])


def test_export_command_writes_geojson(tmp_path: Path) -> None:
    """`wrnsga export RUN --plan 0 --geojson F` finds the mission through summary.json; an
    unknown plan index exits 2."""
    run = tmp_path / "run"
    wrnsga.solve(DATA / "tiny.json", seed=1, max_generations=10).save(run)
    out = tmp_path / "plan.geojson"
    result = CliRunner().invoke(app, ["export", str(run / "front.json"), "--plan", "0", "--geojson", str(out)])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text())["type"] == "FeatureCollection"
    bad = CliRunner().invoke(app, ["export", str(run), "--plan", "999", "--geojson", str(out)])
    assert bad.exit_code == 2
