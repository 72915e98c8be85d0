"""Tests of GeoTIFF terrain (common/files/dem.py): the exact way back of an exported grid, the
vertical unit (metres unless the file says feet), reprojection from UTM, the node bound, and
DEMs that cannot be used. Every DEM is made here with rasterio."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.crs import CRS
from rasterio.transform import Affine
from rasterio.warp import transform

from common.files.dem import FEET_PER_METRE, MAX_TERRAIN_NODES, TERRAIN_MARGIN_NM, Extent, VerticalUnit, dem_bytes, read_dem
from common.mission.model import Terrain

def from_origin(west: float, north: float, x_size: float, y_size: float) -> Affine:
    """A north-up transform (rasterio's own `from_origin` warns about affine's `*`)."""
    return Affine(x_size, 0.0, west, 0.0, -y_size, north)


# A mission near Madrid, its points' bounding box.
EXTENT = Extent(-3.9, 40.2, -3.5, 40.6)


def write_tif(path: Path, grid: np.ndarray, crs: str | CRS, transform_: object, units: str | None = None,
              nodata: float | None = None) -> Path:
    profile = {"driver": "GTiff", "width": grid.shape[1], "height": grid.shape[0], "count": 1, "dtype": "float32",
               "crs": crs, "transform": transform_, "nodata": nodata}
    with rasterio.open(path, "w", **profile) as target:
        target.write(grid.astype(np.float32), 1)
        if units is not None:
            target.units = (units,)
    return path


def lonlat_grid(path: Path, values: float | np.ndarray, units: str | None = None, step: float = 0.05) -> Path:
    """A north-up EPSG:4326 DEM over lon -4.5..-3.0, lat 39.8..41.0 (pixel edges)."""
    rows, cols = round(1.2 / step), round(1.5 / step)
    grid = np.broadcast_to(np.asarray(values, dtype=float), (rows, cols))
    return write_tif(path, grid, "EPSG:4326", from_origin(-4.5, 41.0, step, step), units)


def test_extent_grown_by_a_margin() -> None:
    """60 NM is 1 deg of latitude; in longitude it is 1 / cos(widest latitude) deg."""
    grown = Extent(-4.0, 39.0, -3.0, 40.0).grown(60.0)
    assert (grown.south, grown.north) == pytest.approx((38.0, 41.0))
    assert grown.west == pytest.approx(-4.0 - 1 / math.cos(math.radians(41.0)))
    assert grown.east == pytest.approx(-3.0 + 1 / math.cos(math.radians(41.0)))


def test_an_exported_grid_reads_back_unchanged(tmp_path: Path) -> None:
    """`dem_bytes` writes one pixel per node, centred on it, in feet with the band unit `ft`:
    read over an extent inside it, the grid comes back with the same edges and values."""
    rng = np.random.default_rng(5)
    elevation = np.round(rng.uniform(-100, 8000, (21, 31)))
    terrain = Terrain(west=-4.2, south=40.0, east=-3.0, north=40.8, elevation_ft=elevation)
    path = tmp_path / "terrain.tif"
    path.write_bytes(dem_bytes(terrain))
    with rasterio.open(path) as source:
        assert source.crs == CRS.from_epsg(4326) and source.dtypes == ("float32",) and source.units == ("ft",)
    # Grown by 20 NM (0.33 deg of latitude, 0.44 of longitude) this extent covers the whole grid.
    reading = read_dem(path, Extent(-3.8, 40.3, -3.4, 40.5))
    assert reading.problems == [] and reading.unit == "ft (the band's unit)"
    assert reading.terrain == terrain


def test_the_window_is_the_extent_grown_by_the_margin(tmp_path: Path) -> None:
    """A DEM much larger than the mission is cut to the pixel centres covering the extent grown
    by TERRAIN_MARGIN_NM (20 NM: 1/3 deg of latitude), no resampling: values are the DEM's."""
    step = 0.05
    rows, cols = 80, 120  # lat 37..41, lon -6..0
    lat_centres = 41.0 - step * (np.arange(rows) + 0.5)
    grid = np.repeat(lat_centres[:, None], cols, axis=1) * 100.0  # metres = 100 x latitude
    path = write_tif(tmp_path / "big.tif", grid, "EPSG:4326", from_origin(-6.0, 41.0, step, step))
    terrain = read_dem(path, EXTENT).terrain
    assert terrain is not None
    wanted = EXTENT.grown(TERRAIN_MARGIN_NM)
    assert terrain.north >= wanted.north and terrain.north - step < wanted.north
    assert terrain.south <= wanted.south and terrain.south + step > wanted.south
    assert terrain.west <= wanted.west and terrain.east >= wanted.east
    rows_lat = np.linspace(terrain.north, terrain.south, terrain.elevation_ft.shape[0])
    np.testing.assert_allclose(terrain.elevation_ft[:, 0], np.round(rows_lat * 100.0 * FEET_PER_METRE, 2), atol=0.02)


