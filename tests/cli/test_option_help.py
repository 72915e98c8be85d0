"""The help texts of the options `solve` and `coordinator` share come from one table
(`wrnsga.options.OPTION_TEXTS`), and island's overrides from the same entries."""
from __future__ import annotations

import importlib

import typer.main
from typer.core import TyperOption
from typer.testing import CliRunner

from wrnsga.cli import app
from wrnsga.options import OPTION_TEXTS, override_help

STALL = {"solve": "--stall-generations", "coordinator": "--stall-rounds"}


def _helps(command: str) -> dict[str, str]:
    """Option name (its Python parameter, sync_timeout as sync_timeout_s) -> its help."""
    importlib.import_module(f"wrnsga.commands.{command}")
    group = typer.main.get_command(app)
    params = group.commands[command].params  # type: ignore[attr-defined]
    named = {p.name: p.help or "" for p in params if isinstance(p, TyperOption) and p.name}
    named["sync_timeout_s"] = named.pop("sync_timeout", "")
    return named


def test_every_shared_option_reads_its_one_text_in_solve_and_coordinator() -> None:
    """Each table entry is the help (or the heart of it) of the option of the same name in
    both commands, with the command's own stall option where the text names one."""
    for command, stall in STALL.items():
        helps = _helps(command)
        for name, entry in OPTION_TEXTS.items():
            assert entry.text.replace("{stall}", stall) in helps[name], (command, name)


def test_island_overrides_read_the_same_entries() -> None:
    helps = _helps("island")
    overridden = ["migration_interval", "migrants", "topology", "constraints", "restart_after", "cp_seed_s",
                  "archive_max_plans"]
    for name in overridden:
        assert helps[name] == override_help(name) and helps[name].startswith("Override the coordinator's")
    assert OPTION_TEXTS["constraints"].text in helps["constraints"]


def test_the_help_pages_render() -> None:
    """`--help` of the three commands renders (exit 0) and shows the shared options."""
    for command in ("solve", "coordinator", "island"):
        result = CliRunner().invoke(app, [command, "--help"], terminal_width=200)
        assert result.exit_code == 0, result.output
        assert "--restart-after" in result.output and "--cp-seed-s" in result.output
