"""Tests of `common.files.plan_file`: `wrnsga-plan/1` to Genomes and back, and every kind of bad plan
refused with its JSON path. Plans are checked against `tests/data/tiny.json`."""
from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from common.mission.encoding import Genomes
from common.errors import PlanError, Problem
from common.files.mission_file import load_mission
from common.mission.model import Mission
from common.files.plan_file import PLAN_FORMAT, load_plan, plan_from_dict, plan_to_dict, write_plan

DATA = Path(__file__).resolve().parents[2] / "data"
PLAN = DATA / "tiny_plan.json"

Doc = dict[str, object]
Edit = Callable[[Doc], None]


@pytest.fixture(scope="module")
def mission() -> Mission:
    return load_mission(DATA / "tiny.json")


def plan_dict() -> Doc:
    return json.loads(PLAN.read_text())


def _set(path: list[str], value: object) -> Edit:
    def edit(data: Doc) -> None:
        node: object = data
        for key in path[:-1]:
            node = node[key]  # type: ignore[index]
        node[path[-1]] = value  # type: ignore[index]

    return edit


def _delete(path: list[str]) -> Edit:
    def edit(data: Doc) -> None:
        node: object = data
        for key in path[:-1]:
            node = node[key]  # type: ignore[index]
        del node[path[-1]]  # type: ignore[attr-defined]

    return edit


def problems_of(mission: Mission, data: object) -> list[Problem]:
    with pytest.raises(PlanError) as caught:
        plan_from_dict(mission, data, "test")
    return caught.value.problems


def test_tiny_plan_arrays_by_hand(mission: Mission) -> None:
    """tiny_plan.json: t1 by u2 (min, EOIR); t2 by u1 (max, EOIR) and u2 (min, EOIR); t3 by u1
    (min, SAR); order t1 t2 t3; both UAVs on g1; u1 returns min, u2 max. Sensor 0 = EOIR,
    1 = SAR (mission.sensor_types)."""
    genomes = load_plan(mission, PLAN)
    assert len(genomes) == 1
    assert genomes.assign[0].tolist() == [[False, True], [True, True], [True, False]]
    assert genomes.path_profile[0].tolist() == [[0, 0], [1, 0], [0, 0]]
    assert genomes.sensor[0].tolist() == [[-1, 0], [0, 0], [1, -1]]
    assert genomes.order[0].tolist() == [0, 1, 2]
    assert genomes.gcs[0].tolist() == [0, 0]
    assert genomes.return_profile[0].tolist() == [0, 1]
    assert genomes.shape_problems(3, 2, 1, 2) == []


def test_dict_plan_dict_round_trip(mission: Mission) -> None:
    """plan file -> Genomes -> dict gives back the file's content."""
    assert plan_to_dict(mission, plan_from_dict(mission, plan_dict(), "test")) == plan_dict()


def _random_plans(mission: Mission, n: int, seed: int) -> Genomes:
    """n random plans of the mission, arbitrary sensors included (valid format, not valid plans)."""
    rng = np.random.default_rng(seed)
    n_t, n_u = len(mission.tasks), len(mission.uavs)
    genomes = Genomes.empty(n, n_t, n_u)
    for i in range(n):
        for t, task in enumerate(mission.tasks):
            k = int(rng.integers(1, n_u + 1)) if task.multi_uav else 1
            uavs = rng.choice(n_u, size=k, replace=False)
            genomes.assign[i, t, uavs] = True
            genomes.path_profile[i, t, uavs] = rng.integers(0, 2, size=k)
            genomes.sensor[i, t, uavs] = rng.integers(0, len(mission.sensor_types), size=k)
        genomes.order[i] = rng.permutation(n_t)
        genomes.gcs[i] = rng.integers(0, len(mission.ground_stations), size=n_u)
        genomes.return_profile[i] = rng.integers(0, 2, size=n_u)
    return genomes