def test_metres_unless_the_file_says_feet(tmp_path: Path) -> None:
    """The same values read as metres without a unit or with `m`, as feet with `ft` (or
    `--dem-unit ft`): 1000 m is 3280.84 ft, 1000 ft is 1000 ft; a US-survey-foot band is 1000 x
    1200/3937 m."""
    def read(units: str | None, stated: VerticalUnit | None = None) -> float:
        path = lonlat_grid(tmp_path / f"{units}-{stated}.tif", 1000.0, units)
        terrain = read_dem(path, EXTENT, stated).terrain
        assert terrain is not None
        return float(terrain.elevation_ft[3, 3])

    assert read(None) == 3280.84
    assert read("m") == 3280.84
    assert read("metre") == 3280.84
    assert read("ft") == 1000.0
    assert read("feet") == 1000.0
    assert read(None, VerticalUnit.FOOT) == 1000.0
    assert read("ft", VerticalUnit.METRE) == 3280.84
    assert read("US survey foot") == round(1000.0 * 1200.0 / 3937.0 * FEET_PER_METRE, 2)


def test_a_vertical_crs_in_feet_says_feet(tmp_path: Path) -> None:
    """A compound CRS whose heights are NAVD88 in US survey feet (EPSG:4326+6360) reads in
    those feet (GDAL gives the vertical CRS's unit as the band's)."""
    grid = np.full((24, 30), 1000.0)
    path = write_tif(tmp_path / "navd88ft.tif", grid, CRS.from_user_input("EPSG:4326+6360"), from_origin(-4.5, 41.0, 0.05, 0.05))
    reading = read_dem(path, EXTENT)
    assert reading.problems == [] and reading.unit == "US survey foot (the band's unit)"
    assert reading.terrain is not None
    assert float(reading.terrain.elevation_ft[0, 0]) == round(1000.0 * 1200.0 / 3937.0 * FEET_PER_METRE, 2)


def test_a_utm_dem_is_reprojected(tmp_path: Path) -> None:
    """A DEM in UTM 30N (EPSG:32630, 500 m pixels) holding the plane z = 1 m per km east +
    2 m per km north of (500 km E, 4 400 km N) becomes a [lon, lat] grid whose every node holds
    the plane's value at that node's UTM position, within a few feet (bilinear over a 500 m cell
    of a plane is exact up to the projection's curvature there)."""
    west_m, north_m, pixel_m, size = 440_000.0, 4_520_000.0, 500.0, 300
    easting = west_m + pixel_m * (np.arange(size) + 0.5)
    northing = north_m - pixel_m * (np.arange(size) + 0.5)
    e_grid, n_grid = np.meshgrid(easting, northing)

    def plane_m(e: np.ndarray, n: np.ndarray) -> np.ndarray:
        return 500.0 + 0.001 * (e - 500_000.0) + 0.002 * (n - 4_400_000.0)

    path = write_tif(tmp_path / "utm.tif", plane_m(e_grid, n_grid), "EPSG:32630", from_origin(west_m, north_m, pixel_m, pixel_m))
    reading = read_dem(path, EXTENT)
    assert reading.problems == []
    terrain = reading.terrain
    assert terrain is not None
    rows, cols = terrain.elevation_ft.shape
    assert rows * cols <= MAX_TERRAIN_NODES
    lons = np.linspace(terrain.west, terrain.east, cols)
    lats = np.linspace(terrain.north, terrain.south, rows)
    lon_grid, lat_grid = np.meshgrid(lons, lats)
    e, n = transform("EPSG:4326", "EPSG:32630", lon_grid.ravel().tolist(), lat_grid.ravel().tolist())
    expected_ft = plane_m(np.array(e), np.array(n)).reshape(rows, cols) * FEET_PER_METRE
    inside = (np.array(e) > west_m + pixel_m).reshape(rows, cols) & (np.array(e) < west_m + (size - 1) * pixel_m).reshape(rows, cols)
    inside &= (np.array(n) < north_m - pixel_m).reshape(rows, cols) & (np.array(n) > north_m - (size - 1) * pixel_m).reshape(rows, cols)
    assert inside.mean() > 0.9
    np.testing.assert_allclose(terrain.elevation_ft[inside], expected_ft[inside], atol=3.0)
    # GDAL's estimate of the DEM's own spacing, one square step in degrees between 500 m of
    # latitude (0.0045 deg) and 500 m of longitude at 40-41 deg N (0.0059-0.0060 deg).
    assert 0.0045 < (terrain.north - terrain.south) / (rows - 1) < 0.0060
    assert (terrain.east - terrain.west) / (cols - 1) == pytest.approx((terrain.north - terrain.south) / (rows - 1), rel=0.02)


