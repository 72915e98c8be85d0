"""Checkpoint files: a round trip keeps every field, older checkpoints (without the stopping
options) still load, and a damaged file is refused with its path."""
from __future__ import annotations

from pathlib import Path

import msgpack
import pytest

from coordinator.checkpoint import CHECKPOINT_FILE, Checkpoint, CheckpointError, read_checkpoint, write_checkpoint


def _checkpoint(**stop: object) -> Checkpoint:
    return Checkpoint(run="run-1", mission_sha256="ab" * 32, seed=7, settings={"population_size": 12},
                      state={"rounds": 4, "front": None}, dropped={"malformed": 2}, messages_received=10,
                      bytes_received=1234, stop=dict(stop))


def test_a_checkpoint_round_trips_with_its_stopping_options(tmp_path: Path) -> None:
    written = _checkpoint(expected_islands=3, stall_rounds=5, time_limit_s=60.0, grace_s=1.5, mix="geometric,harmonic,harmonic")
    write_checkpoint(tmp_path, written)
    assert read_checkpoint(tmp_path) == written
    assert not [p for p in tmp_path.iterdir() if p.name != CHECKPOINT_FILE], "a temporary file was left behind"


def test_a_checkpoint_without_stopping_options_still_loads(tmp_path: Path) -> None:
    plain = _checkpoint().to_plain()
    del plain["stop"]
    (tmp_path / CHECKPOINT_FILE).write_bytes(msgpack.packb(plain, use_bin_type=True))
    assert read_checkpoint(tmp_path).stop == {}


@pytest.mark.parametrize("payload", [b"", b"\x93\x01", msgpack.packb({"format": "other/1"})])
def test_a_damaged_checkpoint_is_refused_with_its_path(tmp_path: Path, payload: bytes) -> None:
    (tmp_path / CHECKPOINT_FILE).write_bytes(payload)
    with pytest.raises(CheckpointError, match=CHECKPOINT_FILE):
        read_checkpoint(tmp_path)
