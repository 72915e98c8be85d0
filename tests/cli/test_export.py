"""`wrnsga export`: the autopilot and Google Earth outputs of real solved plans (small fronts of
datasets 1 and 3, five generations), read back with pymavlink, checked against QGroundControl's
plan format, parsed with fastkml, and every item checked against the plan's route."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fastkml import kml as fastkml_kml
from pymavlink import mavwp
from typer.testing import CliRunner

from autopilot_checks import assert_legs_clear, assert_mission_follows_plan, plan_format_problems
from common.files.mission_file import load_mission
from common.files.plan_file import plan_from_dict
from common.fitness.evaluator import Fitness
from common.reports.autopilot import plan_missions
from common.reports.flight_check import check_flights
from wrnsga.cli import app
import wrnsga

ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()
pytestmark = pytest.mark.slow  # each front is a real (short) run of the solver


@pytest.fixture(scope="module", params=["dataset-01", "dataset-03"])
def run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp(request.param) / "run"
    wrnsga.solve(ROOT / "missions" / f"{request.param}.json", seed=1, max_generations=5).save(out)
    return out


def _front(run_dir: Path) -> list[dict]:
    return json.loads((run_dir / "front.json").read_text())["plans"]


def test_no_output_asked_for_exits_2(run: Path):
    """Without --geojson, --qgc, --waypoints or --kml there is nothing to do: exit 2, saying so."""
    result = runner.invoke(app, ["export", str(run), "--plan", "0"])
    assert result.exit_code == 2
    assert "--qgc" in result.output and "--kml" in result.output


def test_bad_start_exits_2(run: Path, tmp_path: Path):
    """A --start that is not an ISO 8601 date-time is refused before anything is written."""
    result = runner.invoke(app, ["export", str(run), "--kml", str(tmp_path / "p.kml"), "--start", "tomorrow"])
    assert result.exit_code == 2 and "ISO 8601" in result.output
    assert not (tmp_path / "p.kml").exists()


def test_every_format_of_real_plans(run: Path, tmp_path: Path):
    """For the first and the last plan of the front: one .plan and one .waypoints per used UAV
    and one KML, each reported on stdout; the .plan files follow the published format, pymavlink
    loads the waypoint files with the same items, and the items fly the plan's route (positions,
    altitudes, tasks, speeds), their legs out of every no-fly zone, and they pass the export's
    own check (`check_flights`). No temporary file is left."""
    mission = load_mission(ROOT / json.loads((run / "summary.json").read_text())["mission_file"])
    fitness = Fitness.of(mission)
    plans = _front(run)
    for entry in (plans[0], plans[-1]):
        index = entry["index"]
        out = tmp_path / f"plan-{index}"
        result = runner.invoke(app, ["export", str(run / "front.json"), "--plan", str(index), "--qgc", str(out / "qgc"),
                                     "--waypoints", str(out / "wpl"), "--kml", str(out / "plan.kml"),
                                     "--geojson", str(out / "plan.geojson"), "--start", "2026-05-01T08:00:00Z"])
        assert result.exit_code == 0, result.output
        genomes = plan_from_dict(mission, entry["plan"], "front")
        flights = plan_missions(fitness, genomes, 0)
        assert_mission_follows_plan(fitness, genomes, 0, flights)
        # The export's own check, on the items it wrote: what the command ran before writing.
        assert check_flights(fitness, genomes, 0, flights, claimed_valid=entry["valid"]).problems == ()
        for flight in flights:
            plan_path, wpl_path = out / "qgc" / f"{flight.uav}.plan", out / "wpl" / f"{flight.uav}.waypoints"
            assert f"{flight.uav}: {len(flight.items)} mission items written to {plan_path}" in result.output
            assert f"{flight.uav}: {len(flight.items)} mission items written to {wpl_path} " \
                   f"(take-off {flight.takeoff_s:.0f} s after mission start)" in result.output
            document = json.loads(plan_path.read_text())
            assert plan_format_problems(document) == []
            loader = mavwp.MAVWPLoader()
            assert loader.load(str(wpl_path)) == len(flight.items) + 1
            for k, item in enumerate(flight.items, start=1):
                wp, written = loader.wp(k), document["mission"]["items"][k - 1]
                assert (wp.command, wp.frame) == (written["command"], written["frame"]) == (int(item.command), int(item.frame))
                assert (wp.x, wp.y, wp.z) == pytest.approx((item.latitude_deg, item.longitude_deg, item.altitude_m), abs=1e-6)
            positions = np.array([(w.y, w.x) for w in loader.wpoints if w.frame == 0])
            assert_legs_clear(fitness, positions, wpl_path.name)
        assert sorted(p.name for p in (out / "qgc").iterdir()) == sorted(f"{f.uav}.plan" for f in flights)
        assert sorted(p.name for p in (out / "wpl").iterdir()) == sorted(f"{f.uav}.waypoints" for f in flights)
        folders = [f.name for f in fastkml_kml.KML.parse(str(out / "plan.kml")).features[0].features]
        assert folders == ["No-fly zones", "Tasks", *(f.uav for f in flights)]
        assert f"{len(flights)} UAV flights written to {out / 'plan.kml'}" in result.output
        assert not list(out.rglob("*.tmp"))


def test_export_runs_as_a_real_process(run: Path, tmp_path: Path):
    """`python -m wrnsga export` in its own process writes the files and exits 0."""
    index = _front(run)[-1]["index"]
    process = subprocess.run([sys.executable, "-m", "wrnsga", "export", str(run), "--plan", str(index),
                              "--qgc", str(tmp_path / "qgc"), "--waypoints", str(tmp_path / "wpl"),
                              "--kml", str(tmp_path / "plan.kml")],
                             capture_output=True, text=True, timeout=240, cwd=ROOT)
    assert process.returncode == 0, process.stderr
    assert list((tmp_path / "qgc").glob("*.plan")) and list((tmp_path / "wpl").glob("*.waypoints"))
    assert (tmp_path / "plan.kml").stat().st_size > 0
    assert "written to" in process.stdout
