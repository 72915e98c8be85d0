"""Line of sight from a GCS antenna as a precomputed viewshed (docs/MODEL.md risk: out of line of sight).

Checking the straight line from the antenna to every airborne sample against the terrain costs
hundreds of elevation look-ups per sample; instead, per GCS and azimuth bin, the steepest
terrain slope seen from the antenna up to each range is computed once. A UAV at range r is in
line of sight when its own slope from the antenna reaches the steepest slope of the terrain
closer than r along its azimuth. This is exact along the bins' centre rays, with azimuth bins
of 0.5 degree and range steps of 0.25 NM (`TerrainModel.line_of_sight` is the exact reference;
tests compare the two). Earth curvature is ignored, as docs/MODEL.md words the factor.

Most samples of a plan are far above or below the terrain's horizon in every direction; the
per-range envelope (lowest and steepest slope over all azimuths) answers those without the
azimuth and its atan2 (1.07-1.20x on the valid plans of bench/line_of_sight.py).
"""
from __future__ import annotations

import math

import numpy as np

from common.jit import njit
from common.geometry.terrain import grid_elevation_ft

__all__ = ["HORIZON_AZIMUTHS", "HORIZON_DR_NM", "gcs_horizons", "horizon_envelope", "horizon_visible"]

HORIZON_AZIMUTHS = 720
HORIZON_DR_NM = 0.25


@njit
def gcs_horizons(grid: np.ndarray, x0: float, y0: float, dx: float, dy: float,
                 gx: float, gy: float, gz_ft: float, max_range_nm: float,
                 n_azimuths: int, dr_nm: float) -> np.ndarray:
    """(n_azimuths, R) steepest terrain slope in ft/NM from (gx, gy, gz_ft) within each range.

    Entry [a, j] covers the terrain at ranges dr, 2 dr, ..., (j + 1) dr along azimuth bin a
    (azimuth measured from north, clockwise).
    """
    n_r = max(1, int(math.ceil(max_range_nm / dr_nm)))
    out = np.empty((n_azimuths, n_r))
    for a in range(n_azimuths):
        theta = (a + 0.5) * 2.0 * math.pi / n_azimuths
        sx, sy = math.sin(theta), math.cos(theta)
        steepest = -1e300
        for j in range(n_r):
            r = (j + 1) * dr_nm
            z = grid_elevation_ft(grid, x0, y0, dx, dy, gx + r * sx, gy + r * sy)
            slope = (z - gz_ft) / r
            if slope > steepest:
                steepest = slope
            out[a, j] = steepest
    return out


def horizon_envelope(horizon: np.ndarray) -> np.ndarray:
    """Per range bin, the lowest and the steepest slope over all azimuths: (A, R) -> (2, R),
    or (G, A, R) -> (G, 2, R) for a stack of viewsheds."""
    return np.stack([horizon.min(axis=-2), horizon.max(axis=-2)], axis=-2)


@njit
def horizon_visible(horizon: np.ndarray, envelope: np.ndarray, dr_nm: float, gx: float, gy: float, gz_ft: float,
                    x: float, y: float, z_ft: float) -> bool:
    """Whether a point (x, y NM, z ft) is in line of sight of the antenna behind `horizon`
    (`envelope` = `horizon_envelope(horizon)`)."""
    ddx, ddy = x - gx, y - gy
    r = math.hypot(ddx, ddy)
    j = int(r / dr_nm) - 1  # the terrain strictly closer than the target
    if j < 0:
        return True
    n_az, n_r = horizon.shape
    if j >= n_r:
        j = n_r - 1
    slope = (z_ft - gz_ft) / r
    if slope >= envelope[1, j]:
        return True
    if slope < envelope[0, j]:
        return False
    theta = math.atan2(ddx, ddy)
    if theta < 0.0:
        theta += 2.0 * math.pi
    a = int(theta / (2.0 * math.pi) * n_az) % n_az
    return slope >= horizon[a, j]
