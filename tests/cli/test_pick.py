"""Tests of `wrnsga pick` on a front solved from the tiny mission."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from common.reports.choice import read_front
from common.search.pareto import non_dominated
from wrnsga.cli import app
import wrnsga

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run")
    wrnsga.solve(DATA / "tiny.json", seed=1, max_generations=40).save(out)
    return out


def _pick(*args: str) -> dict[str, object]:
    result = CliRunner().invoke(app, ["pick", *args, "--json"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return json.loads(result.output)


def test_pick_returns_non_dominated_front_plans(run_dir: Path) -> None:
    """Every plan pick names is a valid, non-dominated plan of front.json, k of them at most."""
    front = read_front(run_dir / "front.json")
    mask = non_dominated(front.objectives)
    allowed = set(front.indices[mask].tolist())
    data = _pick(str(run_dir / "front.json"), "-k", "3")
    picks = data["picks"]
    assert isinstance(picks, list) and 1 <= len(picks) <= 3
    assert {p["index"] for p in picks} <= allowed
    assert all(p["explanation"] for p in picks)


def test_pick_respects_the_profile(run_dir: Path) -> None:
    """cheap's first plan costs no more than fast's, fast's is no longer than cheap's, safe's
    risk is the front's lowest."""
    first = {p: _pick(str(run_dir), "--profile", p, "-k", "1")["picks"][0]["objectives"] for p in ("cheap", "fast", "safe")}
    assert first["cheap"]["cost"] <= first["fast"]["cost"]
    assert first["fast"]["makespan_s"] <= first["cheap"]["makespan_s"]
    front = read_front(run_dir / "front.json")
    assert first["safe"]["risk_pct"] == pytest.approx(float(np.min(front.objectives[:, 2])))


def test_pick_text_and_bad_weights(run_dir: Path) -> None:
    """Text output lists numbered plans with explanations; bad --weights exit 2 with a message."""
    runner = CliRunner()
    result = runner.invoke(app, ["pick", str(run_dir), "--weights", "cost=1,makespan=2", "-k", "2"])
    assert result.exit_code == 0, result.output
    assert "1. plan" in result.output and "than the median plan" in result.output
    bad = runner.invoke(app, ["pick", str(run_dir), "--weights", "speed=1"])
    assert bad.exit_code == 2 and "weights" in bad.output


def test_pick_and_export_subprocess(run_dir: Path, tmp_path: Path) -> None:
    """The real entry point: `python -m wrnsga pick ... --json` prints JSON, then `export`
    writes the chosen plan's GeoJSON; nothing on stderr."""
    import subprocess
    import sys

    repo = Path(__file__).resolve().parents[2]
    process = subprocess.run([sys.executable, "-m", "wrnsga", "pick", str(run_dir), "--profile", "cheap", "-k", "1", "--json"],
                             capture_output=True, text=True, timeout=120, cwd=repo)
    assert process.returncode == 0 and process.stderr == "", process.stderr
    chosen = json.loads(process.stdout)["picks"][0]["index"]
    out = tmp_path / "plan.geojson"
    process = subprocess.run([sys.executable, "-m", "wrnsga", "export", str(run_dir), "--plan", str(chosen), "--geojson", str(out)],
                             capture_output=True, text=True, timeout=120, cwd=repo)
    assert process.returncode == 0 and process.stderr == "", process.stderr
    assert json.loads(out.read_text())["features"]
