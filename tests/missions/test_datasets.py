"""The 16 bundled datasets (paper Table 1): counts, solvability, hardness and reproducibility."""
from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
import shapely

from common.fitness.evaluator import OBJECTIVES, Fitness
from common.geometry.plane import MissionGeometry
from common.files.mission_file import load_mission
from common.mission.model import Mission
from common.files.plan_file import load_plan
from common.search.uniform import uniform_genomes
from missions.catalog import REGION_BOUNDS
from missions.generator import generate_dataset, to_json

MISSIONS = Path(__file__).resolve().parents[2] / "missions"

# The paper's Table 1, copied here (not imported) so that a slip in the generator shows:
# id: (tasks, multi-UAV tasks, UAVs, GCSs, NFZs, time dependencies)
TABLE_1 = {
    1: (5, 0, 3, 1, 0, 0), 2: (6, 1, 3, 1, 1, 0), 3: (6, 1, 4, 2, 2, 1), 4: (7, 1, 5, 2, 1, 2),
    5: (8, 2, 5, 2, 3, 1), 6: (9, 2, 5, 2, 0, 2), 7: (9, 2, 6, 2, 2, 2), 8: (10, 2, 6, 2, 3, 3),
    9: (11, 3, 6, 2, 3, 2), 10: (12, 3, 7, 3, 0, 2), 11: (12, 3, 8, 3, 2, 3), 12: (13, 4, 7, 3, 4, 4),
    13: (14, 4, 8, 3, 0, 3), 14: (15, 4, 9, 3, 5, 4), 15: (16, 4, 9, 3, 4, 4), 16: (16, 5, 10, 3, 5, 5),
}
IDS = sorted(TABLE_1)
N_RANDOM = 2000


def mission_path(i: int) -> Path:
    return MISSIONS / f"dataset-{i:02d}.json"


def plan_path(i: int) -> Path:
    return MISSIONS / f"dataset-{i:02d}.plan.json"


@lru_cache(maxsize=None)
def mission_of(i: int) -> Mission:
    return load_mission(mission_path(i))


@lru_cache(maxsize=None)
def fitness_of(i: int) -> Fitness:
    return Fitness.of(mission_of(i))


@pytest.mark.parametrize("i", IDS)
def test_counts_match_table_1(i: int) -> None:
    """Each dataset loads through `load_mission` and has exactly the counts of Table 1."""
    m = mission_of(i)
    counts = (len(m.tasks), sum(t.multi_uav for t in m.tasks), len(m.uavs), len(m.ground_stations),
              len(m.no_fly_zones), len(m.time_dependencies))
    assert counts == TABLE_1[i]


@pytest.mark.parametrize("i", IDS)
def test_bundled_plan_is_valid(i: int) -> None:
    """The bundled plan loads through `load_plan` and violates no constraint of the real fitness;
    the objectives written next to it (and in missions/README.md) are the ones it scores."""
    genomes = load_plan(mission_of(i), plan_path(i))
    evaluation = fitness_of(i).evaluate(genomes)
    assert evaluation.violations[0].tolist() == [0] * evaluation.violations.shape[1]
    recorded = json.loads(plan_path(i).read_text())["objectives"]
    for name, value in zip(OBJECTIVES, evaluation.objectives[0]):
        assert value == pytest.approx(recorded[name], rel=1e-4, abs=1e-3), name


@pytest.mark.parametrize("i", IDS)
def test_realistic_shape(i: int) -> None:
    """Every dataset lies in the region, has relief, mixes UAV types and sensors, and its no-fly
    zones lie across legs of the known plan (a straight route would enter them)."""
    m = mission_of(i)
    west, south, east, north = REGION_BOUNDS
    lonlat = m.all_lonlat()
    assert (lonlat[:, 0] > west).all() and (lonlat[:, 0] < east).all()
    assert (lonlat[:, 1] > south).all() and (lonlat[:, 1] < north).all()
    assert m.terrain is not None and np.ptp(m.terrain.elevation_ft) > 3000.0
    assert len({u.type for u in m.uavs}) == min(len(m.uavs), 4)
    assert {u.type for u in m.uavs} <= {"MALE", "HALE", "UCAV", "URAV"}
    assert set(m.sensor_types) <= {"EOIR", "SAR", "ISAR", "MPR"}
    geometry = MissionGeometry.of(m)
    genomes = load_plan(m, plan_path(i))
    legs: list[shapely.LineString] = []
    for u in range(len(m.uavs)):
        tasks = [int(t) for t in genomes.order[0] if genomes.assign[0, t, u]]
        points = [geometry.base_xy[u]]
        for t in tasks:
            points += [geometry.entry_xy[t], geometry.exit_xy[t]]
        points.append(geometry.base_xy[u])
        legs += [shapely.LineString([a, b]) for a, b in zip(points[:-1], points[1:]) if not np.allclose(a, b)]
    for zone in geometry.grown_nfz:
        assert any(leg.relate_pattern(zone, "T********") for leg in legs)


def test_harder_as_the_id_grows() -> None:
    """Harder datasets have more constraints that bind: the mean violation count of uniform
    random plans grows from the first four datasets to the last four."""
    means = {}
    for i in (1, 2, 3, 4, 13, 14, 15, 16):
        space = fitness_of(i).space
        genomes = uniform_genomes(space, 500, np.random.default_rng(i))
        means[i] = float(fitness_of(i).evaluate(genomes).total.mean())
    assert max(means[i] for i in (1, 2, 3, 4)) < min(means[i] for i in (13, 14, 15, 16))


@pytest.mark.parametrize("i", [12, 13, 14, 15, 16])
def test_random_plans_are_almost_never_valid(i: int) -> None:
    """On the large datasets at most 0.1 % of 2,000 uniformly random plans is valid."""
    space = fitness_of(i).space
    genomes = uniform_genomes(space, N_RANDOM, np.random.default_rng(1000 + i))
    valid = int(fitness_of(i).evaluate(genomes).valid.sum())
    assert valid <= N_RANDOM // 1000


@pytest.mark.parametrize("i", [1, 2])
def test_regenerating_reproduces_the_bundled_files(i: int) -> None:
    """`generate_dataset` from the recorded seed gives the bundled mission byte for byte, and
    the bundled plan's alleles."""
    recorded = json.loads(plan_path(i).read_text())
    generated = generate_dataset(i, int(recorded["generated"]["seed"]))
    assert to_json(generated.mission) == mission_path(i).read_text(encoding="utf-8")
    alleles = {k: v for k, v in recorded.items() if k in ("format", "tasks", "order", "gcs", "return_profiles")}
    assert generated.plan == alleles
