"""The paper's rule stays reachable: with `--constraints count` (the default), no restarts and
the other settings at their defaults, `wrnsga solve` writes the front.csv it wrote before graded
violations existed, byte for byte (issue 20).

tests/data/golden/dataset-01-seed-1.front.csv was written by main at 2d050f3 (before graded
violations and restarts) with `wrnsga solve missions/dataset-01.json --seed 1`. Dataset 4's
front with `--archive full` (4,110 plans, 0.5 MB) is kept as its SHA-256 only.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from wrnsga.cli import app

REPO = Path(__file__).resolve().parents[2]
GOLDEN = REPO / "tests" / "data" / "golden"
DATASET_04_FULL_SHA256 = "e3510cd9979d9246aff48d0fa911ef088dc7d1fe38379eb9ef44099225da9d08"


def _solve(out: Path, *args: str) -> None:
    result = CliRunner().invoke(app, ["solve", *args, "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output


@pytest.mark.slow
def test_count_rule_writes_the_golden_front_of_dataset_1(tmp_path: Path) -> None:
    """`--constraints count --restart-after 0` on dataset 1, seed 1: front.csv equals the golden
    file byte for byte (any change to how count-ranked runs draw, rank or keep plans fails it)."""
    _solve(tmp_path, str(REPO / "missions" / "dataset-01.json"), "--seed", "1", "--constraints", "count",
           "--restart-after", "0")
    assert (tmp_path / "front.csv").read_bytes() == (GOLDEN / "dataset-01-seed-1.front.csv").read_bytes()


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_count_rule_with_the_full_archive_writes_dataset_4s_front(tmp_path: Path) -> None:
    """The issue's check: `--constraints count --archive full`, dataset 4, seed 1 (1,000
    generations, minutes): front.csv has main's SHA-256."""
    _solve(tmp_path, str(REPO / "missions" / "dataset-04.json"), "--seed", "1", "--constraints", "count",
           "--archive", "full")
    assert hashlib.sha256((tmp_path / "front.csv").read_bytes()).hexdigest() == DATASET_04_FULL_SHA256
