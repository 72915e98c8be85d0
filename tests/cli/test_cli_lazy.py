"""The command line for a person: `wrnsga --help` lists every command without importing it
(nor numba), `--version`, flags shown as flags, `solve --help` in panels."""
from __future__ import annotations

import importlib
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import typer
from typer.testing import CliRunner

from wrnsga.cli import COMMANDS, app

REPO = Path(__file__).resolve().parents[2]


def _run(*code: str) -> str:
    return subprocess.run([sys.executable, "-c", "\n".join(code)], capture_output=True, text=True,
                          check=True, cwd=REPO, timeout=120).stdout


def test_the_table_names_every_command_with_its_own_help() -> None:
    """COMMANDS' help is each command's own first paragraph, so the listing says what the
    command says (checked against the modules, imported here)."""
    for module, _ in COMMANDS.values():
        importlib.import_module(f"wrnsga.commands.{module}")
    group = typer.main.get_command(app)
    loaded = {name: command for name, command in group.commands.items()}  # type: ignore[attr-defined]
    assert set(loaded) == set(COMMANDS)
    for name, command in loaded.items():
        assert (command.help or "").split("\n\n")[0] == COMMANDS[name][1], name


def test_help_lists_the_table_without_importing_any_command_or_numba() -> None:
    out = _run(
        "import sys",
        "from typer.testing import CliRunner",
        "from wrnsga.cli import app",
        "result = CliRunner().invoke(app, ['--help'])",
        "assert result.exit_code == 0, result.output",
        "print(result.output)",
        "print('LOADED', sorted(m for m in sys.modules if m.startswith('wrnsga.commands.') or m in ('numba', 'scipy', 'matplotlib')))",
    )
    assert "LOADED []" in out
    for name in COMMANDS:
        assert re.search(rf"│ {name}\s", out), name


def test_a_refused_option_does_not_load_the_solver() -> None:
    """`solve --max-generations 0` exits 2 from the bound alone: numba is never imported."""
    out = _run(
        "import sys",
        "from typer.testing import CliRunner",
        "from wrnsga.cli import app",
        "result = CliRunner().invoke(app, ['solve', 'missions/dataset-01.json', '--out', '/nonexistent', '--max-generations', '0'])",
        "print('EXIT', result.exit_code)",
        "print('NUMBA', 'numba' in sys.modules)",
    )
    assert "EXIT 2" in out and "NUMBA False" in out


def test_version_is_the_packages() -> None:
    version = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    result = CliRunner().invoke(app, ["--version"])
    assert result.exit_code == 0 and result.output.strip() == f"wrnsga {version}"


def test_flags_show_as_flags_and_solve_groups_its_options() -> None:
    result = CliRunner().invoke(app, ["solve", "--help"], env={"COLUMNS": "160"})
    assert result.exit_code == 0
    assert "<bool>" not in result.output
    assert re.search(r"--sync\s+--no-sync", result.output)
    assert re.search(r"--restart\s+--no-restart", result.output)
    for panel in ("Problem", "Search", "Archive and stopping", "Island model", "Output"):
        assert f"─ {panel} ─" in result.output, panel
    assert "on one island or many" in result.output  # --time-limit holds on one island too


def test_no_restart_still_means_no_restart(tmp_path: Path) -> None:
    """The old spelling parses (the flag pair keeps it)."""
    result = CliRunner().invoke(app, ["solve", str(tmp_path / "missing.json"), "--out", str(tmp_path / "o"), "--no-restart"])
    assert "No such option" not in result.output
