"""Tests of `common.feasibility.greedy`: the greedy serial schedule plans what the kernel flies
(its start times are the kernel's earliest schedule) and keeps the GCSs' type and capacity."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from common.feasibility.core import TICKS_PER_S, Core
from common.feasibility.greedy import greedy_plans
from common.feasibility.seed import TASKS_PER_BUDGET, scaled_budget
from common.files.mission_file import load_mission
from common.fitness.evaluator import FAMILIES, Fitness

MISSIONS = Path(__file__).resolve().parents[3] / "missions"


@pytest.fixture(scope="module")
def dataset_16() -> Fitness:
    return Fitness.of(load_mission(MISSIONS / "dataset-16.json"))


def test_greedy_start_times_are_the_kernels_earliest_schedule(dataset_16: Fitness) -> None:
    """Every greedy plan whose schedule settles has the hinted start times the kernel flies
    (within a tick's rounding per leg): a later task's dependency that pushes an earlier one
    is propagated (before, such pushes put the greedy's times hours from the flown ones)."""
    core = Core.of(dataset_16, flown=True)
    plans, hints = greedy_plans(core, 6, np.random.default_rng(3))
    ids = [task.id for task in dataset_16.mission.tasks]
    temporal = dataset_16.evaluate(plans).violations[:, FAMILIES.index("temporal")]
    settled = [i for i in range(len(hints)) if temporal[i] == 0]  # an unsettled one has no earliest schedule
    assert settled
    for i in settled:
        hint = hints[i]
        flown = {task["task"]: task["start_s"] for uav in dataset_16.timeline(plans, i)["timeline"] for task in uav["tasks"]}
        for t, task_id in enumerate(ids):
            assert abs(hint.start_ticks[t] / TICKS_PER_S - flown[task_id]) <= core.n_tasks * 0.1 + 1e-6, (i, task_id)


def test_greedy_plans_keep_gcs_type_and_capacity(dataset_16: Fitness) -> None:
    core = Core.of(dataset_16, flown=True)
    plans, _ = greedy_plans(core, 8, np.random.default_rng(1))
    violations = dataset_16.evaluate(plans).violations
    for family in ("gcs_type", "gcs_capacity"):
        assert (violations[:, FAMILIES.index(family)] == 0).all(), family


def test_the_seed_budget_grows_with_the_mission() -> None:
    assert scaled_budget(2.0, 8) == 2.0
    assert scaled_budget(2.0, TASKS_PER_BUDGET) == 2.0
    assert scaled_budget(2.0, 48) == pytest.approx(6.0)
    assert scaled_budget(0.5, 96) == pytest.approx(3.0)
