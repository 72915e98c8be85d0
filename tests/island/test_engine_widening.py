"""A run whose epsilon archive outgrows `archive_max_plans` (island/engine.py, wrnsga.solve):
its front stays within the cap, the widenings are in summary.json by generation, the same seed
gives the same front and widenings, and a snapshot resumes with the widened boxes."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import wrnsga
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from common.search.strategies import StrategyMix
from island.engine import Engine, EngineSettings

MISSION = Path(__file__).resolve().parents[2] / "missions" / "dataset-01.json"


def test_a_capped_run_widens_within_the_cap_and_reproducibly() -> None:
    first = wrnsga.solve(MISSION, seed=3, max_generations=25, archive_max_plans=6)
    second = wrnsga.solve(MISSION, seed=3, max_generations=25, archive_max_plans=6)
    archive = first.summary["archive"]
    assert archive["widenings"], "the cap was never reached: the test proves nothing"
    assert len(first.front) <= 6
    assert all(0 <= w["step"] <= first.summary["generations"] for w in archive["widenings"])
    assert archive["final_epsilon"]["cost"] == archive["epsilon"]["cost"] * 2 ** len(archive["widenings"])
    assert archive["widenings"] == second.summary["archive"]["widenings"]
    np.testing.assert_array_equal(first.front.objectives, second.front.objectives)
    assert first.summary["settings"]["archive_max_plans"] == 6


def test_a_snapshot_resumes_with_the_widened_boxes() -> None:
    fitness = Fitness.of(load_mission(MISSION))
    settings = EngineSettings(max_generations=30, archive_max_plans=6)
    engine = Engine(fitness, StrategyMix.paper_best(), settings, seed=3)
    while engine.generation < 15:
        engine.step()
    names = [f"o{i}" for i in range(7)]
    assert engine.archive_summary(names)["widenings"], "no widening before the snapshot: the test proves less"
    resumed = Engine.restore(fitness, engine.snapshot())
    for _ in range(10):
        engine.step()
        resumed.step()
    assert engine.archive_summary(names) == resumed.archive_summary(names)
    np.testing.assert_array_equal(engine.front().objectives, resumed.front().objectives)


def test_a_negative_cap_is_refused() -> None:
    with pytest.raises(ValueError, match="archive_max_plans"):
        EngineSettings(archive_max_plans=-1)
