"""`path_clear` proves a path never dips under the compiled terrain."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from common.geometry.clearance import path_clear
from common.geometry.terrain import grid_elevation_ft

GRID = np.zeros((5, 5))
GRID[2, 2] = 5000.0  # one peak at (x, y) = (2, 2) NM on a 1 NM grid from (0, 0)


def clear(xs, ys, zs, grid=GRID):
    return path_clear(np.asarray(xs, float), np.asarray(ys, float), np.asarray(zs, float), grid, 0.0, 0.0, 1.0, 1.0)


def test_a_path_over_the_peak_is_clear_only_above_it():
    """Flying across the peak at 6,000 ft is clear; at 4,000 ft it is not; far away at 100 ft it is."""
    assert clear([0, 4], [2, 2], [6000, 6000])
    assert not clear([0, 4], [2, 2], [4000, 4000])
    assert clear([10, 20], [10, 10], [100, 100])
    assert not clear([2], [2], [4999])


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-1, 6), st.floats(-1, 6), st.floats(0, 8000)), min_size=1, max_size=4),
    st.integers(0, 2**32 - 1),
)
def test_clear_paths_never_go_under_the_terrain(points, seed):
    """Whenever `path_clear` says yes, dense sampling of the path finds no point under the
    bilinear terrain (the proof is conservative, never optimistic)."""
    grid = np.random.default_rng(seed).uniform(0, 6000, (5, 5))
    xs, ys, zs = (np.array(c, float) for c in zip(*points))
    if not path_clear(xs, ys, zs, grid, 0.0, 0.0, 1.0, 1.0):
        return
    for i in range(max(len(xs) - 1, 1)):
        j = min(i + 1, len(xs) - 1)
        for f in np.linspace(0, 1, 200):
            x, y, z = (a[i] + f * (a[j] - a[i]) for a in (xs, ys, zs))
            assert z >= grid_elevation_ft(grid, 0.0, 0.0, 1.0, 1.0, x, y) - 1e-9
