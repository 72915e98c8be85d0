"""Terrain from and to GeoTIFF elevation models (docs/GIS.md, "Terrain"): a DEM in any CRS and
vertical unit becomes the mission's [lon, lat] grid in feet, and a mission's grid becomes a
GeoTIFF (EPSG:4326, float32, feet) that QGIS opens.

The grid a DEM gives covers the mission's extent grown by `TERRAIN_MARGIN_NM`, as far as the DEM
reaches, at the DEM's own resolution coarsened (by averaging) to at most `MAX_TERRAIN_NODES`
nodes. A DEM already on WGS 84 lon/lat whose window fits is read as it is, pixel centres as the
grid's nodes, so that a grid written by `dem_bytes` comes back unchanged. rasterio (GDAL) is
imported only here and only when a DEM is read or written.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from common.atomic import write_bytes_atomic
from common.errors import Problem
from common.mission.model import Terrain

if TYPE_CHECKING:
    from rasterio.crs import CRS
    from rasterio.io import DatasetReader

__all__ = [
    "MAX_TERRAIN_NODES",
    "TERRAIN_MARGIN_NM",
    "FEET_PER_METRE",
    "VerticalUnit",
    "Extent",
    "DemReading",
    "read_dem",
    "dem_bytes",
    "write_dem",
]

# A grid of 250,000 nodes is a few MB of mission JSON; the fitness resamples terrain to a local
# grid of at most 0.5 NM anyway (common.geometry.terrain), so finer source grids buy little.
MAX_TERRAIN_NODES = 250_000
# Routes around grown no-fly zones and climbs leave the bounding box of the mission's points by
# a few NM at most; 20 NM also keeps the whole grid of every bundled dataset (its points + 0.25 deg).
TERRAIN_MARGIN_NM = 20.0
FEET_PER_METRE = 1.0 / 0.3048
# Node positions are rounded to this many decimals of a degree (about 0.1 mm): a grid written by
# `dem_bytes` comes back with the very edges it had, not edges off by a rounding of half a pixel.
_DEGREE_DECIMALS = 9
_NM_PER_DEG_LAT = 60.0

# Band unit names GDAL tools and DEM producers write, as metres per unit.
_UNIT_NAMES: dict[str, float] = {
    **dict.fromkeys(("m", "metre", "metres", "meter", "meters"), 1.0),
    **dict.fromkeys(("ft", "foot", "feet", "international foot", "international feet"), 0.3048),
    **dict.fromkeys(("us-ft", "ftus", "us survey foot", "us survey feet", "foot_us", "us_survey_foot"), 1200.0 / 3937.0),
}


class VerticalUnit(str, Enum):
    """The unit of a DEM's values, when the operator states it (`--dem-unit`)."""

    METRE = "m"
    FOOT = "ft"

    @property
    def metres(self) -> float:
        return 1.0 if self is VerticalUnit.METRE else 0.3048


@dataclass(frozen=True, slots=True)
class Extent:
    """A [lon, lat] rectangle, degrees."""

    west: float
    south: float
    east: float
    north: float

    @classmethod
    def around(cls, lonlat: np.ndarray) -> "Extent":
        """The bounding box of (N, 2) [lon, lat] points."""
        points = np.asarray(lonlat, dtype=float).reshape(-1, 2)
        west, south = points.min(axis=0)
        east, north = points.max(axis=0)
        return cls(float(west), float(south), float(east), float(north))

    def grown(self, margin_nm: float) -> "Extent":
        """The rectangle grown by `margin_nm` on every side (at its widest latitude for longitude)."""
        margin_lat = margin_nm / _NM_PER_DEG_LAT
        widest = min(max(abs(self.south), abs(self.north)) + margin_lat, 89.0)
        margin_lon = margin_lat / math.cos(math.radians(widest))
        return Extent(max(self.west - margin_lon, -180.0), max(self.south - margin_lat, -90.0),
                      min(self.east + margin_lon, 180.0), min(self.north + margin_lat, 90.0))

    def overlap(self, other: "Extent") -> "Extent | None":
        west, south = max(self.west, other.west), max(self.south, other.south)
        east, north = min(self.east, other.east), min(self.north, other.north)
        return Extent(west, south, east, north) if west < east and south < north else None

    def contains(self, other: "Extent") -> bool:
        return self.west <= other.west and self.south <= other.south and self.east >= other.east and self.north >= other.north


def _horizontal(crs: "CRS") -> "CRS":
    """The horizontal part of a compound CRS (a DEM's heights may carry a vertical CRS)."""
    from rasterio.crs import CRS

    wkt = crs.to_wkt()
    match = re.match(r'COMPD_CS\["[^"]*",\s*', wkt)
    if match is None:
        return crs
    depth, start = 0, match.end()
    for k in range(start, len(wkt)):
        if wkt[k] == "[":
            depth += 1
        elif wkt[k] == "]":
            depth -= 1
            if depth == 0:
                return CRS.from_wkt(wkt[start : k + 1])
    return crs


