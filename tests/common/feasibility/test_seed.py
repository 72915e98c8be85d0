"""Tests of `common.feasibility.seed` and its hook in the engine: seeded runs of the hardest
bundled dataset hold a valid plan from generation 0, reproducibly."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from common.feasibility.core import Core
from common.feasibility.greedy import greedy_plans
from common.feasibility.seed import seed_plans
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from common.search.strategies import StrategyMix
from island.engine import Engine, EngineSettings

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
DATA = Path(__file__).resolve().parents[2] / "data"


@pytest.fixture(scope="module")
def dataset_16() -> Fitness:
    return Fitness.of(load_mission(MISSIONS / "dataset-16.json"))


@pytest.mark.slow
def test_a_seeded_run_of_dataset_16_is_valid_from_generation_0_and_reproducible(dataset_16: Fitness) -> None:
    """Dataset 16, seed 1: its random generation 0 holds no valid plan (seeding off), the
    seeded one does; and the engine's seed plans are those a second call with the same seed
    and budget makes (deterministic time, one worker, a fixed solver seed)."""
    mix = StrategyMix.paper_best()
    unseeded = Engine(dataset_16, mix, EngineSettings(max_generations=1), seed=1).step()
    assert unseeded.valid_plans == 0
    engine = Engine(dataset_16, mix, EngineSettings(max_generations=1, cp_seed_s=2.0), seed=1)
    report = engine.step()
    assert report.valid_plans > 0 and report.first_valid_generation == 0
    seeding = engine.seeding
    assert seeding is not None and seeding.valid > 0 and seeding.deterministic_s <= 2.0 + 0.05
    again = seed_plans(dataset_16, 2.0, 1)
    assert again.genomes.keys() == seeding.genomes.keys()
    assert again.statuses == seeding.statuses


def test_the_greedy_seeder_follows_its_generator() -> None:
    """Same generator seed, same greedy plans; another seed, other plans; every plan fits the
    mission and gives every task a UAV."""
    fitness = Fitness.of(load_mission(DATA / "tiny.json"))
    core = Core.of(fitness, flown=True)
    first, _ = greedy_plans(core, 8, np.random.default_rng(1))
    again, _ = greedy_plans(core, 8, np.random.default_rng(1))
    other, _ = greedy_plans(core, 8, np.random.default_rng(2))
    space = fitness.space
    assert first.shape_problems(space.n_tasks, space.n_uavs, space.n_gcs, space.n_sensor_types) == []
    assert first.keys() == again.keys()
    assert first.keys() != other.keys()


def test_seeding_is_asked_for_only_when_generation_0_has_no_valid_plan() -> None:
    """tiny.json's random generation 0 holds valid plans: no seeding runs, and the run is the
    unseeded one (same population)."""
    fitness = Fitness.of(load_mission(DATA / "tiny.json"))
    mix = StrategyMix.paper_best()
    seeded = Engine(fitness, mix, EngineSettings(offspring_size=60, cp_seed_s=2.0), seed=3)
    plain = Engine(fitness, mix, EngineSettings(offspring_size=60), seed=3)
    assert seeded.step().valid_plans > 0
    plain.step()
    assert seeded.seeding is None
    assert seeded.population().genomes.keys() == plain.population().genomes.keys()
