"""numba's `njit` with an on-disk cache that any change of the compiled code invalidates.

numba keys a cached function on the timestamp of its own file only, so after an edit or an
upgrade of a helper in another file (`common.geometry.terrain`, called by `common.fitness.kernel`) the caller
would load its stale machine code from the cache and compute with the old helper (numba PR
#9563 was to fix this; it was closed unmerged). Here the cache lives in a directory named after
a digest of every module of this package (subpackages included) that compiles with `njit`, so a change to any of them
starts a fresh cache. Directories of other versions that no process has opened for a week are
removed at import (a few MB each, one per code version; a week keeps a checkout of another
version, used now and then, from recompiling every time).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Protocol, TypeVar, cast

import numba

_Result = TypeVar("_Result")

__all__ = ["njit", "njit_nogil", "compiled_sources", "source_digest", "prune_stale_caches", "CACHE_DIR"]

_PACKAGE = Path(__file__).resolve().parent
_MARKER = "@njit"
_STALE_AFTER_S = 7 * 24 * 3600.0


def compiled_sources(package: Path = _PACKAGE) -> list[Path]:
    """The modules of `package` and its subpackages that compile functions with this module's `njit`."""
    return sorted(
        p for p in package.rglob("*.py") if p != package / "jit.py" and _MARKER in p.read_text(encoding="utf-8")
    )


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


def prune_stale_caches(current: Path, stale_after_s: float = _STALE_AFTER_S, now: float | None = None) -> list[Path]:
    """Remove the `numba-*` siblings of `current` last used more than `stale_after_s` ago.

    "Used" is the directory's modification time, which `_open_cache` refreshes on every import.
    Returns the directories removed; one that cannot be removed is left for the next time.
    """
    now = time.time() if now is None else now
    removed = []
    for other in current.parent.glob("numba-*"):
        try:
            if other == current or not other.is_dir() or now - other.stat().st_mtime < stale_after_s:
                continue
        except OSError:
            continue
        shutil.rmtree(other, ignore_errors=True)
        if not other.exists():
            removed.append(other)
    return removed


def _open_cache(path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
        os.utime(path)
        prune_stale_caches(path)
    except OSError:
        pass  # a read-only install still runs, numba compiles in memory


CACHE_DIR = _cache_dir()
_open_cache(CACHE_DIR)
# Read by numba when each function is decorated, so it must be set before the first `@njit`.
numba.config.CACHE_DIR = str(CACHE_DIR)  # type: ignore[attr-defined]


class _Decorator(Protocol):
    def __call__(self, function: Callable[..., _Result], /) -> Callable[..., _Result]: ...


#: Typed as keeping the decorated function's result (numba's own types lose it, and mypy
#: cannot count the arguments of the kernels' starred calls).
njit = cast(_Decorator, numba.njit(cache=True))
# For the entry points that threads call side by side (`common.fitness.parallel`).
njit_nogil = cast(_Decorator, numba.njit(cache=True, nogil=True))
