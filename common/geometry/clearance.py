"""Proof, once per mission, that a leg or a task can never be sampled under the terrain.

The compiled terrain is bilinear on a regular grid, so inside a cell it never rises above the
cell's highest node. Walking a path in steps no longer than a cell, every point of a step lies
within one cell of the step's start in each axis, hence under the highest of the 4 x 4 nodes
around that start (or sea level outside the grid). If the path's altitude over each step stays
at or above that bound, no instant of the path, sampled or not, is below the terrain, and the
fitness can skip its per-sample ground look-ups (`common.fitness.kernel`).
"""
from __future__ import annotations

import math

import numpy as np

from common.jit import njit

__all__ = ["path_clear"]


@njit
def _bound_ft(grid: np.ndarray, x0: float, y0: float, dx: float, dy: float, x: float, y: float) -> float:
    ny, nx = grid.shape
    ix = int(math.floor((x - x0) / dx))
    iy = int(math.floor((y - y0) / dy))
    top = 0.0  # sea level outside the grid
    for jy in range(max(iy - 1, 0), min(iy + 3, ny)):
        for jx in range(max(ix - 1, 0), min(ix + 3, nx)):
            if grid[jy, jx] > top:
                top = grid[jy, jx]
    return top


@njit
def path_clear(xs: np.ndarray, ys: np.ndarray, zs: np.ndarray, grid: np.ndarray,
               x0: float, y0: float, dx: float, dy: float) -> bool:
    """Whether the polyline through (xs, ys) NM at altitudes zs ft (linear in between) stays at
    or above the terrain grid everywhere (see the module docstring). Conservative: False may
    be returned for a path that only grazes high ground."""
    step = min(dx, dy)
    n = xs.shape[0]
    if n == 1:
        return zs[0] >= _bound_ft(grid, x0, y0, dx, dy, xs[0], ys[0])
    for i in range(n - 1):
        length = math.hypot(xs[i + 1] - xs[i], ys[i + 1] - ys[i])
        parts = max(1, int(math.ceil(length / step)))
        for k in range(parts):
            f0 = k / parts
            f1 = (k + 1) / parts
            x = xs[i] + f0 * (xs[i + 1] - xs[i])
            y = ys[i] + f0 * (ys[i + 1] - ys[i])
            z_low = min(zs[i] + f0 * (zs[i + 1] - zs[i]), zs[i] + f1 * (zs[i + 1] - zs[i]))
            if z_low < _bound_ft(grid, x0, y0, dx, dy, x, y):
                return False
    return True
