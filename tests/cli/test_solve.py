"""Tests of `wrnsga solve` through Typer's CliRunner and one real subprocess."""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from common.fitness.evaluator import FAMILIES, OBJECTIVES
from common.reports.outputs import EXACT_HV_MAX_POINTS
from wrnsga.cli import app

DATA = Path(__file__).resolve().parents[1] / "data"
REPO = Path(__file__).resolve().parents[2]


def _small_mission() -> Path:
    """Dataset 1 of the paper when it exists, else the tiny test mission."""
    dataset = REPO / "missions" / "dataset-01.json"
    return dataset if dataset.exists() else DATA / "tiny.json"


def _solve(*args: str) -> "object":
    return CliRunner().invoke(app, ["solve", *args], catch_exceptions=False)


def test_solve_finds_valid_plans_and_writes_the_files(tmp_path: Path) -> None:
    """On a small mission solve exits 0, finds valid plans within 100 generations, and writes
    front.json (wrnsga-plan/1 plans with named objectives and per-family violations),
    front.csv (plan index + seven objectives, one row per plan) and summary.json (every
    required key, hypervolume with bounds and reference point)."""
    out = tmp_path / "run"
    result = _solve(str(_small_mission()), "--out", str(out), "--seed", "1", "--max-generations", "100")
    assert result.exit_code == 0, result.output
    assert "non-dominated valid plans" in result.output
    summary = json.loads((out / "summary.json").read_text())
    for key in ("mission", "settings", "seed", "generations", "evaluations", "wall_time_s", "converged",
                "valid_plans", "hypervolume", "first_valid_generation"):
        assert key in summary, key
    assert summary["seed"] == 1
    assert summary["valid_plans"] > 0
    assert summary["first_valid_generation"] is not None and summary["first_valid_generation"] <= 100
    assert summary["generations"] <= 100
    assert summary["settings"]["strategies"] == {"nus": "geometric", "dus": "harmonic", "dgs": "harmonic"}
    assert summary["settings"]["population_size"] == 30 and summary["settings"]["offspring_size"] == 300
    hv = summary["hypervolume"]
    assert 0.0 <= hv["value"] <= 1.0
    assert hv["exact"] == (summary["valid_plans"] <= EXACT_HV_MAX_POINTS) and hv["method"]
    assert set(hv["ideal"]) == set(OBJECTIVES) and set(hv["reference_point"].values()) == {1.1}
    archive = summary["archive"]
    assert archive["kind"] == "epsilon" and list(archive["epsilon"]) == list(OBJECTIVES)
    assert all(value > 0 for value in archive["epsilon"].values()) and list(archive["anchors"]) == list(OBJECTIVES)
    front = json.loads((out / "front.json").read_text())
    assert len(front["plans"]) == summary["valid_plans"] == summary["front_size"]
    for plan in front["plans"]:
        assert plan["plan"]["format"] == "wrnsga-plan/1"
        assert list(plan["objectives"]) == list(OBJECTIVES)
        assert plan["valid"] and plan["violations"]["total"] == 0
        assert list(plan["violations"]["by_family"]) == list(FAMILIES)
    rows = list(csv.reader((out / "front.csv").open()))
    assert rows[0] == ["plan", *OBJECTIVES]
    assert len(rows) - 1 == len(front["plans"])
    first = front["plans"][0]["objectives"]
    assert float(rows[1][1]) == pytest.approx(first["cost"])
    assert not list(out.glob(".*.tmp")), "temporary files left behind"


