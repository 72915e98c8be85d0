"""Tests of common/geometry/horizon.py: the viewshed against the exact line of sight, and its envelope
shortcut against the per-azimuth answer."""
from __future__ import annotations

import math

import numpy as np

from common.geometry.horizon import HORIZON_AZIMUTHS, HORIZON_DR_NM, gcs_horizons, horizon_envelope, horizon_visible
from common.geometry.terrain import TerrainModel

from test_terrain import generated_terrain


def _viewshed(model: TerrainModel, gcs_xy: np.ndarray, antenna_ft: float, range_nm: float) -> np.ndarray:
    return gcs_horizons(model.grid_ft, model.x0, model.y0, model.dx, model.dy, float(gcs_xy[0]), float(gcs_xy[1]),
                        antenna_ft, range_nm, HORIZON_AZIMUTHS, HORIZON_DR_NM)


def test_the_envelope_shortcut_gives_the_per_azimuth_answer_everywhere() -> None:
    """Over generated hills, for points from under the terrain to far above it and out to past
    the viewshed's range, the envelope shortcut never changes the answer, and it does answer
    both ways (some points above every azimuth's horizon, some below every one)."""
    terrain, projection = generated_terrain()
    model = TerrainModel.of(terrain, projection)
    gcs_xy = projection.to_local(np.array([5.75, 45.75]))
    gz = float(model.elevation_xy_ft(gcs_xy.reshape(1, 2))[0]) + 30.0
    horizon = _viewshed(model, gcs_xy, gz, 40.0)
    envelope = horizon_envelope(horizon)
    assert envelope.shape == (2, horizon.shape[1])
    # An envelope that never answers sends every point down the azimuth path.
    never = np.empty_like(envelope)
    never[0], never[1] = -np.inf, np.inf
    rng = np.random.default_rng(11)
    r = rng.uniform(0.0, 50.0, 20_000)
    theta = rng.uniform(0.0, 2 * math.pi, r.size)
    x, y = gcs_xy[0] + r * np.sin(theta), gcs_xy[1] + r * np.cos(theta)
    z = rng.uniform(-2000.0, 40_000.0, r.size)
    above = below = 0
    for xi, yi, zi, ri in zip(x, y, z, r):
        args = (HORIZON_DR_NM, float(gcs_xy[0]), float(gcs_xy[1]), gz, xi, yi, zi)
        assert horizon_visible(horizon, envelope, *args) == horizon_visible(horizon, never, *args)
        j = min(int(ri / HORIZON_DR_NM) - 1, horizon.shape[1] - 1)
        if j >= 0:
            slope = (zi - gz) / ri
            above += slope >= envelope[1, j]
            below += slope < envelope[0, j]
    assert above > 1000 and below > 1000


def test_the_viewshed_agrees_with_the_exact_line_of_sight_on_the_bins_centre_rays() -> None:
    """Along each azimuth bin's centre ray, at range-bin boundaries, the viewshed and the exact
    check (`TerrainModel.line_of_sight`) agree whenever the UAV is clear of the grazing slope by
    more than a few per cent of the relief (the viewshed samples the terrain every 0.25 NM)."""
    terrain, projection = generated_terrain()
    model = TerrainModel.of(terrain, projection)
    relief = float(np.ptp(terrain.elevation_ft))
    gcs_xy = projection.to_local(np.array([5.75, 45.75]))
    gz = float(model.elevation_xy_ft(gcs_xy.reshape(1, 2))[0]) + 30.0
    horizon = _viewshed(model, gcs_xy, gz, 40.0)
    envelope = horizon_envelope(horizon)
    rng = np.random.default_rng(12)
    compared = blocked = 0
    for _ in range(600):
        a = int(rng.integers(HORIZON_AZIMUTHS))
        theta = (a + 0.5) * 2 * math.pi / HORIZON_AZIMUTHS
        j = int(rng.integers(4, horizon.shape[1]))
        r = (j + 1) * HORIZON_DR_NM + 1e-9  # just past the terrain sample at range (j + 1) dr
        x, y = gcs_xy[0] + r * math.sin(theta), gcs_xy[1] + r * math.cos(theta)
        z = float(rng.uniform(0.0, 12_000.0))
        if abs((z - gz) - horizon[a, j] * r) < 0.03 * relief:
            continue  # grazing: the viewshed's 0.25 NM sampling decides, not the terrain
        compared += 1
        exact = model.line_of_sight(np.array([*gcs_xy, gz]), np.array([x, y, z]))
        blocked += not exact
        assert horizon_visible(horizon, envelope, HORIZON_DR_NM, float(gcs_xy[0]), float(gcs_xy[1]), gz, x, y, z) == exact
    assert compared > 300 and 0 < blocked < compared
