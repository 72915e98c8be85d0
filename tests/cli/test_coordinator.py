"""`wrnsga coordinator` input errors that need no Zenoh session (the running coordinator is
tested in tests/test_islands_zenoh.py and tests/test_reliability.py)."""
from __future__ import annotations

from pathlib import Path

from wrnsga.cli import app


def test_resume_options_without_a_checkpoint_are_refused_with_a_reason(tmp_path: Path) -> None:
    """`--resume DIR` on a directory without a checkpoint names the file; `--resume-if-present`
    needs the --out it looks in. Both exit 2 before any session is opened."""
    from typer.testing import CliRunner

    mission = str(Path(__file__).resolve().parents[1] / "data" / "tiny.json")
    runner = CliRunner()
    missing = runner.invoke(app, ["coordinator", mission, "--resume", str(tmp_path)])
    assert missing.exit_code == 2 and "checkpoint.msgpack" in missing.output
    no_out = runner.invoke(app, ["coordinator", mission, "--resume-if-present"])
    assert no_out.exit_code == 2 and "--resume-if-present needs --out" in no_out.output
