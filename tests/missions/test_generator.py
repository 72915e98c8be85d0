"""The mission generator (`missions.generator`, `wrnsga generate`): determinism, the region's
synthesised relief, the document writer and the command line."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from common.files.mission_file import mission_from_dict
from missions.catalog import AIRFIELDS, GCS_SITES, elevation_at_ft
from missions.generator import TABLE_1, GenerationError, generate_dataset, to_json
from wrnsga.cli import app

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


def test_generation_is_deterministic() -> None:
    """Dataset 3 generated twice from the same seed gives identical documents and bytes."""
    first, second = generate_dataset(3, 7), generate_dataset(3, 7)
    assert to_json(first.mission) == to_json(second.mission)
    assert to_json(first.plan) == to_json(second.plan)
    assert first.objectives == second.objectives


def test_seed_changes_the_mission() -> None:
    """Another seed gives another mission with the same Table 1 counts."""
    a, b = generate_dataset(1, 1), generate_dataset(1, 2)
    assert to_json(a.mission) != to_json(b.mission)
    for generated in (a, b):
        m = mission_from_dict(generated.mission, "generated")
        assert (len(m.tasks), len(m.uavs), len(m.ground_stations)) == (5, 3, 1)


def test_unknown_dataset_is_refused() -> None:
    with pytest.raises(GenerationError, match="1..16"):
        generate_dataset(17)


def test_table_1_totals() -> None:
    """The generator's copy of Table 1 sums to the paper's column totals."""
    sums = np.array([[r.tasks, r.multi_uav, r.uavs, r.gcs, r.nfz, r.time_dependencies] for r in TABLE_1.values()]).sum(axis=0)
    assert sums.tolist() == [169, 41, 101, 37, 35, 38]


def test_relief_follows_the_real_ranges() -> None:
    """The synthesised terrain has its crests where the real ones are (Almanzor 2,592 m, Peñalara
    2,428 m) and plains at the height of Madrid, Toledo and Valladolid (within ~150 m)."""
    def at(lon: float, lat: float) -> float:
        return float(elevation_at_ft(np.array(lon), np.array(lat)))

    assert 7500 < at(-5.18, 40.25) < 9000  # Almanzor, Gredos
    assert 7000 < at(-3.95, 40.84) < 8500  # Peñalara, Guadarrama
    assert 1600 < at(-3.70, 40.42) < 2700  # Madrid, 650 m
    assert 1200 < at(-4.02, 39.86) < 2200  # Toledo, 530 m
    assert 2000 < at(-4.72, 41.65) < 3000  # Valladolid, 700 m
    for site in AIRFIELDS + GCS_SITES:  # bases and stations stand on plains, not crests
        assert at(site.lon, site.lat) < 4000, site.name


def test_to_json_round_trips() -> None:
    doc = {"a": [1, 2.5], "b": {"c": [[1, 2], [3, 4]], "d": []}, "e": [{"f": "ñ"}], "g": {}}
    text = to_json(doc)
    assert json.loads(text) == doc and text.endswith("\n")


def test_cli_generates_the_bundled_dataset(tmp_path: Path) -> None:
    """`wrnsga generate --dataset 1 --out PATH` writes the bundled dataset-01 and its plan."""
    out = tmp_path / "one.json"
    result = CliRunner().invoke(app, ["generate", "--dataset", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes() == (MISSIONS / "dataset-01.json").read_bytes()
    assert (tmp_path / "one.plan.json").read_bytes() == (MISSIONS / "dataset-01.plan.json").read_bytes()


@pytest.mark.parametrize("args", [
    ["generate"],
    ["generate", "--dataset", "1"],
    ["generate", "--dataset", "0", "--out", "x.json"],
    ["generate", "--all"],
    ["generate", "--all", "--dataset", "2", "--out-dir", "."],
])
def test_cli_usage_errors(args: list[str]) -> None:
    """Missing or contradictory options exit with status 2 and a message."""
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
