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


def test_a_provably_impossible_mission_exits_3_before_it_is_published(tmp_path: Path) -> None:
    """As `solve`, with --cp-seed-s > 0 the coordinator runs the CP-SAT check first: the 10 s
    window of a 600 s task is refused with exit 3, the window named, before any session is
    opened (no 'waiting for' islands) and nothing written; --cp-seed-s 0 skips the check."""
    import json

    from typer.testing import CliRunner

    mission = json.loads((Path(__file__).resolve().parents[1] / "data" / "tiny.json").read_text())
    mission["tasks"][0]["window_s"] = [0, 10]
    path = tmp_path / "impossible.json"
    path.write_text(json.dumps(mission))
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["coordinator", str(path), "--out", str(out), "--listen", "tcp/127.0.0.1:0",
                                      "--cp-seed-s", "1"])
    assert result.exit_code == 3, result.output
    assert f"window of {mission['tasks'][0]['id']} [0 s, 10 s]" in result.output
    assert "waiting for" not in result.output and not out.exists()
