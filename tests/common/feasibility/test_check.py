"""Tests of `common.feasibility.check`: missions made impossible on purpose are proved
infeasible with the conflicting constraints named; possible ones are feasible."""
from __future__ import annotations

from pathlib import Path

import pytest
from builders import build, mission_dict, task, uav

from common.feasibility.check import Feasibility, check_feasibility
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness

DATA = Path(__file__).resolve().parents[2] / "data"
BUDGET_S = 2.0


def _check(**overrides: object) -> tuple[Feasibility, tuple[str, ...]]:
    report = check_feasibility(Fitness.of(build(mission_dict(**overrides))), BUDGET_S)
    return report.status, report.conflicts


def test_a_cycle_of_before_relations_is_infeasible_and_named() -> None:
    """t1 before t2 before t3 before t1 cannot hold: the three dependencies are the conflict."""
    tasks = [task("t1", (-3.0, 40.5)), task("t2", (-2.8, 40.5)), task("t3", (-2.6, 40.5))]
    deps = [{"a": "t1", "relation": "before", "b": "t2"}, {"a": "t2", "relation": "before", "b": "t3"},
            {"a": "t3", "relation": "before", "b": "t1"}]
    status, conflicts = _check(tasks=tasks, time_dependencies=deps)
    assert status is Feasibility.INFEASIBLE
    assert set(conflicts) == {"time dependency t1 before t2", "time dependency t2 before t3",
                              "time dependency t3 before t1"}


def test_a_window_that_closes_before_any_uav_arrives_is_infeasible() -> None:
    """The task is 60 NM from the only base; at 200 kn the UAV needs 18 min (1,080 s) and more
    to climb, so a window [0, 900 s] for a 100 s task cannot be met: the window is named."""
    status, conflicts = _check(tasks=[task("t1", duration_s=100.0, window_s=[0.0, 900.0])])
    assert status is Feasibility.INFEASIBLE
    assert conflicts == ("window of t1 [0 s, 900 s]",)


def test_equals_between_tasks_of_different_durations_is_infeasible() -> None:
    """`t1 equals t2` needs equal starts and ends; single-UAV tasks of 1,200 s and 600 s
    cannot have them: the dependency alone is the conflict."""
    tasks = [task("t1", duration_s=1200.0), task("t2", (-2.9, 40.5), duration_s=600.0)]
    status, conflicts = _check(uavs=[uav("u1"), uav("u2", (-2.9, 39.5))], tasks=tasks,
                               time_dependencies=[{"a": "t1", "relation": "equals", "b": "t2"}])
    assert status is Feasibility.INFEASIBLE
    assert conflicts == ("time dependency t1 equals t2",)


def test_a_window_shorter_than_its_task_is_infeasible() -> None:
    """A 1,200 s single-UAV task in a 600 s window: the window is the conflict."""
    status, conflicts = _check(tasks=[task("t1", duration_s=1200.0, window_s=[5000.0, 5600.0])])
    assert status is Feasibility.INFEASIBLE
    assert conflicts == ("window of t1 [5000 s, 5600 s]",)


def test_a_task_no_uav_can_do_is_infeasible_without_the_solver() -> None:
    """No UAV carries SAR: the task is named, and CP-SAT is not even asked (0 deterministic s)."""
    report = check_feasibility(Fitness.of(build(mission_dict(tasks=[task("t1", sensors=["SAR"])]))), BUDGET_S)
    assert report.status is Feasibility.INFEASIBLE
    assert report.deterministic_s == 0.0
    assert report.conflicts == ("task t1: no UAV carries an accepted sensor and flies at its altitude",)


def test_possible_missions_are_feasible() -> None:
    """The default hand-made mission and tests/data/tiny.json (windows, a dependency, a
    multi-UAV task) are feasible, with no conflict named."""
    assert _check() == (Feasibility.FEASIBLE, ())
    report = check_feasibility(Fitness.of(load_mission(DATA / "tiny.json")), BUDGET_S)
    assert (report.status, report.conflicts) == (Feasibility.FEASIBLE, ())


@pytest.mark.slow
def test_the_bundled_hard_dataset_is_feasible_within_the_default_budget() -> None:
    """Dataset 16 (the paper's hardest) is decided feasible within 2 deterministic s."""
    mission = Path(__file__).resolve().parents[3] / "missions" / "dataset-16.json"
    report = check_feasibility(Fitness.of(load_mission(mission)), BUDGET_S)
    assert report.status is Feasibility.FEASIBLE
    assert report.deterministic_s <= BUDGET_S
