"""Missions of the bundled kind at any size (`missions.generator.generate_mission`, `wrnsga
generate --tasks N --uavs M`): the planted plan is valid by the real fitness, the output is a
pure function of the sizes and the seed, and the profile-flip repair works."""
from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from common.files.mission_file import load_mission, mission_from_dict
from common.files.plan_file import plan_from_dict
from common.fitness.evaluator import Fitness
from missions.generator import (
    GeneratedDataset,
    GenerationError,
    generate_mission,
    repair_profiles,
    to_json,
)
from wrnsga.cli import app

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


@cache
def _generated(tasks: int, uavs: int, seed: int) -> GeneratedDataset:
    return generate_mission(tasks, uavs, seed)


def test_the_planted_plan_is_valid_and_the_counts_are_as_asked() -> None:
    generated = _generated(8, 4, 1)
    mission = mission_from_dict(generated.mission, "generated")
    assert (len(mission.tasks), len(mission.uavs)) == (8, 4)
    assert len(generated.mission["time_dependencies"]) == 2  # type: ignore[arg-type]
    assert generated.mission["vehicle_dependencies"] and sum("window_s" in t for t in generated.mission["tasks"]) >= 6  # type: ignore[union-attr, operator]
    evaluation = Fitness.of(mission).evaluate(plan_from_dict(mission, generated.plan, "planted"))
    assert int(evaluation.total[0]) == 0
    assert generated.generated["tasks"] == 8 and generated.generated["seed"] == 1


def test_same_sizes_and_seed_same_bytes_another_seed_another_mission() -> None:
    again = generate_mission(8, 4, 1)
    assert to_json(again.mission) == to_json(_generated(8, 4, 1).mission)
    assert to_json(again.plan) == to_json(_generated(8, 4, 1).plan)
    assert to_json(_generated(8, 4, 2).mission) != to_json(again.mission)


def test_sizes_out_of_range_are_refused() -> None:
    with pytest.raises(GenerationError, match="must lie in"):
        generate_mission(1, 4)


def test_a_profile_flip_that_breaks_a_plan_is_repaired() -> None:
    """Among the single profile flips of dataset 16's valid plan, the first that makes it invalid
    is undone by `repair_profiles`: the plan it returns is valid."""
    mission = load_mission(MISSIONS / "dataset-16.json")
    fitness = Fitness.of(mission)
    plan = plan_from_dict(mission, json.loads((MISSIONS / "dataset-16.plan.json").read_text()), "bundled")
    legs = list(zip(*np.nonzero(plan.assign[0])))
    trial = plan.take(np.zeros(len(legs), dtype=np.int64))
    for i, (t, u) in enumerate(legs):
        trial.path_profile[i, t, u] ^= 1
    broken = np.flatnonzero(np.asarray(fitness.evaluate(trial).total) > 0)
    assert broken.size, "no single flip breaks the plan: the test proves nothing"
    repaired = repair_profiles(fitness, trial.take([int(broken[0])]), 4)
    assert repaired is not None
    genomes, flips = repaired
    assert flips >= 1 and int(fitness.evaluate(genomes).total[0]) == 0


def test_cli_writes_the_mission_and_its_plan(tmp_path: Path) -> None:
    out = tmp_path / "eight.json"
    result = CliRunner().invoke(app, ["generate", "--tasks", "8", "--uavs", "4", "--seed", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_text(encoding="utf-8") == to_json(_generated(8, 4, 1).mission)
    plan = json.loads((tmp_path / "eight.plan.json").read_text())
    assert plan["generated"]["tasks"] == 8 and "objectives" in plan
    assert CliRunner().invoke(app, ["validate", str(out)]).exit_code == 0


@pytest.mark.parametrize("args", [
    ["generate", "--tasks", "8", "--out", "x.json"],
    ["generate", "--tasks", "8", "--uavs", "4"],
    ["generate", "--tasks", "8", "--uavs", "4", "--dataset", "1", "--out", "x.json"],
    ["generate", "--tasks", "1", "--uavs", "4", "--out", "x.json"],
])
def test_cli_usage_errors(args: list[str]) -> None:
    assert CliRunner().invoke(app, args).exit_code == 2
