"""Tests of common/geometry/terrain.py: bilinear elevation, sea level outside, resampling and line of sight."""
from __future__ import annotations

import math

import numpy as np
import pytest

from common.mission.model import Terrain
from common.geometry.projection import LocalProjection
from common.geometry.terrain import (
    MAX_GRID_NODES,
    TerrainModel,
    grid_elevation_ft,
    grid_line_of_sight,
)

# Row 0 is the north edge (lat 42), column 0 the west edge (lon 10); nodes one degree apart.
HAND_GRID = np.array([[0.0, 100.0, 200.0], [300.0, 400.0, 500.0], [600.0, 700.0, 900.0]])
HAND_TERRAIN = Terrain(west=10.0, south=40.0, east=12.0, north=42.0, elevation_ft=HAND_GRID)
HAND_PROJECTION = LocalProjection(11.0, 41.0)


def generated_terrain(seed: int = 3) -> tuple[Terrain, LocalProjection]:
    """Smooth hills (sum of Gaussians, 0-8000 ft) on a 41 x 41 grid over 1.5 x 1.5 deg near 45 N."""
    rng = np.random.default_rng(seed)
    lon = np.linspace(5.0, 6.5, 41)
    lat = np.linspace(46.5, 45.0, 41)  # row 0 north
    lon_grid, lat_grid = np.meshgrid(lon, lat)
    elevation = np.zeros_like(lon_grid)
    for _ in range(8):
        c_lon, c_lat = rng.uniform(5.0, 6.5), rng.uniform(45.0, 46.5)
        width = rng.uniform(0.1, 0.4)
        elevation += rng.uniform(1000, 5000) * np.exp(-((lon_grid - c_lon) ** 2 + (lat_grid - c_lat) ** 2) / width**2)
    return Terrain(5.0, 45.0, 6.5, 46.5, elevation), LocalProjection(5.75, 45.75)


def test_bilinear_at_nodes_edges_and_centre() -> None:
    """Hand values: nodes (row 0 north, column 0 west), mid-edges, a cell centre and a quarter point."""
    model = TerrainModel.of(HAND_TERRAIN, HAND_PROJECTION)
    lonlat = np.array(
        [
            [10.0, 42.0],  # NW node: row 0, col 0
            [12.0, 42.0],  # NE node: row 0, col 2
            [10.0, 40.0],  # SW node: row 2, col 0
            [12.0, 40.0],  # SE node: row 2, col 2
            [11.0, 41.0],  # middle node
            [10.5, 42.0],  # north edge between 0 and 100
            [10.0, 41.5],  # west edge between 0 and 300
            [12.0, 40.5],  # east edge between 500 and 900
            [11.5, 40.5],  # centre of the SE cell: (400 + 500 + 700 + 900) / 4
            [10.25, 41.75],  # (0 * .75 + 100 * .25) * .75 + (300 * .75 + 400 * .25) * .25
        ]
    )
    expected = [0.0, 200.0, 600.0, 900.0, 400.0, 50.0, 150.0, 700.0, 625.0, 100.0]
    np.testing.assert_allclose(model.elevation_ft(lonlat), expected, atol=1e-9)


def test_sea_level_outside_and_without_terrain() -> None:
    """Outside the grid the elevation is 0; with no terrain it is 0 everywhere, on both surfaces."""
    model = TerrainModel.of(HAND_TERRAIN, HAND_PROJECTION)
    outside = np.array([[9.99, 41.0], [12.01, 41.0], [11.0, 42.01], [11.0, 39.99], [0.0, 0.0]])
    np.testing.assert_array_equal(model.elevation_ft(outside), 0.0)
    far_xy = np.array([[model.x0 - 1.0, model.y0 - 1.0], [1e4, 1e4]])
    np.testing.assert_array_equal(model.grid_elevation_xy_ft(far_xy), 0.0)

    flat = TerrainModel.of(None, HAND_PROJECTION)
    np.testing.assert_array_equal(flat.elevation_ft(np.array([[11.0, 41.0], [10.5, 41.5]])), 0.0)
    np.testing.assert_array_equal(flat.elevation_xy_ft(np.array([[0.0, 0.0], [3.0, -4.0]])), 0.0)
    assert flat.grid_ft.shape == (2, 2) and not flat.grid_ft.any()
    assert grid_elevation_ft(flat.grid_ft, flat.x0, flat.y0, flat.dx, flat.dy, 0.5, 0.5) == 0.0
    assert flat.line_of_sight(np.array([0.0, 0.0, 0.0]), np.array([50.0, 0.0, 0.0]))