def _metres_per_unit(source: "DatasetReader", stated: VerticalUnit | None) -> tuple[float, str, list[Problem]]:
    """(metres per DEM unit, how it was decided, problems): the operator's word, else the band's
    unit (GDAL reports a GeoTIFF's vertical CRS unit there too, e.g. `US survey foot` for
    EPSG:4326+6360), else metres."""
    if stated is not None:
        return stated.metres, f"{stated.value} (as stated)", []
    unit = (source.units[0] or "").strip() if source.units else ""
    if unit:
        factor = _UNIT_NAMES.get(unit.lower())
        if factor is None:
            return 1.0, "", [Problem("", f"unknown vertical unit {unit!r} of band 1: expected metres or feet "
                                         "(or state it with --dem-unit m|ft)")]
        return factor, f"{unit} (the band's unit)", []
    return 1.0, "m (no unit in the file)", []


def _is_wgs84_lonlat(crs: "CRS") -> bool:
    from rasterio.crs import CRS

    return crs == CRS.from_epsg(4326) or crs == CRS.from_user_input("OGC:CRS84")


def _node_axis(first: float, step: float, count: int) -> np.ndarray:
    return np.round(first + step * np.arange(count), _DEGREE_DECIMALS)


def _native_window(source: "DatasetReader", area: Extent) -> tuple[slice, slice] | None:
    """Rows and columns of the DEM's pixel centres covering `area` (at least 2 x 2), when the DEM
    is north-up WGS 84 lon/lat; None otherwise."""
    t = source.transform
    if not (_is_wgs84_lonlat(_horizontal(source.crs)) and t.b == 0 and t.d == 0 and t.a > 0 and t.e < 0):
        return None
    # Pixel centre j is at lon c + (j + 0.5) a; row i at lat f + (i + 0.5) e (e < 0).
    col0 = max(0, math.floor((area.west - t.c) / t.a - 0.5 + 1e-9))
    col1 = min(source.width - 1, math.ceil((area.east - t.c) / t.a - 0.5 - 1e-9))
    row0 = max(0, math.floor((area.north - t.f) / t.e - 0.5 + 1e-9))
    row1 = min(source.height - 1, math.ceil((area.south - t.f) / t.e - 0.5 - 1e-9))
    if col1 - col0 < 1 or row1 - row0 < 1:
        return None
    return slice(row0, row1 + 1), slice(col0, col1 + 1)


def _resampled(source: "DatasetReader", area: Extent) -> tuple[np.ndarray, Extent]:
    """The DEM warped onto a [lon, lat] grid of nodes over `area`, (rows north to south, cols)."""
    from rasterio import band
    from rasterio.transform import Affine
    from rasterio.warp import Resampling, calculate_default_transform, reproject

    default, _, _ = calculate_default_transform(source.crs, "EPSG:4326", source.width, source.height, *source.bounds)
    step_lon, step_lat = abs(default.a), abs(default.e)

    def counts(scale: float) -> tuple[int, int]:
        cols = max(2, math.floor((area.east - area.west) / (step_lon * scale)) + 1)
        rows = max(2, math.floor((area.north - area.south) / (step_lat * scale)) + 1)
        return cols, rows

    scale = 1.0
    cols, rows = counts(scale)
    while cols * rows > MAX_TERRAIN_NODES:
        scale *= math.sqrt(cols * rows / MAX_TERRAIN_NODES) * 1.001
        cols, rows = counts(scale)
    dx = (area.east - area.west) / (cols - 1)
    dy = (area.north - area.south) / (rows - 1)
    grid = np.full((rows, cols), np.nan, dtype=np.float64)
    reproject(
        # The band, not its array: GDAL reads the DEM by blocks, so a DEM larger than memory warps.
        source=band(source, 1),
        destination=grid,
        dst_transform=Affine(dx, 0.0, area.west - dx / 2, 0.0, -dy, area.north + dy / 2),
        dst_crs="EPSG:4326",
        dst_nodata=np.nan,
        # Averaging where the grid is coarser than the DEM keeps its mean relief; bilinear where not.
        resampling=Resampling.average if scale > 1.5 else Resampling.bilinear,
    )
    return grid, area


@dataclass(frozen=True, slots=True)
class DemReading:
    """What `read_dem` made of a DEM: the terrain (feet; None when it could not, or when no
    extent was asked for), problems and warnings located in the DEM file (empty path), and how
    the vertical unit was decided (`m (no unit in the file)`, `ft (the band's unit)`...)."""

    terrain: Terrain | None
    problems: list[Problem]
    warnings: list[Problem]
    unit: str = ""


