"""The Python API (wrnsga/api.py): what README shows works as written, and the API writes
exactly what the command line writes."""
from __future__ import annotations

import json
import os
import re
import stat
import subprocess
import sys
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import wrnsga
from common.errors import InfeasibleMissionError, MissionError, PlanError
from common.fitness.evaluator import OBJECTIVES
from wrnsga.cli import app

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "tests" / "data" / "tiny.json"
WALL_CLOCK = ("wall_time_s", "precompute_s")


def _readme_python() -> str:
    """The first ```python block of README.md's "Python API" section."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    match = re.search(r"```python\n(.*?)```", section, flags=re.S)
    assert match, "README's Python API section has no python block"
    return match.group(1)


@pytest.mark.slow
def test_readme_example_runs_as_written(tmp_path: Path) -> None:
    """README's Python example runs unchanged (in a directory that has the repository's
    missions/, as a clone has), prints the front's size and saves what `wrnsga solve` saves."""
    (tmp_path / "missions").symlink_to(REPO / "missions")
    process = subprocess.run([sys.executable, "-c", _readme_python()], cwd=tmp_path, capture_output=True, text=True,
                             timeout=300)
    assert process.returncode == 0, process.stderr
    printed = re.search(r"(\d+) plans", process.stdout)
    assert printed, process.stdout
    saved = json.loads((tmp_path / "out" / "api" / "summary.json").read_text())
    assert saved["front_size"] == int(printed.group(1))
    assert {p.name for p in (tmp_path / "out" / "api").iterdir()} == {"front.json", "front.csv", "summary.json", "history.json"}


def test_public_names() -> None:
    """`wrnsga` names its API in __all__, and each name resolves."""
    assert set(wrnsga.__all__) >= {"load_mission", "evaluate", "solve", "SolveResult", "Front"}
    for name in wrnsga.__all__:
        assert getattr(wrnsga, name) is not None
    with pytest.raises(AttributeError):
        wrnsga.no_such_name  # noqa: B018


def _summary_without_clock(path: Path) -> dict[str, object]:
    summary = json.loads(path.read_text())
    for key in WALL_CLOCK:
        summary.pop(key)
    return summary


