"""The numba cache is keyed on every compiled module's source (common/jit.py)."""
from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from common import jit

COMMON = Path(jit.__file__).resolve().parent


def test_every_compiled_module_goes_through_jit() -> None:
    """No module compiles with numba directly (its cache would not see other files change),
    and the digest covers the fitness kernel and every helper it calls."""
    direct = [p.name for p in COMMON.rglob("*.py") if p.name != "jit.py" and "numba.njit" in p.read_text(encoding="utf-8")]
    assert direct == []
    names = {p.name for p in jit.compiled_sources()}
    assert {"kernel.py", "horizon.py", "terrain.py", "clearance.py", "operators.py", "weighted.py"} <= names


def test_the_digest_follows_any_change_of_any_source(tmp_path: Path) -> None:
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("@njit\ndef f(x):\n    return x\n")
    b.write_text("@njit\ndef g(x):\n    return f(x) + 1\n")
    before = jit.source_digest(jit.compiled_sources(tmp_path))
    assert len(before) == 16 and [p.name for p in jit.compiled_sources(tmp_path)] == ["a.py", "b.py"]
    a.write_text("@njit\ndef f(x):\n    return x + 1\n")  # a helper changes, its caller's file does not
    changed = jit.source_digest(jit.compiled_sources(tmp_path))
    assert changed != before
    a.write_text("@njit\ndef f(x):\n    return x\n")
    assert jit.source_digest(jit.compiled_sources(tmp_path)) == before


def test_compiled_functions_are_cached_under_the_digest_directory() -> None:
    from common.geometry.terrain import grid_elevation_ft

    grid = np.arange(9.0).reshape(3, 3)
    assert grid_elevation_ft(grid, 0.0, 0.0, 1.0, 1.0, 1.5, 1.0) == 4.5
    assert jit.CACHE_DIR.name == f"numba-{jit.source_digest(jit.compiled_sources())}"
    assert any("grid_elevation_ft" in p.name for p in jit.CACHE_DIR.rglob("*.nbi"))


def test_caches_of_other_versions_unused_for_a_week_are_removed(tmp_path: Path) -> None:
    day = 24 * 3600.0
    now = 100 * day
    current, recent, stale = (tmp_path / f"numba-{name}" for name in ("current", "recent", "stale"))
    unrelated = tmp_path / "other-stale"
    for path, age_days in ((current, 30), (recent, 6), (stale, 8), (unrelated, 30)):
        path.mkdir()
        (path / "f.nbi").write_bytes(b"x")
        os.utime(path, (now - age_days * day, now - age_days * day))
    removed = jit.prune_stale_caches(current, now=now)
    assert removed == [stale]
    assert current.is_dir() and recent.is_dir() and unrelated.is_dir() and not stale.exists()


def test_importing_marks_the_current_cache_as_used() -> None:
    assert jit.CACHE_DIR.is_dir()
    assert time.time() - jit.CACHE_DIR.stat().st_mtime < 24 * 3600.0
