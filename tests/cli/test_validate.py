"""Tests of `wrnsga validate`: summary and exit 0 for a valid mission, every problem on stderr
and exit 2 otherwise; through Typer's CliRunner and through a real `python -m wrnsga`."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from wrnsga.cli import app

DATA = Path(__file__).resolve().parents[1] / "data"
TINY = DATA / "tiny.json"
BAD = DATA / "bad_mission.json"
REPO = Path(__file__).resolve().parents[2]

runner = CliRunner()


def test_valid_mission_summary() -> None:
    """A valid mission exits 0 and prints its counts, each allele's size and the total
    (41472 = 10^4.62 for tiny, see tests/common/files/test_mission_summary.py)."""
    result = runner.invoke(app, ["validate", str(TINY)])
    assert result.exit_code == 0, result.output
    out = result.stdout
    for line in (
        "name: tiny",
        "tasks: 3 (1 multi-UAV)",
        "UAVs: 2 (HALE 1, MALE 1)",
        "ground stations: 1",
        "no-fly zones: 1",
        "time dependencies: 1",
        "vehicle dependencies: 0",
        "warnings: none",
    ):
        assert line in out.splitlines(), line
    sizes = {line.split()[0]: line.split()[1] for line in out.splitlines() if line.startswith("  ")}
    assert sizes == {
        "assign": "12",
        "path_profile": "24",
        "sensor": "6",
        "order": "6",
        "gcs": "1",
        "return_profile": "4",
        "total": "41472",
    }
    assert "(10^4.62)" in out
    assert result.stderr == ""


def test_valid_mission_json() -> None:
    """`--json` prints one JSON object with the same facts, sizes as exact ints."""
    result = runner.invoke(app, ["validate", str(TINY), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["valid"] is True and report["name"] == "tiny"
    assert (report["tasks"], report["multi_uav_tasks"], report["uavs"]) == (3, 1, 2)
    assert report["uavs_by_type"] == {"MALE": 1, "HALE": 1}
    assert report["search_space"]["total"] == 41472
    assert report["search_space"]["alleles"]["path_profile"] == 24
    assert report["warnings"] == []


def test_warnings_are_printed_and_do_not_fail(tmp_path: Path) -> None:
    """A mission with a task no UAV can serve is valid (exit 0) and the warning is listed."""
    data = json.loads(TINY.read_text())
    data["tasks"][0]["sensors"] = ["LIDAR"]
    path = tmp_path / "warn.json"
    path.write_text(json.dumps(data))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert "warnings: 1" in result.stdout
    assert "  tasks[0]: no UAV carries any of its sensors (LIDAR)" in result.stdout
    report = json.loads(runner.invoke(app, ["validate", str(path), "--json"]).stdout)
    assert [w["path"] for w in report["warnings"]] == ["tasks[0]"]


def test_invalid_mission_lists_every_problem_on_stderr() -> None:
    """bad_mission.json exits 2 with each of its eight problems on its own `path: message`
    line on stderr, and nothing on stdout."""
    result = runner.invoke(app, ["validate", str(BAD)])
    assert result.exit_code == 2
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert "8 problem(s)" in lines[0]
    assert "tasks[1].zone: polygon ring is not closed: first position [-3.55, 40.6] differs from last [-3.55, 40.66]" in lines
    assert "tasks[1].window_s: window ends (600 s) before it starts (3600 s)" in lines
    assert "uavs[0].base: the base is inside no-fly zone 'n1' grown by its 0.5 NM margin" in lines
    paths = {line.split(":")[0] for line in lines[1:]}
    assert paths == {
        "uavs[1].id",
        "uavs[0].base",
        "time_dependencies[0].b",
        "tasks[1].zone",
        "tasks[0].duration_s",
        "tasks[1].window_s",
        "terrain.elevation_ft[2]",
        "ground_stations[0].position[1]",
    }


def test_invalid_mission_json() -> None:
    """`--json` on a bad mission exits 2 and prints the errors as JSON objects."""
    result = runner.invoke(app, ["validate", str(BAD), "--json"])
    assert result.exit_code == 2
    report = json.loads(result.stdout)
    assert report["valid"] is False and len(report["errors"]) == 8
    assert {"path": "time_dependencies[0].b", "message": "unknown task 't9'"} in report["errors"]


def test_missing_and_malformed_files_exit_2(tmp_path: Path) -> None:
    """A missing file and a JSON syntax error are clear one-line messages with exit 2."""
    missing = runner.invoke(app, ["validate", str(tmp_path / "absent.json")])
    assert missing.exit_code == 2
    assert f"{tmp_path / 'absent.json'}: cannot read the file: no such file" in missing.stderr.splitlines()
    malformed = runner.invoke(app, ["validate", str(DATA / "malformed.json")])
    assert malformed.exit_code == 2
    assert "invalid JSON at line 4, column 3" in malformed.stderr


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "wrnsga", "validate", *args],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=REPO,
    )


def test_subprocess_exit_statuses() -> None:
    """The installed command, run as a real process: exit 0 on tiny.json, 2 on bad_mission.json
    (problems on stderr), 2 on a missing file."""
    good = _run(str(TINY))
    assert good.returncode == 0, good.stderr
    assert "total" in good.stdout and "41472" in good.stdout
    bad = _run(str(BAD))
    assert bad.returncode == 2
    assert "tasks[0].duration_s: must be at least 0, got -60" in bad.stderr.splitlines()
    assert bad.stdout == ""
    assert _run(str(DATA / "no-such-mission.json")).returncode == 2


def _impossible(tmp_path: Path) -> Path:
    """tiny.json with a task window shorter than the task (600 s of work in 10 s)."""
    mission = json.loads(TINY.read_text())
    mission["tasks"][0]["window_s"] = [0, 10]
    path = tmp_path / "impossible.json"
    path.write_text(json.dumps(mission))
    return path


def test_feasibility_names_the_conflict_and_exits_3(tmp_path: Path) -> None:
    """`validate --feasibility` on a mission no plan can satisfy: exit 3, the window named;
    --json gives the same as data."""
    path = _impossible(tmp_path)
    task_id = json.loads(path.read_text())["tasks"][0]["id"]
    result = runner.invoke(app, ["validate", str(path), "--feasibility"])
    assert result.exit_code == 3, result.output
    assert "infeasible" in result.stdout and f"window of {task_id} [0 s, 10 s]" in result.stdout
    result = runner.invoke(app, ["validate", str(path), "--feasibility", "--json"])
    assert result.exit_code == 3, result.output
    data = json.loads(result.stdout)
    assert data["status"] == "infeasible" and data["conflicts"] == [f"window of {task_id} [0 s, 10 s]"]


def test_feasibility_of_a_possible_mission_exits_0() -> None:
    """tiny.json is feasible: exit 0 and says so."""
    result = runner.invoke(app, ["validate", str(TINY), "--feasibility"])
    assert result.exit_code == 0, result.output
    assert "feasible" in result.stdout and "infeasible" not in result.stdout


def test_feasibility_out_of_budget_exits_4() -> None:
    """Dataset 16 needs about 0.2 deterministic s to decide; with 0.01 s the answer is
    unknown: exit 4 (deterministic time, so the same on any machine)."""
    result = runner.invoke(app, ["validate", str(REPO / "missions" / "dataset-16.json"), "--feasibility",
                                 "--cp-seed-s", "0.01"])
    assert result.exit_code == 4, result.output
    assert "unknown" in result.stdout


def test_feasibility_subprocess_exit_code(tmp_path: Path) -> None:
    """The exit status reaches the shell: 3 from a real `python -m wrnsga`."""
    done = subprocess.run([sys.executable, "-m", "wrnsga", "validate", str(_impossible(tmp_path)), "--feasibility"],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 3, done.stderr
