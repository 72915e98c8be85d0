"""`wrnsga evaluate`: JSON report of a plan; bad files refused with exit status 2."""
from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from common.fitness.evaluator import FAMILIES, OBJECTIVES
from wrnsga.cli import app

ROOT = Path(__file__).resolve().parents[2]
MISSION = ROOT / "missions" / "dataset-03.json"
PLAN = ROOT / "missions" / "dataset-03.plan.json"
runner = CliRunner()


def _report(*args: str) -> dict:
    result = runner.invoke(app, ["evaluate", *args])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_bundled_plan_report_lists_every_family_and_objective():
    """The report of a valid plan has every family at zero, all seven objectives and a timeline
    with one entry per used UAV whose times are ordered."""
    report = _report(str(MISSION), str(PLAN))
    assert report["valid"] is True
    assert report["violations"] == {"total": 0, "by_family": {f: 0 for f in FAMILIES}, "amounts": {}, "cv": 0.0,
                                    "instances": []}
    assert set(report["objectives"]) == set(OBJECTIVES)
    assert len(report["timeline"]) == report["objectives"]["uavs"]
    for uav in report["timeline"]:
        times = [uav["takeoff_s"]]
        for task in uav["tasks"]:
            times += [task["departure_s"], task["start_s"], task["end_s"]]
        times.append(uav["landing_s"])
        assert times == sorted(times)
        assert uav["fuel_left_kg"] >= 0


def test_theta_star_routes_are_never_shorter():
    """With the paper's Theta* the same plan flies at least as far as with exact routes."""
    exact = _report(str(MISSION), str(PLAN))["objectives"]["distance_nm"]
    theta = _report(str(MISSION), str(PLAN), "--routes", "theta")["objectives"]["distance_nm"]
    assert theta >= exact - 1e-9


def test_strict_exits_one_for_an_invalid_plan(tmp_path):
    """--strict turns a plan that breaks a constraint into exit status 1 (the JSON still prints)."""
    plan = json.loads(PLAN.read_text())
    first_task = next(iter(plan["tasks"]))
    plan["tasks"][first_task]["sensors"] = ["ISAR" if s != "ISAR" else "EOIR" for s in plan["tasks"][first_task]["sensors"]]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    result = runner.invoke(app, ["evaluate", str(MISSION), str(path), "--strict"])
    assert result.exit_code == 1, result.output
    violations = json.loads(result.stdout)["violations"]
    assert violations["by_family"]["sensor"] >= 1
    # every instance is named: the swapped sensors, with the task and UAV they belong to
    sensors = [i for i in violations["instances"] if i["family"] == "sensor"]
    assert len(sensors) == violations["by_family"]["sensor"]
    assert all(i["tasks"] == [first_task] and "cannot do it" in i["message"] for i in sensors)
    assert violations["cv"] > 0 and violations["amounts"]["sensor"] == len(sensors)


def test_plan_naming_an_unknown_uav_is_refused(tmp_path):
    """A plan that names a UAV the mission lacks: exit 2 and the JSON path of the problem."""
    plan = json.loads(PLAN.read_text())
    first_task = next(iter(plan["tasks"]))
    plan["tasks"][first_task]["uavs"][0] = "no-such-uav"
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    result = runner.invoke(app, ["evaluate", str(MISSION), str(path)])
    assert result.exit_code == 2
    assert f"tasks.{first_task}.uavs[0]: unknown UAV 'no-such-uav'" in result.output