def read_dem(path: str | Path, extent: Extent | None, unit: VerticalUnit | None = None) -> DemReading:
    """Read a GeoTIFF (or any raster GDAL reads) as the mission's terrain: a grid over `extent`
    (the bounding box of the mission's points) grown by `TERRAIN_MARGIN_NM`, as far as the DEM
    reaches; a DEM that misses part of `extent` itself is warned about.

    With `extent` None only the file itself is checked (no grid is made). Band 1 holds the
    elevations, in the operator's `unit`, else the unit the file states (band unit, or the
    vertical CRS), else metres; nodata cells and NaNs are set to sea level (0 ft), with a warning.
    """
    location = Path(path)
    if not location.exists():
        return DemReading(None, [Problem("", "cannot read the file: no such file")], [])
    if location.is_dir():
        return DemReading(None, [Problem("", "cannot read the file: it is a directory")], [])
    import rasterio
    from rasterio.errors import RasterioError

    warnings: list[Problem] = []
    try:
        with rasterio.open(location) as source:
            if source.crs is None:
                return DemReading(None, [Problem("", "the DEM has no coordinate reference system: georeference it "
                                                     "(QGIS: Raster > Projections > Assign Projection)")], [])
            metres, unit_said, problems = _metres_per_unit(source, unit)
            if problems or extent is None:
                return DemReading(None, problems, [], unit_said)
            if source.count > 1:
                warnings.append(Problem("", f"the DEM has {source.count} bands: band 1 is the elevation"))
            from rasterio.warp import transform_bounds

            covered = Extent(*transform_bounds(source.crs, "EPSG:4326", *source.bounds, densify_pts=21))
            wanted = extent.grown(TERRAIN_MARGIN_NM)
            area = wanted.overlap(covered)
            if area is None:
                return DemReading(None, [Problem("", f"the DEM ({_extent_text(covered)}) does not overlap the "
                                                     f"mission's extent ({_extent_text(extent)})")], [], unit_said)
            if not covered.contains(extent):
                warnings.append(Problem("", f"the DEM ({_extent_text(covered)}) covers only part of the mission's extent "
                                            f"({_extent_text(extent)}); the ground outside it is at sea level"))
            window = _native_window(source, area)
            if window is not None and (window[0].stop - window[0].start) * (window[1].stop - window[1].start) <= MAX_TERRAIN_NODES:
                rows, cols = window
                grid = source.read(1, window=((rows.start, rows.stop), (cols.start, cols.stop))).astype(np.float64)
                if source.nodata is not None:
                    grid[grid == source.nodata] = np.nan
                t = source.transform
                lons = _node_axis(t.c + 0.5 * t.a, t.a, source.width)[cols]
                lats = _node_axis(t.f + 0.5 * t.e, t.e, source.height)[rows]
                west, east, north, south = float(lons[0]), float(lons[-1]), float(lats[0]), float(lats[-1])
            else:
                grid, area = _resampled(source, area)
                west, south, east, north = (round(v, _DEGREE_DECIMALS) for v in (area.west, area.south, area.east, area.north))
    except RasterioError as error:
        return DemReading(None, [Problem("", f"cannot read the DEM: {error}")], [])
    missing = ~np.isfinite(grid)
    if missing.all():
        return DemReading(None, [Problem("", "the DEM has no data over the mission's extent")], warnings, unit_said)
    if missing.any():
        warnings.append(Problem("", f"{int(missing.sum())} of {grid.size} grid nodes have no data in the DEM: set to sea level"))
    feet = np.where(missing, 0.0, grid) * metres * FEET_PER_METRE
    # Feet to the hundredth: below any DEM's accuracy, and the mission file stays readable.
    feet = np.round(feet, 2)
    return DemReading(Terrain(west=west, south=south, east=east, north=north, elevation_ft=feet), [], warnings, unit_said)


def _extent_text(extent: Extent) -> str:
    return f"lon {extent.west:.4f}..{extent.east:.4f}, lat {extent.south:.4f}..{extent.north:.4f}"


def dem_bytes(terrain: Terrain) -> bytes:
    """The terrain as a GeoTIFF: EPSG:4326, one float32 band in feet (band unit `ft`), one pixel
    per grid node centred on it (row 0 on the north edge, as in the mission), deflate-compressed."""
    from rasterio.io import MemoryFile
    from rasterio.transform import Affine

    grid = np.asarray(terrain.elevation_ft, dtype=np.float32)
    rows, cols = grid.shape
    dx = (terrain.east - terrain.west) / (cols - 1)
    dy = (terrain.north - terrain.south) / (rows - 1)
    profile = {
        "driver": "GTiff", "width": cols, "height": rows, "count": 1, "dtype": "float32", "crs": "EPSG:4326",
        "transform": Affine(dx, 0.0, terrain.west - dx / 2, 0.0, -dy, terrain.north + dy / 2), "compress": "deflate",
    }
    with MemoryFile() as memory:
        with memory.open(**profile) as target:
            target.write(grid, 1)
            target.units = ("ft",)
            target.set_band_description(1, "elevation, feet above mean sea level")
        return bytes(memory.read())


def write_dem(path: str | Path, terrain: Terrain) -> Path:
    """Write `dem_bytes(terrain)` to `path` atomically; returns the path."""
    return write_bytes_atomic(Path(path), dem_bytes(terrain))