def test_elevation_xy_goes_through_the_projection() -> None:
    """elevation_xy_ft at a point's local coordinates equals elevation_ft at its lon/lat."""
    model = TerrainModel.of(HAND_TERRAIN, HAND_PROJECTION)
    lonlat = np.random.default_rng(0).uniform([9.5, 39.5], [12.5, 42.5], (200, 2))
    np.testing.assert_allclose(
        model.elevation_xy_ft(HAND_PROJECTION.to_local(lonlat)), model.elevation_ft(lonlat), atol=1e-6
    )


def test_resampled_grid_layout() -> None:
    """grid_ft[iy, ix] is the exact elevation at (x0 + ix dx, y0 + iy dy): row 0 south, rows go north."""
    model = TerrainModel.of(HAND_TERRAIN, HAND_PROJECTION)
    assert not model.grid_ft.flags.writeable
    assert model.dx <= 0.5 and model.dy <= 0.5
    ny, nx = model.grid_ft.shape
    rng = np.random.default_rng(1)
    ix, iy = rng.integers(0, nx, 300), rng.integers(0, ny, 300)
    node_xy = np.stack([model.x0 + ix * model.dx, model.y0 + iy * model.dy], axis=1)
    np.testing.assert_allclose(model.grid_ft[iy, ix], model.elevation_xy_ft(node_xy), atol=1e-9)
    # South (lat 40) is higher than north (lat 42) on this terrain: the first rows are the high ones.
    centre = nx // 2
    assert model.grid_ft[ny // 8, centre] > model.grid_ft[7 * ny // 8, centre]


def test_resampling_is_capped() -> None:
    """A terrain 30 x 30 degrees wide is resampled on at most MAX_GRID_NODES nodes."""
    terrain = Terrain(-15.0, -15.0, 15.0, 15.0, np.ones((301, 301)) * 100.0)
    model = TerrainModel.of(terrain, LocalProjection(0.0, 0.0))
    assert model.grid_ft.size <= MAX_GRID_NODES
    assert model.grid_elevation_xy_ft(np.array([[0.0, 0.0]]))[0] == pytest.approx(100.0)


def test_numba_grid_elevation_matches_numpy_bilinear() -> None:
    """grid_elevation_ft is the bilinear interpolation of grid_ft (recomputed here with numpy)."""
    terrain, projection = generated_terrain()
    model = TerrainModel.of(terrain, projection)
    grid = model.grid_ft
    ny, nx = grid.shape
    rng = np.random.default_rng(2)
    x = rng.uniform(model.x0, model.x0 + (nx - 1) * model.dx, 500)
    y = rng.uniform(model.y0, model.y0 + (ny - 1) * model.dy, 500)
    u, v = (x - model.x0) / model.dx, (y - model.y0) / model.dy
    ix, iy = np.minimum(u.astype(int), nx - 2), np.minimum(v.astype(int), ny - 2)
    fu, fv = u - ix, v - iy
    expected = (grid[iy, ix] * (1 - fu) + grid[iy, ix + 1] * fu) * (1 - fv) + (
        grid[iy + 1, ix] * (1 - fu) + grid[iy + 1, ix + 1] * fu
    ) * fv
    got = model.grid_elevation_xy_ft(np.stack([x, y], axis=1))
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-9)


def test_resampled_grid_close_to_exact_surface() -> None:
    """Inside the terrain (one source cell from its edges) the resampled grid is within 3 % of the
    relief of the exact bilinear lon/lat surface (source spacing about 2 NM, grid 0.5 NM)."""
    terrain, projection = generated_terrain()
    model = TerrainModel.of(terrain, projection)
    lonlat = np.random.default_rng(4).uniform([5.0375, 45.0375], [6.4625, 46.4625], (5000, 2))
    xy = projection.to_local(lonlat)
    relief = float(np.ptp(terrain.elevation_ft))
    difference = np.abs(model.grid_elevation_xy_ft(xy) - model.elevation_ft(lonlat))
    assert difference.max() < 0.03 * relief, f"max {difference.max():.1f} ft of {relief:.0f} ft relief"