def test_a_dem_finer_than_the_node_bound_is_averaged_down(tmp_path: Path) -> None:
    """A 1500 x 1500 DEM (2.25 M pixels) over the extent is coarsened to at most
    MAX_TERRAIN_NODES nodes by averaging: a fine +-100 m checkerboard on 1000 m averages to
    about 1000 m, where picking the nearest pixel would give 900 or 1100."""
    size = 1500
    checker = np.indices((size, size)).sum(axis=0) % 2 * 200.0 - 100.0
    step = 0.6 / size
    path = write_tif(tmp_path / "fine.tif", 1000.0 + checker, "EPSG:4326", from_origin(-4.0, 40.7, step, step))
    terrain = read_dem(path, Extent(-3.8, 40.3, -3.6, 40.5)).terrain
    assert terrain is not None
    assert terrain.elevation_ft.size <= MAX_TERRAIN_NODES
    interior = terrain.elevation_ft[2:-2, 2:-2] / FEET_PER_METRE
    assert np.abs(interior - 1000.0).max() < 50.0


def test_nodata_is_sea_level_with_a_warning(tmp_path: Path) -> None:
    """Nodata pixels (and NaN) become 0 ft, and the warning counts them."""
    grid = np.full((24, 30), 100.0)
    grid[5, 5] = -9999.0
    grid[6, 6] = np.nan
    path = write_tif(tmp_path / "holes.tif", grid, "EPSG:4326", from_origin(-4.5, 41.0, 0.05, 0.05), nodata=-9999.0)
    reading = read_dem(path, EXTENT)
    assert reading.terrain is not None
    assert (reading.terrain.elevation_ft == 0.0).sum() == 2
    assert [str(w) for w in reading.warnings] == [f"2 of {reading.terrain.elevation_ft.size} grid nodes have no data in the DEM: set to sea level"]


def test_dems_that_cannot_be_used(tmp_path: Path) -> None:
    """A missing file, a file that is no raster, a raster without a CRS, a unit that is neither
    metres nor feet, a DEM that misses the mission and one with no data over it: one problem
    each, no terrain."""
    def problems(path: Path) -> list[str]:
        reading = read_dem(path, EXTENT)
        assert reading.terrain is None
        return [str(p) for p in reading.problems]

    assert problems(tmp_path / "absent.tif") == ["cannot read the file: no such file"]
    (tmp_path / "text.tif").write_text("not a raster")
    assert problems(tmp_path / "text.tif")[0].startswith("cannot read the DEM: ")
    with rasterio.open(tmp_path / "nocrs.tif", "w", driver="GTiff", width=4, height=4, count=1, dtype="float32",
                       transform=from_origin(-4.0, 41.0, 0.1, 0.1)) as target:
        target.write(np.zeros((4, 4), dtype=np.float32), 1)
    assert problems(tmp_path / "nocrs.tif")[0].startswith("the DEM has no coordinate reference system")
    assert problems(lonlat_grid(tmp_path / "fathoms.tif", 10.0, "fathom")) == [
        "unknown vertical unit 'fathom' of band 1: expected metres or feet (or state it with --dem-unit m|ft)"
    ]
    far = write_tif(tmp_path / "far.tif", np.zeros((10, 10)), "EPSG:4326", from_origin(10.0, 50.0, 0.1, 0.1))
    assert problems(far)[0].startswith("the DEM (lon 10.0000..11.0000, lat 49.0000..50.0000) does not overlap")
    empty = write_tif(tmp_path / "empty.tif", np.full((24, 30), -1.0), "EPSG:4326", from_origin(-4.5, 41.0, 0.05, 0.05), nodata=-1.0)
    assert problems(empty) == ["the DEM has no data over the mission's extent"]


def test_a_dem_that_misses_part_of_the_mission_is_warned_about(tmp_path: Path) -> None:
    """A DEM that covers the mission's extent only in part is used, with a warning that the
    ground beyond it is at sea level; one that misses only the margin is not warned about."""
    path = write_tif(tmp_path / "half.tif", np.zeros((10, 10)), "EPSG:4326", from_origin(-3.7, 40.5, 0.02, 0.02))
    reading = read_dem(path, EXTENT)
    assert reading.terrain is not None
    assert "covers only part of the mission's extent" in str(reading.warnings[0])
    snug = write_tif(tmp_path / "snug.tif", np.zeros((22, 22)), "EPSG:4326", from_origin(-3.92, 40.62, 0.02, 0.02))
    assert read_dem(snug, EXTENT).warnings == []