def test_plan_dict_plan_round_trip(mission: Mission) -> None:
    """Each of 50 random plans -> dict -> JSON text -> Genomes equals the plan's canonical form."""
    genomes = _random_plans(mission, 50, seed=7)
    for i in range(len(genomes)):
        text = json.dumps(plan_to_dict(mission, genomes, i))
        back = plan_from_dict(mission, json.loads(text), f"plan {i}")
        expected = genomes.take(slice(i, i + 1)).canonical()
        for name, array in back.as_arrays().items():
            assert np.array_equal(array, expected.as_arrays()[name]), (i, name)
            assert array.dtype == expected.as_arrays()[name].dtype, name


def test_non_canonical_genes_are_dropped(mission: Mission) -> None:
    """Profiles and sensors of unassigned pairs do not reach the file, and come back as defaults."""
    genomes = load_plan(mission, PLAN).copy()
    genomes.path_profile[0, 0, 0] = 1  # u1 is not on t1
    genomes.sensor[0, 0, 0] = 1
    back = plan_from_dict(mission, plan_to_dict(mission, genomes), "test")
    assert back.path_profile[0, 0, 0] == 0 and back.sensor[0, 0, 0] == -1


def test_write_then_load(mission: Mission, tmp_path: Path) -> None:
    """write_plan writes a file load_plan reads back to the same arrays."""
    genomes = _random_plans(mission, 3, seed=3)
    path = tmp_path / "plan.json"
    write_plan(mission, genomes, path, i=2)
    back = load_plan(mission, path)
    assert back.keys() == genomes.take([2]).keys()
    assert json.loads(path.read_text())["format"] == PLAN_FORMAT


def test_sensor_the_uav_lacks_is_not_a_format_error(mission: Mission) -> None:
    """u2 carries no SAR, yet a plan asking u2 for SAR on t2 loads: the fitness counts it."""
    data = plan_dict()
    data["tasks"]["t2"]["sensors"] = ["EOIR", "SAR"]  # type: ignore[index]
    genomes = plan_from_dict(mission, data, "test")
    assert genomes.sensor[0, 1].tolist() == [0, 1]


def test_extra_top_level_keys_are_ignored(mission: Mission) -> None:
    """A plan carrying e.g. its objectives still loads (tools may annotate plans)."""
    data = plan_dict()
    data["objectives"] = {"cost": 1.0}
    assert len(plan_from_dict(mission, data, "test")) == 1


BAD_CASES: list[tuple[str, Edit, str, str]] = [
    ("wrong format", _set(["format"], "wrnsga-plan/0"), "format", 'expected "wrnsga-plan/1"'),
    ("missing order", _delete(["order"]), "", "missing required key 'order'"),
    ("unknown task", _set(["tasks", "t9"], {"uavs": ["u1"], "profiles": ["min"], "sensors": ["EOIR"]}), "tasks.t9", "unknown task 't9'"),
    ("task missing", _delete(["tasks", "t3"]), "tasks.t3", "every task needs at least one UAV"),
    ("task with no uav", _set(["tasks", "t1"], {"uavs": [], "profiles": [], "sensors": []}), "tasks.t1.uavs", "at least one UAV"),
    ("unknown uav", _set(["tasks", "t1", "uavs"], ["u7"]), "tasks.t1.uavs[0]", "unknown UAV 'u7'"),
    ("uav twice", _set(["tasks", "t2", "uavs"], ["u1", "u1"]), "tasks.t2.uavs[1]", "UAV 'u1' is listed twice"),
    ("two uavs on single task", _set(["tasks", "t1"], {"uavs": ["u1", "u2"], "profiles": ["min", "min"], "sensors": ["EOIR", "EOIR"]}), "tasks.t1.uavs", "not multi_uav"),
    ("profiles too short", _set(["tasks", "t2", "profiles"], ["min"]), "tasks.t2.profiles", "expected 2 entries"),
    ("sensors too long", _set(["tasks", "t3", "sensors"], ["SAR", "SAR"]), "tasks.t3.sensors", "expected 1 entries"),
    ("unknown profile", _set(["tasks", "t2", "profiles"], ["min", "fast"]), "tasks.t2.profiles[1]", 'expected one of "min", "max"'),
    ("unknown sensor", _set(["tasks", "t2", "sensors"], ["EOIR", "LIDAR"]), "tasks.t2.sensors[1]", "unknown sensor type 'LIDAR'"),
    ("unknown key in task entry", _set(["tasks", "t1", "profile"], "min"), "tasks.t1.profile", "unknown key"),
    ("order repeats a task", _set(["order"], ["t1", "t2", "t1"]), "order[2]", "task 't1' appears twice"),
    ("order misses a task", _set(["order"], ["t1", "t2"]), "order", "missing 't3'"),
    ("order unknown task", _set(["order"], ["t1", "t2", "t3", "t4"]), "order[3]", "unknown task 't4'"),
    ("gcs missing a uav", _delete(["gcs", "u2"]), "gcs.u2", "every UAV needs one"),
    ("gcs unknown station", _set(["gcs", "u1"], "g5"), "gcs.u1", "unknown ground station 'g5'"),
    ("gcs unknown uav", _set(["gcs", "u5"], "g1"), "gcs.u5", "unknown UAV 'u5'"),
    ("return missing a uav", _delete(["return_profiles", "u1"]), "return_profiles.u1", "every UAV needs one"),
    ("return unknown profile", _set(["return_profiles", "u2"], "slow"), "return_profiles.u2", "expected one of"),
    ("return unknown uav", _set(["return_profiles", "x"], "min"), "return_profiles.x", "unknown UAV 'x'"),
    ("uavs not a list", _set(["tasks", "t1", "uavs"], "u1"), "tasks.t1.uavs", "expected an array"),
]


