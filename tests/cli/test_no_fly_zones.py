"""Issue 19's hand-drawn Valencia mission (tests/data/gis/valencia.geojson, 4 tasks, no-fly zone
`sagunto`, 2 bases, 1 ground station, 3 UAVs): its tracking task `coast-road` runs straight
through the zone. Every door refuses it or says so: `mission build` and `validate` exit 2,
the API raises, `solve` warns and names what breaks, and `export` refuses its plans."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

import wrnsga
from common.errors import MissionError
from wrnsga.cli import app

GIS = Path(__file__).resolve().parents[1] / "data" / "gis"
FEATURES = GIS / "valencia.geojson"
FLEET = GIS / "valencia.fleet.json"
MISSION = GIS / "valencia.mission.json"
runner = CliRunner()


def _build(features: Path, out: Path) -> object:
    return runner.invoke(app, ["mission", "build", str(features), "--fleet", str(FLEET), "--out", str(out)])


def test_mission_build_refuses_the_crossing_task(tmp_path: Path) -> None:
    """Exit 2, nothing written, one problem on the feature as a GIS user names it, naming the
    task, the zone, the segment and what to change."""
    out = tmp_path / "valencia.json"
    result = _build(FEATURES, out)
    assert result.exit_code == 2
    assert not out.exists()
    lines = result.stderr.splitlines()
    assert lines[0] == "mission build: 1 problem(s); nothing written:"
    assert lines[1].startswith(f"{FEATURES}: features[4] (task 'coast-road').geometry: task 'coast-road' crosses "
                               "no-fly zone 'sagunto' grown by its 0.5 NM margin: its segment 0 (-0.28000, 39.60000) -> "
                               "(-0.20000, 39.75000) enters the zone")
    assert "move or split the line" in lines[1]
    assert len(lines) == 2  # nothing else looks wrong in the drawing


def test_the_same_drawing_with_the_line_beside_the_zone_builds(tmp_path: Path) -> None:
    """Moving coast-road west of the zone is the fix the message asks for: it builds (exit 0)."""
    features = json.loads(FEATURES.read_text())
    features["features"][4]["geometry"]["coordinates"] = [[-0.30, 39.60], [-0.30, 39.75]]
    moved = tmp_path / "moved.geojson"
    moved.write_text(json.dumps(features))
    result = _build(moved, tmp_path / "valencia.json")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "valencia.json").exists()


def test_a_swapped_base_is_warned_about_with_where_it_would_be(tmp_path: Path) -> None:
    """Castellon's base with longitude and latitude swapped (thousands of NM off): a warning on
    its feature saying where it would be swapped back; the other features are not warned about."""
    features = json.loads(FEATURES.read_text())
    features["features"][1]["geometry"]["coordinates"] = [40.2139, 0.0725]
    swapped = tmp_path / "swapped.geojson"
    swapped.write_text(json.dumps(features))
    result = _build(swapped, tmp_path / "valencia.json")
    warnings = [line for line in result.stderr.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1, result.stderr
    assert warnings[0].startswith(f"warning: {swapped}: features[1] (base 'castellon').geometry: ")
    assert "NM from the nearest other feature" in warnings[0]
    assert "would be [0.0725, 40.2139]" in warnings[0]


def test_validate_refuses_the_json_mission() -> None:
    """The mission as a JSON file: `validate` exits 2 naming task and zone (text and --json)."""
    result = runner.invoke(app, ["validate", str(MISSION)])
    assert result.exit_code == 2
    assert "tasks[1].zone: task 'coast-road' crosses no-fly zone 'sagunto'" in result.stderr
    as_json = runner.invoke(app, ["validate", str(MISSION), "--json"])
    assert as_json.exit_code == 2
    (error,) = json.loads(as_json.stdout)["errors"]
    assert error["path"] == "tasks[1].zone" and "'sagunto'" in error["message"]


def test_the_api_raises_mission_error() -> None:
    """`wrnsga.load_mission` raises MissionError for it, naming the task and the zone."""
    with pytest.raises(MissionError, match="task 'coast-road' crosses no-fly zone 'sagunto'"):
        wrnsga.load_mission(MISSION)


@pytest.fixture(scope="module")
def solved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    out = tmp_path_factory.mktemp("valencia") / "run"
    result = runner.invoke(app, ["solve", str(MISSION), "--out", str(out), "--seed", "1",
                                 "--max-generations", "3", "--offspring-size", "40"])
    return out, result


def test_solve_runs_it_warns_first_and_names_what_breaks(solved: tuple[Path, object]) -> None:
    """`solve` still runs the mission file (exit 0), warns first, and its outcome names the
    family every least-violating plan breaks and the cause; every plan breaks `path` once."""
    out, result = solved
    assert result.exit_code == 0, result.output
    assert result.stderr.startswith(f"warning: {MISSION}: tasks[1].zone: task 'coast-road' crosses no-fly zone 'sagunto'")
    plans = json.loads((out / "front.json").read_text())["plans"]
    assert plans and all(p["violations"]["by_family"]["path"] == 1 for p in plans)
    n = len(plans)
    assert f"they break: path (in {n} of {n} plans)" in result.stdout
    assert "cause: task 'coast-road' crosses no-fly zone 'sagunto'" in result.stdout


@pytest.mark.parametrize("claimed_valid", [False, True])
def test_export_refuses_a_plan_through_the_zone(solved: tuple[Path, object], tmp_path: Path,
                                                claimed_valid: bool) -> None:
    """`export --qgc --waypoints --kml` of such a plan exits 2 naming the UAV, the mission item
    and the zone, and writes nothing; also when front.json claims the plan valid (a front
    solved before task lines were checked)."""
    out, _ = solved
    front = json.loads((out / "front.json").read_text())
    front["plans"][0]["valid"] = claimed_valid
    (out / "front.json").write_text(json.dumps(front))
    qgc, wpl, kml = tmp_path / "qgc", tmp_path / "wpl", tmp_path / "plan.kml"
    result = runner.invoke(app, ["export", str(out), "--plan", "0", "--qgc", str(qgc), "--waypoints", str(wpl),
                                 "--kml", str(kml), "--geojson", str(tmp_path / "plan.geojson")])
    assert result.exit_code == 2
    assert not qgc.exists() and not wpl.exists() and not kml.exists() and not (tmp_path / "plan.geojson").exists()
    assert "export refused: plan 0" in result.stderr and "nothing written" in result.stderr
    assert "it breaks path (1)" in result.stderr
    line = next(s for s in result.stderr.splitlines() if "line of task 'coast-road'" in s)
    assert line.strip().startswith("UAV '") and ", mission item " in line
    assert "enters no-fly zone 'sagunto' grown by its 0.5 NM margin" in line


@pytest.mark.slow
def test_coordinator_warns_before_it_publishes_the_mission(tmp_path: Path, free_port: int) -> None:
    """`wrnsga coordinator` warns as `solve` does, before it waits for islands (they get the
    mission from it, so its warning is the run's); SIGINT then ends the run that has none."""
    import signal
    import subprocess
    import sys

    command = [sys.executable, "-m", "wrnsga", "coordinator", str(MISSION), "--out", str(tmp_path / "run"),
               "--listen", f"tcp/127.0.0.1:{free_port}", "--cp-seed-s", "0"]
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as process:
        try:
            assert process.stderr is not None
            lines = []
            for line in process.stderr:  # ends at EOF if the coordinator dies
                lines.append(line)
                if "waiting for" in line:
                    break
            assert lines and "waiting for" in lines[-1], "".join(lines)
            warnings = [line for line in lines if line.startswith("warning:")]
            assert len(warnings) == 1, "".join(lines)
            assert warnings[0].startswith(f"warning: {MISSION}: tasks[1].zone: task 'coast-road' crosses no-fly zone 'sagunto'")
            assert warnings[0].rstrip().endswith("every plan will break `path`")
        finally:
            process.send_signal(signal.SIGINT)
            process.communicate(timeout=60)