def test_the_epsilon_archive_stops_the_run_where_the_full_one_does_not(tmp_path: Path) -> None:
    """Dataset 3 at 12 + 40 keeps gaining plans: with `--archive full` (the paper's rule) it
    runs all 200 generations; with the default epsilon archive it stops by epsilon-progress
    sooner, with far fewer plans; summary.json says which rule stopped each and which archive
    (with its resolutions) each used; --epsilon sets a resolution by name, a bad one exits 2."""
    mission = str(REPO / "missions" / "dataset-03.json")
    small = ["--seed", "3", "--population-size", "12", "--offspring-size", "40", "--stall-generations", "3",
             "--max-generations", "200"]
    full, boxes, coarse = tmp_path / "full", tmp_path / "epsilon", tmp_path / "coarse"
    assert _solve(mission, "--out", str(full), *small, "--archive", "full").exit_code == 0
    assert _solve(mission, "--out", str(boxes), *small).exit_code == 0
    assert _solve(mission, "--out", str(coarse), *small, "--epsilon", "makespan_s=3600,fuel_kg=500").exit_code == 0
    full_summary = json.loads((full / "summary.json").read_text())
    summary = json.loads((boxes / "summary.json").read_text())
    coarse_summary = json.loads((coarse / "summary.json").read_text())
    assert full_summary["stopped_by"] == "max_generations" and full_summary["generations"] == 200
    assert full_summary["archive"] == {"kind": "full"}
    assert summary["stopped_by"] == "stall" and summary["converged"] and summary["generations"] < 200
    assert summary["front_size"] < full_summary["front_size"]
    assert coarse_summary["archive"]["epsilon"]["makespan_s"] == 3600 and coarse_summary["archive"]["epsilon"]["fuel_kg"] == 500
    assert coarse_summary["archive"]["epsilon"]["cost"] == summary["archive"]["epsilon"]["cost"]
    assert coarse_summary["front_size"] <= summary["front_size"]
    for bad in (["--epsilon", "fuel=5"], ["--epsilon", "fuel_kg=-1"], ["--archive", "full", "--epsilon", "fuel_kg=5"]):
        result = CliRunner().invoke(app, ["solve", mission, "--out", str(tmp_path / "bad"), *bad])
        assert result.exit_code == 2, bad


def test_same_seed_same_front_files(tmp_path: Path) -> None:
    """Two runs with the same seed write the same front.json."""
    texts = []
    for name in ("a", "b"):
        out = tmp_path / name
        result = _solve(str(DATA / "tiny.json"), "--out", str(out), "--seed", "7", "--max-generations", "15")
        assert result.exit_code == 0, result.output
        texts.append((out / "front.json").read_text())
    assert texts[0] == texts[1]


def test_thread_count_does_not_change_the_front(tmp_path: Path) -> None:
    """`--threads 1` and `--threads 3` of one seed write the same front.csv and front.json."""
    fronts = []
    for threads in ("1", "3"):
        out = tmp_path / threads
        result = _solve(str(DATA / "tiny.json"), "--out", str(out), "--seed", "7", "--max-generations", "15",
                        "--threads", threads)
        assert result.exit_code == 0, result.output
        fronts.append(((out / "front.csv").read_bytes(), (out / "front.json").read_bytes()))
    assert fronts[0] == fronts[1]
    assert _solve(str(DATA / "tiny.json"), "--out", str(tmp_path / "0"), "--threads", "0").exit_code == 2


def test_no_valid_plan_is_not_an_error(tmp_path: Path) -> None:
    """A mission no plan can satisfy (a 600 s task with a 10 s window), searched unseeded: exit 0, says so and
    names the family its plans break, writes the least-violating plans with their violations; HV 0, not
    converged, no first valid."""
    mission = json.loads((DATA / "tiny.json").read_text())
    mission["tasks"][0]["window_s"] = [0, 10]
    path = tmp_path / "impossible.json"
    path.write_text(json.dumps(mission))
    out = tmp_path / "run"
    # Unseeded: with the default seeding the feasibility check refuses it first (below).
    result = _solve(str(path), "--out", str(out), "--max-generations", "3", "--offspring-size", "40",
                    "--cp-seed-s", "0")
    assert result.exit_code == 0, result.output
    assert "no valid plan" in result.output
    n = len(json.loads((out / "front.json").read_text())["plans"])
    assert f"they break: temporal (in {n} of {n} plans)" in result.output  # the family is named
    summary = json.loads((out / "summary.json").read_text())
    assert summary["hypervolume"]["value"] == 0.0
    assert summary["valid_plans"] == 0 and summary["first_valid_generation"] is None
    assert summary["converged"] is False and summary["generations"] == 3
    front = json.loads((out / "front.json").read_text())
    assert front["valid"] is False and front["plans"]
    totals = {p["violations"]["total"] for p in front["plans"]}
    assert len(totals) == 1 and totals.pop() >= 1
    for plan in front["plans"]:
        assert plan["violations"]["by_family"]["temporal"] >= 1
        assert set(plan["objectives"].values()) == {None}
    rows = list(csv.reader((out / "front.csv").open()))
    assert all(cell == "" for row in rows[1:] for cell in row[1:])