def ridge_terrain() -> tuple[TerrainModel, np.ndarray, np.ndarray]:
    """A 5000 ft north-south ridge at lon 0.5 (triangular, 3 NM each side) in a 1 x 1 deg box at the
    equator; a GCS antenna (30 ft above sea-level ground) 24 NM west of it and a UAV position 24 NM east."""
    grid = np.zeros((21, 21))
    grid[:, 10] = 5000.0
    projection = LocalProjection(0.5, 0.5)
    model = TerrainModel.of(Terrain(0.0, 0.0, 1.0, 1.0, grid), projection)
    gcs_xy, uav_xy = projection.to_local(np.array([[0.1, 0.5], [0.9, 0.5]]))
    return model, gcs_xy, uav_xy


def test_ridge_blocks_low_uav_but_not_high_uav() -> None:
    """A ridge between a GCS antenna and a UAV at 1000 ft blocks line of sight; at 20000 ft the line
    passes about 10000 ft over the ridge and is clear. The compiled grid check agrees."""
    model, gcs_xy, uav_xy = ridge_terrain()
    antenna = np.array([*gcs_xy, 30.0])
    low, high = np.array([*uav_xy, 1000.0]), np.array([*uav_xy, 20000.0])
    assert not model.line_of_sight(antenna, low)
    assert model.line_of_sight(antenna, high)
    assert not model.line_of_sight(low, antenna)
    assert not model.grid_line_of_sight(antenna, low)
    assert model.grid_line_of_sight(antenna, high)
    args = (model.grid_ft, model.x0, model.y0, model.dx, model.dy)
    assert not grid_line_of_sight(*args, *antenna.tolist(), *low.tolist(), 0.25)
    assert grid_line_of_sight(*args, *antenna.tolist(), *high.tolist(), 0.25)
    # Along the ridge's flanks only: both ends west of it, the line stays clear.
    west_low = np.array([gcs_xy[0] + 5.0, gcs_xy[1], 1000.0])
    assert model.line_of_sight(antenna, west_low) and model.grid_line_of_sight(antenna, west_low)


def test_line_of_sight_below_ground_end_is_blocked() -> None:
    """A segment whose end is under the terrain is blocked (the end sample counts)."""
    model, _, _ = ridge_terrain()
    ridge_xy = model.projection.to_local(np.array([0.5, 0.5]))
    assert not model.line_of_sight(np.array([*ridge_xy, 4000.0]), np.array([*ridge_xy, 9000.0]))
    assert model.line_of_sight(np.array([*ridge_xy, 5001.0]), np.array([*ridge_xy, 9000.0]))


def test_grid_and_exact_line_of_sight_agree_away_from_grazing() -> None:
    """On random segments over generated hills, the compiled grid check and the exact check agree
    whenever the segment clears or dips under the terrain by more than the resampling error."""
    terrain, projection = generated_terrain()
    model = TerrainModel.of(terrain, projection)
    relief = float(np.ptp(terrain.elevation_ft))
    rng = np.random.default_rng(5)
    lonlat = rng.uniform([5.1, 45.1], [6.4, 46.4], (400, 2))
    xy = projection.to_local(lonlat).reshape(200, 2, 2)
    z = rng.uniform(0.0, 9000.0, (200, 2))
    compared = 0
    for (a_xy, b_xy), (az, bz) in zip(xy, z):
        a, b = np.array([*a_xy, az]), np.array([*b_xy, bz])
        n = max(1, math.ceil(math.hypot(*(b_xy - a_xy)) / 0.25))
        samples = a + (np.arange(n + 1)[:, None] / n) * (b - a)
        clearance = samples[:, 2] - model.elevation_xy_ft(samples[:, :2])
        if np.abs(clearance).min() < 0.03 * relief:
            continue
        compared += 1
        assert model.line_of_sight(a, b) == bool(clearance.min() >= 0)
        assert model.grid_line_of_sight(a, b) == model.line_of_sight(a, b)
    assert compared > 50


def test_bad_step_is_refused() -> None:
    """A non-positive sample spacing is an error, not an infinite loop."""
    model, gcs_xy, uav_xy = ridge_terrain()
    with pytest.raises(ValueError, match="step_nm"):
        model.line_of_sight(np.array([*gcs_xy, 30.0]), np.array([*uav_xy, 100.0]), step_nm=0.0)
