"""The systemd units in deploy/ run command lines the `wrnsga` command accepts: each ExecStart
is parsed by the real Typer/Click command (options, types, ranges), without running it."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
import typer

from wrnsga.cli import app

UNITS = sorted((Path(__file__).resolve().parents[2] / "deploy" / "systemd").glob("*.service"))
# Values of the kind each EnvironmentFile / unit specifier holds.
PLACEHOLDERS = {"MISSION": "missions/dataset-08.json", "ISLANDS": "4", "RUN_ID": "mission-42", "SEED": "7",
                "OUT": "/var/lib/wrnsga/run", "COORDINATOR": "tcp/127.0.0.1:7447"}


def _exec_start(unit: Path) -> list[str]:
    text = unit.read_text(encoding="utf-8").replace("\\\n", " ")
    (line,) = [line for line in text.splitlines() if line.startswith("ExecStart=")]
    command = re.sub(r"\$\{(\w+)\}", lambda m: PLACEHOLDERS[m.group(1)], line.removeprefix("ExecStart="))
    command = command.replace("%H", "node1").replace("%i", "2").replace("%E{RUN_ID}", "mission-42")
    return shlex.split(command)


def test_there_are_units_to_check() -> None:
    assert {u.name for u in UNITS} >= {"wrnsga-coordinator.service", "wrnsga-island@.service"}


@pytest.mark.parametrize("unit", UNITS, ids=[u.name for u in UNITS])
def test_a_units_command_line_parses(unit: Path) -> None:
    argv = _exec_start(unit)
    assert Path(argv[0]).name == "wrnsga"
    group = typer.main.get_command(app)
    at = next(i for i, word in enumerate(argv[1:], 1) if not word.startswith("-"))
    name, rest = argv[at], argv[at + 1:]
    with group.make_context("wrnsga", argv[1:at + 1]) as context:  # the global options (--verbose)
        command = group.get_command(context, name)  # type: ignore[attr-defined]
        assert command is not None, f"{unit.name}: unknown command {name}"
        command.make_context(name, rest, parent=context)  # raises on an unknown option or a bad value

