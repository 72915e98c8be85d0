"""Tests of `wrnsga mission build|export`: dataset 4 out to GIS files and back in, scored by
`wrnsga evaluate`; bad input listed by file, feature and property with exit 2 and nothing
written; through Typer's CliRunner and through a real `python -m wrnsga`."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from wrnsga.cli import app

REPO = Path(__file__).resolve().parents[2]
DATASET_4 = REPO / "missions" / "dataset-04.json"
PLAN_4 = REPO / "missions" / "dataset-04.plan.json"
GEOJSON_IO = REPO / "tests" / "data" / "gis" / "geojson_io.geojson"
GEOJSON_IO_FLEET = REPO / "tests" / "data" / "gis" / "geojson_io.fleet.json"

runner = CliRunner()


def objectives(mission: Path, plan: Path) -> tuple[bool, dict[str, float]]:
    result = runner.invoke(app, ["evaluate", str(mission), str(plan)])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    return report["valid"], report["objectives"]


def test_dataset_4_out_and_back_in(tmp_path: Path) -> None:
    """`mission export` writes features.geojson, fleet.json and terrain.tif; `mission build` of
    them gives a mission on which dataset 4's plan is valid with objectives within 1 % of the
    bundled mission's."""
    out = tmp_path / "D"
    exported = runner.invoke(app, ["mission", "export", str(DATASET_4), "--out", str(out)])
    assert exported.exit_code == 0, exported.output
    assert sorted(p.name for p in out.iterdir()) == ["features.geojson", "fleet.json", "terrain.tif"]
    assert exported.stdout.splitlines() == [f"wrote {out / name}" for name in ("features.geojson", "fleet.json", "terrain.tif")]
    built_path = tmp_path / "M.json"
    built = runner.invoke(app, ["mission", "build", str(out / "features.geojson"), "--fleet", str(out / "fleet.json"),
                                "--dem", str(out / "terrain.tif"), "--out", str(built_path)])
    assert built.exit_code == 0, built.output
    assert built.stderr == ""
    assert built.stdout.strip() == (
        f"{built_path}: 7 tasks, 5 UAVs, 2 ground stations, 1 no-fly zones, 2 time and 1 vehicle dependencies, "
        "terrain 53 x 74 nodes (DEM unit: ft (the band's unit))"
    )
    valid_before, before = objectives(DATASET_4, PLAN_4)
    valid_after, after = objectives(built_path, PLAN_4)
    assert valid_before and valid_after
    for name, value in before.items():
        assert abs(after[name] - value) <= 0.01 * abs(value), name


def test_bad_input_exits_2_lists_every_problem_and_writes_nothing(tmp_path: Path) -> None:
    """A features file with a bad duration and a missing sensor list, and a fleet naming an
    unknown base: exit 2, one `file: path: message` line per problem on stderr after a header,
    warnings after them, nothing on stdout, and no mission file."""
    features = json.loads(GEOJSON_IO.read_text())
    features["features"][2]["properties"]["duration_s"] = "ten"
    del features["features"][3]["properties"]["sensors"]
    features["features"][4]["properties"]["duraton_s"] = 5
    bad = tmp_path / "features.geojson"
    bad.write_text(json.dumps(features))
    fleet = tmp_path / "fleet.json"
    fleet.write_text(json.dumps({"format": "wrnsga-fleet/1", "uavs": [{"type": "MALE", "base": "Barajas"}]}))
    out = tmp_path / "M.json"
    result = runner.invoke(app, ["mission", "build", str(bad), "--fleet", str(fleet), "--out", str(out)])
    assert result.exit_code == 2
    assert result.stdout == ""
    assert result.stderr.splitlines() == [
        "mission build: 3 problem(s); nothing written:",
        f"{bad}: features[2] (task 't1').properties.duration_s: expected a number of seconds >= 0, got \"ten\"",
        f"{bad}: features[3] (task 't2').properties.sensors: missing property 'sensors' of a task: "
        'a list of sensor types (["EOIR", "SAR"] or "EOIR, SAR")',
        f"{fleet}: uavs[0].base: unknown base 'Barajas': expected the id or name of a base feature (bases: base1 (Getafe))",
        f"warning: {bad}: features[4] (task 't3').properties.duraton_s: unknown property; ignored (docs/GIS.md lists the vocabulary)",
        f"warning: {bad}: features[0] (base 'base1'): no UAV of the fleet flies from base 'base1'",
    ]
    assert not out.exists()
    assert sorted(tmp_path.iterdir()) == sorted([bad, fleet])


def test_missing_files_exit_2(tmp_path: Path) -> None:
    """A features file, fleet file or DEM that does not exist is a one-line problem, exit 2."""
    absent = tmp_path / "absent.tif"
    result = runner.invoke(app, ["mission", "build", str(GEOJSON_IO), "--fleet", str(tmp_path / "none.json"),
                                 "--dem", str(absent), "--out", str(tmp_path / "M.json")])
    assert result.exit_code == 2
    assert f"{tmp_path / 'none.json'}: cannot read the file: no such file" in result.stderr.splitlines()
    assert f"{absent}: cannot read the file: no such file" in result.stderr.splitlines()
    assert not (tmp_path / "M.json").exists()
    export = runner.invoke(app, ["mission", "export", str(tmp_path / "none.json"), "--out", str(tmp_path / "D")])
    assert export.exit_code == 2 and "cannot read the file: no such file" in export.stderr
    assert not (tmp_path / "D").exists()


def test_a_mission_without_terrain_exports_no_dem(tmp_path: Path) -> None:
    """The geojson.io mission, built without a DEM, has no terrain: its export writes no
    terrain.tif, and one left by an earlier export is pointed out so that it is not passed to
    --dem by mistake."""
    mission = tmp_path / "M.json"
    built = runner.invoke(app, ["mission", "build", str(GEOJSON_IO), "--fleet", str(GEOJSON_IO_FLEET), "--out", str(mission)])
    assert built.exit_code == 0, built.output
    out = tmp_path / "D"
    result = runner.invoke(app, ["mission", "export", str(mission), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["features.geojson", "fleet.json"]
    assert result.stderr == ""
    (out / "terrain.tif").write_bytes(b"old")
    again = runner.invoke(app, ["mission", "export", str(mission), "--out", str(out)])
    assert again.exit_code == 0
    assert "terrain.tif is from an earlier export: this mission has no terrain" in again.stderr


def _wrnsga(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "wrnsga", *args], capture_output=True, text=True, timeout=120, cwd=cwd)


@pytest.mark.slow
def test_subprocess_export_build_evaluate(tmp_path: Path) -> None:
    """The command as a real process, with relative paths as in docs/GIS.md: export dataset 4,
    build it back, and `evaluate --strict` of its plan exits 0 (valid)."""
    export = _wrnsga("mission", "export", str(DATASET_4), "--out", "D", cwd=tmp_path)
    assert export.returncode == 0, export.stderr
    build = _wrnsga("mission", "build", "D/features.geojson", "--fleet", "D/fleet.json", "--dem", "D/terrain.tif",
                    "--out", "M.json", cwd=tmp_path)
    assert build.returncode == 0, build.stderr
    evaluate = _wrnsga("evaluate", "M.json", str(PLAN_4), "--strict", cwd=tmp_path)
    assert evaluate.returncode == 0, evaluate.stderr
    assert json.loads(evaluate.stdout)["valid"] is True