def test_no_valid_plan_names_what_the_least_violating_plan_breaks(tmp_path: Path) -> None:
    """The same impossible mission, unseeded, under `--constraints cv --restart-after 1`: the run prints
    the instances of its least-violating plan (the late task, by how much), front.json carries
    every plan's instances, amounts and cv, summary.json the settings, and `wrnsga report`
    (exit 1, nothing to compare) repeats the instances."""
    mission = json.loads((DATA / "tiny.json").read_text())
    mission["tasks"][0]["window_s"] = [0, 10]
    task_id = mission["tasks"][0]["id"]
    path = tmp_path / "impossible.json"
    path.write_text(json.dumps(mission))
    out = tmp_path / "run"
    result = _solve(str(path), "--out", str(out), "--max-generations", "4", "--offspring-size", "40",
                    "--constraints", "cv", "--restart-after", "1", "--cp-seed-s", "0")
    assert result.exit_code == 0, result.output
    assert "breaks:" in result.output
    assert f"temporal: {task_id} (" in result.output and "its window closes at 10 s" in result.output
    front = json.loads((out / "front.json").read_text())
    for plan in front["plans"]:
        violations = plan["violations"]
        assert violations["cv"] > 0 and violations["amounts"]["temporal"] > 0
        assert len(violations["instances"]) == violations["total"]
        late = [i for i in violations["instances"] if i["tasks"] == [task_id] and i["family"] == "temporal"]
        assert late and late[0]["bound"] == 10.0 and late[0]["unit"] == "s"
    # Under cv the outcome speaks of cv and names the plan of least cv (the run's rule), not
    # the fewest violations.
    least = min(range(len(front["plans"])), key=lambda i: (front["plans"][i]["violations"]["cv"],
                                                           front["plans"][i]["violations"]["total"]))
    assert "least-violating plans (cv " in result.output and "violations each" not in result.output
    assert f"front.json plan {least} (cv " in result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["constraints"] == "cv" and summary["settings"]["restart_after"] == 1
    assert summary["restarts"] >= 1  # a tiny population on a plateau from the start
    report = CliRunner().invoke(app, ["report", str(out), "--out", str(tmp_path / "r.html")])
    assert report.exit_code == 1
    assert "no valid plan" in report.output and "its window closes at 10 s" in report.output
def test_a_provably_impossible_mission_exits_3_without_searching(tmp_path: Path) -> None:
    """With the default seeding, CP-SAT proves the 10 s window of a 600 s task impossible:
    exit 3, the window named, no search and nothing written."""
    mission = json.loads((DATA / "tiny.json").read_text())
    mission["tasks"][0]["window_s"] = [0, 10]
    path = tmp_path / "impossible.json"
    path.write_text(json.dumps(mission))
    out = tmp_path / "run"
    result = _solve(str(path), "--out", str(out), "--max-generations", "3")
    assert result.exit_code == 3, result.output
    assert f"window of {mission['tasks'][0]['id']} [0 s, 10 s]" in result.output
    assert "generation" not in result.output and not out.exists()