@pytest.mark.parametrize(("edit", "path", "message"), [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES])
def test_each_kind_of_bad_plan_is_refused_at_its_path(mission: Mission, edit: Edit, path: str, message: str) -> None:
    """One edit of tiny_plan.json makes it a PlanError with a problem at exactly that path."""
    data = plan_dict()
    edit(data)
    problems = problems_of(mission, data)
    assert any(p.path == path and message in p.message for p in problems), [str(p) for p in problems]


def test_every_plan_problem_is_reported_at_once(mission: Mission) -> None:
    """Four independent mistakes give four problems in one PlanError."""
    data = copy.deepcopy(plan_dict())
    data["order"] = ["t1", "t1", "t3"]
    data["tasks"]["t2"]["uavs"] = ["u1", "u9"]  # type: ignore[index]
    del data["gcs"]["u1"]  # type: ignore[attr-defined]
    data["return_profiles"]["u2"] = "fast"  # type: ignore[index]
    paths = {p.path for p in problems_of(mission, data)}
    assert {"order[1]", "order", "tasks.t2.uavs[1]", "gcs.u1", "return_profiles.u2"} <= paths


def test_top_level_must_be_an_object(mission: Mission) -> None:
    """A plan that is a JSON array is refused with one problem."""
    (problem,) = problems_of(mission, [])
    assert "expected a JSON object" in problem.message


def test_malformed_plan_file(mission: Mission, tmp_path: Path) -> None:
    """A JSON syntax error in a plan file is a PlanError with line and column; so is a missing file."""
    path = tmp_path / "plan.json"
    path.write_text('{"format": "wrnsga-plan/1",\n "tasks": {,}}')
    with pytest.raises(PlanError, match="line 2, column 12"):
        load_plan(mission, path)
    with pytest.raises(PlanError, match="no such file"):
        load_plan(mission, tmp_path / "absent.json")


def test_plan_to_dict_refuses_arrays_that_are_no_plan(mission: Mission) -> None:
    """Genomes with an unassigned task or a bad sensor index cannot be written as a plan."""
    genomes = load_plan(mission, PLAN).copy()
    genomes.assign[0, 0] = False
    with pytest.raises(PlanError, match="every task needs at least one UAV"):
        plan_to_dict(mission, genomes)
    wrong = Genomes.empty(1, 4, 2)
    with pytest.raises(PlanError, match="expected shape"):
        plan_to_dict(mission, wrong)
