"""Files written whole or not at all: a temporary file in the target's directory, fsync, then
os.replace, so that a crash or a reader never sees half a file.

The temporary file is given the mode a plain `open` would give (0666 less the umask): mkstemp
creates it 0600, which os.replace would carry over, and a run's outputs would then be unreadable
to a web server or a colleague.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["write_bytes_atomic", "write_text_atomic"]


def _current_umask() -> int:
    # os.umask only sets; setting and restoring it is the portable way to read it.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: Path, payload: bytes) -> Path:
    """Write `payload` to `path` atomically; the file's mode follows the umask. Returns `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(handle, 0o666 & ~_current_umask())
        with os.fdopen(handle, "wb") as stream:
            stream.write(payload)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: Path, text: str) -> Path:
    """Write `text` (UTF-8, newlines as given) to `path` atomically; see `write_bytes_atomic`."""
    return write_bytes_atomic(path, text.encode("utf-8"))
