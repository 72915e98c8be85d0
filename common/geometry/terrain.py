"""Terrain elevation and terrain line of sight, exact on lon/lat and resampled for the compiled fitness (docs/MODEL.md, terrain)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.arrays import read_only
from common.jit import njit

from common.mission.model import Terrain
from common.geometry.projection import LocalProjection

__all__ = [
    "MAX_GRID_NODES",
    "MAX_GRID_SPACING_NM",
    "TerrainModel",
    "grid_elevation_ft",
    "grid_line_of_sight",
]

# The resampled local grid: node spacing at most this (NM), and at most this many nodes.
MAX_GRID_SPACING_NM = 0.5
MAX_GRID_NODES = 1_000_000

# Points per edge when tracing the terrain's lon/lat rectangle into the local plane.
_EDGE_SAMPLES = 65

_NM_PER_DEG_LAT = 60.0



def _source_grid(terrain: Terrain) -> np.ndarray:
    """The terrain's (rows, cols) node values ft, a single row or column doubled so bilinear works."""
    grid = np.asarray(terrain.elevation_ft, dtype=float)
    if grid.ndim != 2 or grid.size == 0:
        raise ValueError(f"terrain.elevation_ft: expected a non-empty 2-D grid, got shape {grid.shape}")
    if not (terrain.east > terrain.west and terrain.north > terrain.south):
        raise ValueError(
            "terrain: expected west < east and south < north, got "
            f"west={terrain.west} east={terrain.east} south={terrain.south} north={terrain.north}"
        )
    if grid.shape[0] == 1:
        grid = np.repeat(grid, 2, axis=0)
    if grid.shape[1] == 1:
        grid = np.repeat(grid, 2, axis=1)
    return grid


def _bilinear_lonlat(terrain: Terrain, grid: np.ndarray, lonlat: np.ndarray) -> np.ndarray:
    """Bilinear elevation ft at (N, 2) [lon, lat] deg on the source grid (row 0 north); 0 outside."""
    rows, cols = grid.shape
    lon, lat = lonlat[:, 0], lonlat[:, 1]
    u = (lon - terrain.west) / (terrain.east - terrain.west) * (cols - 1)  # column, from the west
    v = (terrain.north - lat) / (terrain.north - terrain.south) * (rows - 1)  # row, from the north
    inside = (u >= 0) & (u <= cols - 1) & (v >= 0) & (v <= rows - 1)
    u, v = np.where(inside, u, 0.0), np.where(inside, v, 0.0)
    col = np.minimum(np.floor(u).astype(np.int64), cols - 2)
    row = np.minimum(np.floor(v).astype(np.int64), rows - 2)
    fu, fv = u - col, v - row
    top = grid[row, col] * (1 - fu) + grid[row, col + 1] * fu
    bottom = grid[row + 1, col] * (1 - fu) + grid[row + 1, col + 1] * fu
    return np.where(inside, top * (1 - fv) + bottom * fv, 0.0)


@njit
def grid_elevation_ft(grid: np.ndarray, x0: float, y0: float, dx: float, dy: float, x: float, y: float) -> float:
    """Bilinear elevation ft at (x, y) NM on a local grid (grid[iy, ix] at (x0 + ix dx, y0 + iy dy)); 0 outside."""
    ny, nx = grid.shape
    u = (x - x0) / dx
    v = (y - y0) / dy
    if not (u >= 0.0 and v >= 0.0 and u <= nx - 1 and v <= ny - 1):
        return 0.0
    ix = min(int(u), nx - 2)
    iy = min(int(v), ny - 2)
    fu = u - ix
    fv = v - iy
    south = grid[iy, ix] * (1.0 - fu) + grid[iy, ix + 1] * fu
    north = grid[iy + 1, ix] * (1.0 - fu) + grid[iy + 1, ix + 1] * fu
    return south * (1.0 - fv) + north * fv