@pytest.mark.slow
def test_without_seeding_the_front_is_the_paper_engines_byte_for_byte(tmp_path: Path) -> None:
    """`--cp-seed-s 0` runs the engine as before the CP seed: dataset 4, seed 1, 60 generations
    writes tests/data/golden/dataset-04-seed-1-g60.front.csv (written by the code before it)
    byte for byte. So does the default seeding there: generation 0's random draw already holds
    valid plans, and seeds are asked for only when it holds none."""
    golden = (DATA / "golden" / "dataset-04-seed-1-g60.front.csv").read_bytes()
    for name, extra in (("off", ["--cp-seed-s", "0"]), ("default", [])):
        out = tmp_path / name
        result = _solve(str(REPO / "missions" / "dataset-04.json"), "--seed", "1", "--max-generations", "60",
                        "--out", str(out), *extra)
        assert result.exit_code == 0, result.output
        assert (out / "front.csv").read_bytes() == golden, name


def test_bad_mission_exits_2_with_its_problems(tmp_path: Path) -> None:
    """A malformed mission file: exit status 2, the MissionError's problems on stderr, no files."""
    out = tmp_path / "run"
    result = _solve(str(DATA / "malformed.json"), "--out", str(out))
    assert result.exit_code == 2
    assert "problem(s) in the mission file" in result.stderr
    assert not (out / "summary.json").exists()


def test_solve_writes_the_history(tmp_path: Path) -> None:
    """history.json (wrnsga-history/1): one row per generation 0..summary's `generations`, all
    island-0, evaluations growing; the last row's front size is the final front's and its
    valid plans the population's; the approximate hypervolume is measured every 10 generations
    and at the end (null between), in [0, 1], and the file says it is an estimate."""
    out = tmp_path / "run"
    result = _solve(str(DATA / "tiny.json"), "--out", str(out), "--seed", "3", "--max-generations", "25",
                    "--stall-generations", "100", "--offspring-size", "60")
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    history = json.loads((out / "history.json").read_text())
    assert history["format"] == "wrnsga-history/1"
    assert history["hypervolume"]["exact"] is False and "running bounds" in history["hypervolume"]["bounds"]
    rows = history["generations"]
    assert summary["generations"] == 25
    assert [r["generation"] for r in rows] == list(range(summary["generations"] + 1))
    assert {r["island"] for r in rows} == {"island-0"}
    assert rows[-1]["front_size"] == summary["front_size"] and rows[-1]["evaluations"] == summary["evaluations"]
    evaluations = [r["evaluations"] for r in rows]
    assert evaluations == sorted(evaluations) and evaluations[0] > 0
    measured = [r["generation"] for r in rows if r["hypervolume"] is not None]
    assert measured == [0, 10, 20, 25]
    assert all(0.0 <= r["hypervolume"] <= 1.0 for r in rows if r["hypervolume"] is not None)
    assert rows[-1]["hypervolume"] > 0.0  # tiny has valid plans by then


@pytest.mark.slow
def test_islands_option_runs_the_island_model(tmp_path: Path) -> None:
    """--islands 2 --in-process runs a coordinator and two islands over loopback Zenoh and
    writes the same files as one island, with both islands in summary.json."""
    result = _solve(str(DATA / "tiny.json"), "--out", str(tmp_path), "--islands", "2", "--in-process",
                    "--max-generations", "6", "--seed", "5")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["n_islands"] == 2 and len(summary["islands"]) == 2 and summary["seed"] == 5
    assert {p.name for p in tmp_path.iterdir()} >= {"front.json", "front.csv", "summary.json", "history.json"}
    assert "from 2 islands" in result.stdout


def test_solve_subprocess(tmp_path: Path) -> None:
    """The real entry point (`python -m wrnsga solve`) runs quietly when stderr is not a
    terminal (no progress bar) and writes summary.json."""
    out = tmp_path / "run"
    process = subprocess.run(
        [sys.executable, "-m", "wrnsga", "solve", str(DATA / "tiny.json"), "--out", str(out),
         "--max-generations", "5", "--offspring-size", "60"],
        capture_output=True, text=True, timeout=120, cwd=REPO,
    )
    assert process.returncode == 0, process.stderr
    assert process.stderr == ""
    assert json.loads((out / "summary.json").read_text())["generations"] <= 5
