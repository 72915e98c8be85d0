"""numba's `njit` with an on-disk cache that any change of the compiled code invalidates.

numba keys a cached function on the timestamp of its own file only, so after an edit or an
upgrade of a helper in another file (`common.terrain`, called by `common.kernel`) the caller
would load its stale machine code from the cache and compute with the old helper (numba PR
#9563 was to fix this; it was closed unmerged). Here the cache lives in a directory named after
a digest of every module of this package that compiles with `njit`, so a change to any of them
starts a fresh cache. Old directories are left in `common/__pycache__/` (a few MB each).
"""
from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

import numba

__all__ = ["njit", "compiled_sources", "source_digest", "CACHE_DIR"]

_PACKAGE = Path(__file__).resolve().parent
_MARKER = "@njit"


def compiled_sources(package: Path = _PACKAGE) -> list[Path]:
    """The modules of `package` that compile functions with this module's `njit`."""
    return sorted(p for p in package.glob("*.py") if p.name != "jit.py" and _MARKER in p.read_text(encoding="utf-8"))


def source_digest(paths: Iterable[Path]) -> str:
    """16 hex digits that change whenever one of `paths` changes (names and contents)."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _cache_dir() -> Path:
    root = Path(os.environ["NUMBA_CACHE_DIR"]) if os.environ.get("NUMBA_CACHE_DIR") else _PACKAGE / "__pycache__"
    return root / f"numba-{source_digest(compiled_sources())}"


CACHE_DIR = _cache_dir()
# Read by numba when each function is decorated, so it must be set before the first `@njit`.
numba.config.CACHE_DIR = str(CACHE_DIR)
njit = numba.njit(cache=True)