@njit
def grid_line_of_sight(
    grid: np.ndarray,
    x0: float,
    y0: float,
    dx: float,
    dy: float,
    ax: float,
    ay: float,
    az: float,
    bx: float,
    by: float,
    bz: float,
    step_nm: float,
) -> bool:
    """Whether the straight segment a -> b (x, y NM, z ft MSL) stays at or above the local grid's terrain.

    Samples n + 1 evenly spaced points, endpoints included, with n = max(1, ceil(horizontal
    length / step_nm)); False as soon as the terrain at a sample rises above the segment there.
    Flat earth: the segment is straight in (x, y, z) and earth curvature is ignored.
    """
    if not step_nm > 0.0:
        raise ValueError("step_nm must be positive")
    length_nm = math.hypot(bx - ax, by - ay)
    n = max(1, int(math.ceil(length_nm / step_nm)))
    for k in range(n + 1):
        t = k / n
        z = az + t * (bz - az)
        if grid_elevation_ft(grid, x0, y0, dx, dy, ax + t * (bx - ax), ay + t * (by - ay)) > z:
            return False
    return True


def _sample_count(a_xy: np.ndarray, b_xy: np.ndarray, step_nm: float) -> int:
    """Intervals of a line-of-sight check: max(1, ceil(horizontal length NM / step_nm))."""
    if not step_nm > 0:
        raise ValueError(f"step_nm: expected a positive sample spacing in NM, got {step_nm!r}")
    return max(1, math.ceil(math.hypot(*(b_xy - a_xy)) / step_nm))