def test_save_writes_what_the_command_writes(tmp_path: Path) -> None:
    """`solve(...).save(DIR)` and `wrnsga solve --out DIR` with the same seed write the same
    front.csv and front.json byte for byte, and the same summary.json but for wall-clock times;
    the files are 0644 under umask 022."""
    previous = os.umask(0o022)
    try:
        result = wrnsga.solve(TINY, seed=4, max_generations=15)
        result.save(tmp_path / "api")
        cli = CliRunner().invoke(app, ["solve", str(TINY), "--seed", "4", "--max-generations", "15",
                                       "--out", str(tmp_path / "cli")])
    finally:
        os.umask(previous)
    assert cli.exit_code == 0, cli.output
    for name in ("front.csv", "front.json"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert _summary_without_clock(tmp_path / "api" / "summary.json") == _summary_without_clock(tmp_path / "cli" / "summary.json")
    for path in (tmp_path / "api").iterdir():
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path


def test_front_has_named_objective_columns() -> None:
    """The front's objectives are an (n, 7) array whose columns are front.csv's names; a
    column by name is that array's column; plans are wrnsga-plan/1 documents that evaluate
    to the same objectives."""
    mission = wrnsga.load_mission(TINY)
    result = wrnsga.solve(mission, seed=2, max_generations=10)
    front = result.front
    assert len(front) > 0 and front.objectives.shape == (len(front), 7)
    assert front.objective_names == OBJECTIVES
    np.testing.assert_array_equal(front["fuel_kg"], front.objectives[:, OBJECTIVES.index("fuel_kg")])
    with pytest.raises(KeyError, match="objectives are"):
        front["fuel"]
    first = front.plans[0]
    assert first["format"] == "wrnsga-plan/1"
    report = wrnsga.evaluate(mission, first)
    assert report["valid"] == bool(front.valid[0])
    if front.valid[0]:
        assert [report["objectives"][name] for name in OBJECTIVES] == pytest.approx(front.objectives[0].tolist())
    assert result.summary["front_size"] == len(front) and result.summary["mission_file"] == str(TINY)


def test_same_seed_same_front_other_seed_other_front() -> None:
    """Seeded runs are reproducible through the API, with either archive; another seed
    searches differently (seen in the full archive: tiny's epsilon archive has a few boxes only)."""
    a = wrnsga.solve(TINY, seed=7, max_generations=12).front
    b = wrnsga.solve(TINY, seed=7, max_generations=12).front
    np.testing.assert_array_equal(a.objectives, b.objectives)
    full_a = wrnsga.solve(TINY, seed=7, max_generations=12, archive="full").front
    full_b = wrnsga.solve(TINY, seed=7, max_generations=12, archive="full").front
    full_c = wrnsga.solve(TINY, seed=8, max_generations=12, archive="full").front
    np.testing.assert_array_equal(full_a.objectives, full_b.objectives)
    assert full_a.objectives.shape != full_c.objectives.shape or not np.array_equal(full_a.objectives, full_c.objectives)


def test_evaluate_takes_a_plan_file_and_reports_like_the_command() -> None:
    """evaluate(mission file, plan file) is the report `wrnsga evaluate` prints."""
    mission = REPO / "missions" / "dataset-01.json"
    plan = REPO / "missions" / "dataset-01.plan.json"
    report = wrnsga.evaluate(mission, plan)
    cli = CliRunner().invoke(app, ["evaluate", str(mission), str(plan)])
    assert cli.exit_code == 0
    assert json.loads(cli.stdout) == json.loads(json.dumps(report))
    assert report["valid"] is True


def test_bad_input_raises_the_project_errors(tmp_path: Path) -> None:
    """A missing mission file raises MissionError naming it; a plan with an unknown task
    raises PlanError; bad settings raise ValueError before any search."""
    with pytest.raises(MissionError, match="missing.json"):
        wrnsga.load_mission(tmp_path / "missing.json")
    mission = wrnsga.load_mission(TINY)
    with pytest.raises(PlanError):
        wrnsga.evaluate(mission, {"format": "wrnsga-plan/1", "tasks": {"nope": {}}, "order": ["nope"], "gcs": {},
                                  "return_profiles": {}})
    with pytest.raises(ValueError, match="mutation_rate"):
        wrnsga.solve(mission, mutation_rate=2.0)
    with pytest.raises(ValueError, match="islands"):
        wrnsga.solve(mission, islands=0)
    with pytest.raises(ValueError, match=r"threads must be an integer in \[1, 1024\]"):
        wrnsga.solve(mission, threads=0)
    with pytest.raises(ValueError, match="cp_seed_s"):
        wrnsga.solve(mission, cp_seed_s=-1.0)


def test_a_provably_impossible_mission_raises_before_any_search() -> None:
    """A 600 s task in a 10 s window: with the default seeding `solve` raises
    InfeasibleMissionError naming the window; with cp_seed_s=0 it searches (and finds nothing)."""
    data = json.loads(TINY.read_text())
    data["tasks"][0]["window_s"] = [0, 10]
    from common.files.mission_file import mission_from_dict

    mission = mission_from_dict(data, "impossible.json")
    with pytest.raises(InfeasibleMissionError, match=rf"window of {data['tasks'][0]['id']} \[0 s, 10 s\]") as caught:
        wrnsga.solve(mission, max_generations=2)
    assert caught.value.conflicts == [f"window of {data['tasks'][0]['id']} [0 s, 10 s]"]
    result = wrnsga.solve(mission, max_generations=2, offspring_size=20, cp_seed_s=0.0)
    assert not result.found_valid


@pytest.mark.slow
def test_islands_in_process_through_the_api(tmp_path: Path) -> None:
    """solve(islands=2, in_process=True) runs the island model over loopback Zenoh and returns
    a front, a summary naming both islands and a history, which save() writes."""
    result = wrnsga.solve(TINY, islands=2, in_process=True, seed=3, max_generations=6)
    assert result.summary["n_islands"] == 2 and len(result.summary["islands"]) == 2
    assert len(result.front) > 0
    paths = result.save(tmp_path)
    assert json.loads(paths.summary_json.read_text())["n_islands"] == 2
    assert (tmp_path / "history.json").exists()


@pytest.mark.slow
def test_islands_report_every_report_interval_generations() -> None:
    """report_interval=4: each island's rows in history.json are at report ticks (generations 0,
    4, 8) and its last one (11); with the default (a tick per generation) an island reports at
    generation 0, then never more than 5 generations apart, and less often than every
    generation: only when its front changed, a heartbeat otherwise (island/reporting.py)."""
    every_fourth = wrnsga.solve(TINY, islands=2, in_process=True, seed=3, max_generations=12, report_interval=4,
                                stall_generations=1000)
    rows = [r for r in every_fourth.history["generations"] if r["island"] != "global"]
    assert rows and all(r["generation"] % 4 == 0 or r["generation"] == 11 for r in rows)
    assert every_fourth.summary["settings"]["report_interval"] == 4
    every = wrnsga.solve(TINY, islands=2, in_process=True, seed=3, max_generations=12, stall_generations=1000)
    islands = {r["island"] for r in every.history["generations"] if r["island"] != "global"}
    assert len(islands) == 2
    for island in islands:
        generations = sorted(r["generation"] for r in every.history["generations"] if r["island"] == island)
        assert generations[0] == 0 and all(b - a <= 5 for a, b in pairwise(generations))
        assert len(generations) < 12, generations


@pytest.mark.slow
def test_islands_seed_themselves() -> None:
    """The island model on dataset 16 (2 in-process islands, 2 generations, before any
    migration): the coordinator publishes cp_seed_s, each island seeds its own generation 0,
    and the run holds a valid plan that one island had from generation 0; with cp_seed_s=0
    the settings say nothing of seeding (as before the seed)."""
    mission = wrnsga.load_mission(REPO / "missions" / "dataset-16.json")
    seeded = wrnsga.solve(mission, islands=2, in_process=True, seed=1, max_generations=2, stall_generations=50)
    assert seeded.summary["settings"]["cp_seed_s"] == 2.0
    assert seeded.found_valid
    assert 0 in [island.get("first_valid_generation") for island in seeded.summary["islands"]]
    plain = wrnsga.solve(mission, islands=2, in_process=True, seed=1, max_generations=2, stall_generations=50,
                         cp_seed_s=0.0)
    assert "cp_seed_s" not in plain.summary["settings"]
