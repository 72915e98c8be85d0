"""Atomic checkpoints of a coordinated run (issue 6, item 2; docs/RELIABILITY.md).

A checkpoint is one msgpack file, `DIR/checkpoint.msgpack`: the run id, a fingerprint of the
mission, the run's settings and seed, the coordinator's drop counts and the whole `RunState`
(islands, global front, rounds, slots). It is written to a temporary file in the same
directory, flushed to disk, then moved over the old one with `os.replace`, so a crash at any
moment leaves either the previous checkpoint or the new one, never a torn file.
"""
from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import msgpack

from common.atomic import write_bytes_atomic

from common.errors import WrnsgaError

__all__ = ["CHECKPOINT_FILE", "CHECKPOINT_FORMAT", "CheckpointError", "Checkpoint", "mission_fingerprint",
           "write_checkpoint", "read_checkpoint"]

log = logging.getLogger(__name__)

CHECKPOINT_FILE = "checkpoint.msgpack"
CHECKPOINT_FORMAT = "wrnsga-checkpoint/1"


class CheckpointError(WrnsgaError):
    """A checkpoint that cannot be read, or that belongs to another mission or run."""


@dataclass(frozen=True, slots=True)
class Checkpoint:
    """What a resumed coordinator starts from. `state`: `RunState.snapshot()`; `settings`:
    `RunSettings.to_wire()`; `dropped`: the coordinator's own drop counts by reason; `stop`:
    the operator's stopping options (`StopRule.operator_options()` and the mix), so that
    `--resume DIR` alone goes on under the same rule (empty in checkpoints written before
    they were kept)."""

    run: str
    mission_sha256: str
    seed: int
    settings: dict[str, object]
    state: dict[str, object]
    dropped: dict[str, int]
    messages_received: int
    bytes_received: int
    stop: dict[str, object] = field(default_factory=dict)

    def to_plain(self) -> dict[str, object]:
        return {
            "format": CHECKPOINT_FORMAT, "run": self.run, "mission_sha256": self.mission_sha256, "seed": self.seed,
            "settings": self.settings, "state": self.state, "dropped": self.dropped,
            "messages_received": self.messages_received, "bytes_received": self.bytes_received, "stop": self.stop,
        }


def mission_fingerprint(mission_document: dict[str, object]) -> str:
    """SHA-256 of the mission document in canonical JSON (sorted keys)."""
    text = json.dumps(mission_document, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def write_checkpoint(directory: Path, checkpoint: Checkpoint) -> Path:
    """Write `directory/checkpoint.msgpack` atomically (common.atomic)."""
    directory.mkdir(parents=True, exist_ok=True)
    target = directory / CHECKPOINT_FILE
    payload = msgpack.packb(checkpoint.to_plain(), use_bin_type=True)
    write_bytes_atomic(target, payload)
    return target


def read_checkpoint(directory: Path) -> Checkpoint:
    """The checkpoint in `directory` (CheckpointError if missing or not one)."""
    path = directory / CHECKPOINT_FILE
    try:
        data = msgpack.unpackb(path.read_bytes(), raw=False, strict_map_key=False)
    except OSError as error:
        raise CheckpointError(f"{path}: cannot read the checkpoint: {error}") from None
    except (ValueError, TypeError, msgpack.UnpackException) as error:
        raise CheckpointError(f"{path}: not a checkpoint ({type(error).__name__}: {error})") from None
    if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: expected format {CHECKPOINT_FORMAT!r}")
    try:
        return Checkpoint(
            run=str(data["run"]), mission_sha256=str(data["mission_sha256"]), seed=int(data["seed"]),
            settings=dict(data["settings"]), state=dict(data["state"]), dropped={str(k): int(v) for k, v in data["dropped"].items()},
            messages_received=int(data["messages_received"]), bytes_received=int(data["bytes_received"]),
            stop=dict(data.get("stop") or {}),
        )
    except (KeyError, TypeError, ValueError, AttributeError) as error:
        raise CheckpointError(f"{path}: incomplete checkpoint ({type(error).__name__}: {error})") from None