@dataclass(frozen=True, slots=True)
class TerrainModel:
    """A mission's terrain: the exact bilinear lon/lat surface and its resampling on the local plane.

    terrain: the mission's grid (None: sea level everywhere); projection: the mission's plane.
    grid_ft: (ny, nx) ft, read-only; grid_ft[iy, ix] is the elevation at (x0 + ix dx, y0 + iy dy)
    NM, y0 on the SOUTH edge and rows going north (unlike `Terrain`, whose row 0 is north). It
    covers the local bounding box of the terrain's lon/lat rectangle with spacing
    min(source node spacing, MAX_GRID_SPACING_NM), coarsened to at most MAX_GRID_NODES nodes;
    its nodes take the exact surface's values (0 outside the source grid), and it is a 2 x 2
    all-zero grid without terrain.

    The compiled checks (`grid_elevation_ft`, `grid_line_of_sight`) run on this grid, so they
    differ from the exact surface by the error of re-interpolating it bilinearly at spacing h:
    - inside the terrain, at most about h / 2 times the change of slope across a source cell
      edge. On smooth relief this is tiny (measured 0.25 % of the relief, 16 ft of 6300 ft, for
      hills on a 1.5-2.3 NM source grid; tests bound it by 3 %). On rough grids whose node
      values are uncorrelated and whose spacing is close to h, a resampled cell can cut a
      source peak: measured up to 14-40 % of the relief at single points (mean under 5 %).
    - within one grid cell of the rectangle's edge, where the exact surface steps to sea
      level and the grid ramps down over one cell: up to the edge elevation itself.
    """

    terrain: Terrain | None
    projection: LocalProjection
    grid_ft: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float

    @classmethod
    def of(cls, terrain: Terrain | None, projection: LocalProjection) -> "TerrainModel":
        """Build the model of `terrain` in `projection`'s plane, resampling it once."""
        if terrain is None:
            return cls(None, projection, read_only(np.zeros((2, 2))), 0.0, 0.0, 1.0, 1.0)
        grid = _source_grid(terrain)
        rows, cols = grid.shape
        # The rectangle's image in the plane: extremes of x and y lie on its boundary.
        t = np.linspace(0.0, 1.0, _EDGE_SAMPLES)
        lon = terrain.west + t * (terrain.east - terrain.west)
        lat = terrain.south + t * (terrain.north - terrain.south)
        edge = np.concatenate(
            [
                np.stack([lon, np.full_like(lon, terrain.south)], axis=1),
                np.stack([lon, np.full_like(lon, terrain.north)], axis=1),
                np.stack([np.full_like(lat, terrain.west), lat], axis=1),
                np.stack([np.full_like(lat, terrain.east), lat], axis=1),
            ]
        )
        edge_xy = projection.to_local(edge)
        lo, hi = edge_xy.min(axis=0), edge_xy.max(axis=0)
        widest_lat = max(abs(terrain.south), abs(terrain.north))
        spacing_x_nm = (terrain.east - terrain.west) / (cols - 1) * _NM_PER_DEG_LAT * math.cos(math.radians(widest_lat))
        spacing_y_nm = (terrain.north - terrain.south) / (rows - 1) * _NM_PER_DEG_LAT
        step_nm = min(spacing_x_nm, spacing_y_nm, MAX_GRID_SPACING_NM)
        step_nm = max(step_nm, 1e-6)

        def node_counts(step: float) -> tuple[int, int]:
            return (max(2, math.ceil((hi[0] - lo[0]) / step) + 1), max(2, math.ceil((hi[1] - lo[1]) / step) + 1))

        nx, ny = node_counts(step_nm)
        while nx * ny > MAX_GRID_NODES:
            step_nm *= math.sqrt(nx * ny / MAX_GRID_NODES) * 1.001
            nx, ny = node_counts(step_nm)
        gx, gy = np.meshgrid(lo[0] + step_nm * np.arange(nx), lo[1] + step_nm * np.arange(ny))
        node_lonlat = projection.to_lonlat(np.stack([gx.ravel(), gy.ravel()], axis=1))
        values = _bilinear_lonlat(terrain, grid, node_lonlat).reshape(ny, nx)
        return cls(terrain, projection, read_only(values, float), float(lo[0]), float(lo[1]), float(step_nm), float(step_nm))

    def elevation_ft(self, lonlat: np.ndarray) -> np.ndarray:
        """(N,) ft: exact bilinear elevation at (N, 2) [lon, lat] deg; 0 outside the grid or without terrain."""
        lonlat = np.asarray(lonlat, dtype=float).reshape(-1, 2)
        if self.terrain is None:
            return np.zeros(len(lonlat))
        return _bilinear_lonlat(self.terrain, _source_grid(self.terrain), lonlat)

    def elevation_xy_ft(self, xy: np.ndarray) -> np.ndarray:
        """(N,) ft: exact elevation at (N, 2) local-plane points NM, through the inverse projection."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self.terrain is None:
            return np.zeros(len(xy))
        return self.elevation_ft(self.projection.to_lonlat(xy))

    def grid_elevation_xy_ft(self, xy: np.ndarray) -> np.ndarray:
        """(N,) ft: elevation at (N, 2) NM on the resampled grid, as the compiled fitness sees it."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return np.array(
            [grid_elevation_ft(self.grid_ft, self.x0, self.y0, self.dx, self.dy, x, y) for x, y in xy.tolist()],
            dtype=float,
        )

    def line_of_sight(self, a_xyz: np.ndarray, b_xyz: np.ndarray, step_nm: float = 0.25) -> bool:
        """Whether terrain leaves the straight segment a -> b clear (x, y NM, z ft MSL; (3,) each).

        Checks the exact surface at n + 1 evenly spaced samples, endpoints included, n =
        max(1, ceil(horizontal length / step_nm)); False when the terrain rises above the segment
        at any of them. Flat earth: the segment is straight in (x, y, z) and earth curvature
        (a drop of about 0.88 ft x d^2 at d NM) is ignored, as docs/MODEL.md words line of sight.
        """
        a = np.asarray(a_xyz, dtype=float).reshape(3)
        b = np.asarray(b_xyz, dtype=float).reshape(3)
        n = _sample_count(a[:2], b[:2], step_nm)
        t = np.arange(n + 1)[:, None] / n
        samples = a + t * (b - a)
        return bool(np.all(self.elevation_xy_ft(samples[:, :2]) <= samples[:, 2]))

    def grid_line_of_sight(self, a_xyz: np.ndarray, b_xyz: np.ndarray, step_nm: float = 0.25) -> bool:
        """`line_of_sight` on the resampled grid, through the compiled `grid_line_of_sight`."""
        a = np.asarray(a_xyz, dtype=float).reshape(3)
        b = np.asarray(b_xyz, dtype=float).reshape(3)
        _sample_count(a[:2], b[:2], step_nm)
        return bool(
            grid_line_of_sight(
                self.grid_ft, self.x0, self.y0, self.dx, self.dy, *a.tolist(), *b.tolist(), float(step_nm)
            )
        )
