"""The region the bundled datasets are set in: central Spain around the Sistema Central.

Real places (approximate [lon, lat] of airfields, towns and restricted areas), the four UAV types
with plausible figures, and a *synthesised* elevation model whose ridges follow the real ranges
(Sierra de Gata, Peña de Francia, Béjar, Gredos, La Paramera, Malagón, Guadarrama, Somosierra,
Ayllón; Montes de Toledo to the south) over the Duero basin to the north and the Tajo basin to
the south. The relief is plausible, not surveyed: heights are within a few hundred feet of the real
crests and plains, shapes are smooth Gaussian ridges plus a fixed small ripple.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.files.fleet_file import UavSpec
from common.mission.model import ClimbProfile, CruiseProfile, Profiles, Sensor

__all__ = [
    "REGION_NAME",
    "REGION_BOUNDS",
    "TERRAIN_STEP_DEG",
    "Site",
    "SensorSpec",
    "CruiseSpec",
    "ClimbSpec",
    "UavType",
    "AIRFIELDS",
    "GCS_SITES",
    "RESTRICTED_AREAS",
    "UAV_TYPES",
    "SENSOR_TYPES",
    "region_elevation_ft",
    "elevation_at_ft",
    "uav_specs",
    "site_names",
]

REGION_NAME = "Central Spain: Sistema Central (Gredos, Guadarrama, Ayllón), Duero and Tajo basins"
# west, south, east, north (degrees)
REGION_BOUNDS = (-6.8, 39.3, -2.2, 42.0)
TERRAIN_STEP_DEG = 0.04


@dataclass(frozen=True, slots=True)
class Site:
    """A named place: [lon, lat] degrees; `radius_nm` sizes a restricted area around it."""

    name: str
    lon: float
    lat: float
    radius_nm: float = 0.0

    @property
    def lonlat(self) -> tuple[float, float]:
        return (self.lon, self.lat)


# Airfields, heliports and towns that serve as UAV bases (approximate positions).
AIRFIELDS: tuple[Site, ...] = (
    Site("Torrejon", -3.446, 40.497),
    Site("Getafe", -3.723, 40.294),
    Site("Colmenar Viejo", -3.717, 40.652),
    Site("Segovia", -4.118, 40.948),
    Site("Avila", -4.700, 40.656),
    Site("Toledo", -4.024, 39.857),
    Site("Talavera", -4.830, 39.963),
    Site("Salamanca Matacan", -5.502, 40.952),
    Site("Valladolid Villanubla", -4.852, 41.706),
    Site("Guadalajara", -3.167, 40.633),
    Site("Aranda de Duero", -3.690, 41.670),
    Site("Plasencia", -6.088, 40.031),
    Site("Ocana", -3.500, 39.940),
    Site("Medina del Campo", -4.915, 41.310),
    Site("Ciudad Rodrigo", -6.530, 40.600),
    Site("Soria Garray", -2.465, 41.770),
)

# Sites for ground control stations (military bases and signal sites, approximate).
GCS_SITES: tuple[Site, ...] = (
    Site("Torrejon", -3.430, 40.485),
    Site("Matacan", -5.490, 40.940),
    Site("Villanubla", -4.840, 41.695),
    Site("Colmenar", -3.700, 40.640),
    Site("Toledo", -4.010, 39.870),
    Site("Getafe", -3.710, 40.305),
    Site("Segovia", -4.100, 40.935),
    Site("Talavera", -4.815, 39.975),
)

# Real restricted areas: cities, nuclear plants, palaces, parks and ranges (radii plausible).
RESTRICTED_AREAS: tuple[Site, ...] = (
    Site("Madrid urban area", -3.690, 40.440, 4.0),
    Site("El Pardo", -3.780, 40.540, 2.5),
    Site("El Escorial", -4.148, 40.589, 2.0),
    Site("Trillo NPP", -2.622, 40.701, 3.0),
    Site("Almaraz NPP", -5.697, 39.808, 3.0),
    Site("Salamanca city", -5.663, 40.965, 2.5),
    Site("Valladolid city", -4.724, 41.652, 3.0),
    Site("Anchuras range", -4.830, 39.480, 5.0),
    Site("Monfrague NP", -5.980, 39.850, 4.0),
    Site("Peñalara NP core", -3.950, 40.840, 3.0),
    Site("Hoyo de Manzanares", -3.920, 40.620, 2.0),
    Site("Alcala de Henares", -3.364, 40.482, 2.0),
)


@dataclass(frozen=True, slots=True)
class SensorSpec:
    """A sensor as a UAV type carries it: extra burn (kg/h) and cost (units/h) while in use."""

    type: str
    fuel_kg_h: float
    cost_per_h: float


@dataclass(frozen=True, slots=True)
class ClimbSpec:
    speed_kn: float
    rate_ft_min: float
    fuel_kg_h: float


@dataclass(frozen=True, slots=True)
class CruiseSpec:
    speed_kn: float
    altitude_ft: float
    fuel_kg_h: float


@dataclass(frozen=True, slots=True)
class UavType:
    """Figures of one UAV type; `sensors` are those it may carry (the first always is)."""

    name: str
    fuel_kg: float
    cost_per_h: float
    max_flight_time_h: float
    range_nm: float
    max_altitude_ft: float
    climb: ClimbSpec
    descent: ClimbSpec
    min_consumption: CruiseSpec
    max_speed: CruiseSpec
    sensors: tuple[SensorSpec, ...]


SENSOR_TYPES = ("EOIR", "SAR", "ISAR", "MPR")

# MALE: an MQ-9 / Heron class. HALE: a Global Hawk class. UCAV: a nEUROn / X-47 class combat
# vehicle, fast and short-legged. URAV: a Fire Scout class unmanned rotorcraft, slow and low.
UAV_TYPES: dict[str, UavType] = {
    "MALE": UavType(
        "MALE", fuel_kg=1300.0, cost_per_h=3500.0, max_flight_time_h=20.0, range_nm=3000.0,
        max_altitude_ft=45000.0,
        climb=ClimbSpec(150.0, 1800.0, 230.0), descent=ClimbSpec(180.0, 2500.0, 60.0),
        min_consumption=CruiseSpec(170.0, 20000.0, 85.0), max_speed=CruiseSpec(240.0, 14000.0, 190.0),
        sensors=(SensorSpec("EOIR", 2.5, 40.0), SensorSpec("SAR", 6.0, 120.0), SensorSpec("MPR", 9.0, 150.0)),
    ),
    "HALE": UavType(
        "HALE", fuel_kg=6500.0, cost_per_h=9000.0, max_flight_time_h=30.0, range_nm=9000.0,
        max_altitude_ft=60000.0,
        climb=ClimbSpec(250.0, 3500.0, 900.0), descent=ClimbSpec(280.0, 3500.0, 200.0),
        min_consumption=CruiseSpec(300.0, 50000.0, 240.0), max_speed=CruiseSpec(340.0, 42000.0, 420.0),
        sensors=(SensorSpec("SAR", 10.0, 250.0), SensorSpec("EOIR", 3.0, 60.0), SensorSpec("ISAR", 12.0, 300.0)),
    ),
    "UCAV": UavType(
        "UCAV", fuel_kg=2500.0, cost_per_h=14000.0, max_flight_time_h=5.0, range_nm=1400.0,
        max_altitude_ft=42000.0,
        climb=ClimbSpec(320.0, 5000.0, 1500.0), descent=ClimbSpec(350.0, 4000.0, 350.0),
        min_consumption=CruiseSpec(380.0, 30000.0, 550.0), max_speed=CruiseSpec(480.0, 18000.0, 1150.0),
        sensors=(SensorSpec("EOIR", 3.0, 80.0), SensorSpec("ISAR", 10.0, 220.0), SensorSpec("SAR", 8.0, 200.0)),
    ),
    "URAV": UavType(
        "URAV", fuel_kg=320.0, cost_per_h=1200.0, max_flight_time_h=7.0, range_nm=500.0,
        max_altitude_ft=16000.0,
        climb=ClimbSpec(60.0, 1200.0, 60.0), descent=ClimbSpec(80.0, 1000.0, 30.0),
        min_consumption=CruiseSpec(85.0, 9500.0, 42.0), max_speed=CruiseSpec(115.0, 6500.0, 70.0),
        sensors=(SensorSpec("EOIR", 1.5, 25.0), SensorSpec("MPR", 4.0, 60.0)),
    ),
}

def uav_specs() -> dict[str, UavSpec]:
    """The UAV types as a fleet file names them (`wrnsga mission build --fleet`, docs/GIS.md),
    every sensor the type may carry listed in its order."""
    def climb(c: ClimbSpec) -> ClimbProfile:
        return ClimbProfile(c.speed_kn, c.rate_ft_min, c.fuel_kg_h)

    def cruise(c: CruiseSpec) -> CruiseProfile:
        return CruiseProfile(c.speed_kn, c.altitude_ft, c.fuel_kg_h)

    return {
        name: UavSpec(
            name, kind.fuel_kg, kind.cost_per_h, kind.max_flight_time_h, kind.range_nm, kind.max_altitude_ft,
            tuple(Sensor(s.type, s.fuel_kg_h, s.cost_per_h) for s in kind.sensors),
            Profiles(climb(kind.climb), climb(kind.descent), cruise(kind.min_consumption), cruise(kind.max_speed)),
        )
        for name, kind in UAV_TYPES.items()
    }


def site_names() -> dict[tuple[float, float], str]:
    """[lon, lat] -> name of every airfield and GCS site, to label exported bases and stations."""
    names = {site.lonlat: site.name for site in GCS_SITES}
    names.update({site.lonlat: site.name for site in AIRFIELDS})
    return names


# Crest lines (lon, lat, crest height ft, half-width km) of the synthesised ridges.
_SISTEMA_CENTRAL = (
    (-6.75, 40.22, 3800.0, 9.0),
    (-6.55, 40.24, 4600.0, 9.0),  # Sierra de Gata
    (-6.05, 40.50, 5300.0, 8.0),  # Peña de Francia
    (-5.75, 40.33, 7000.0, 8.0),  # Béjar / Candelario
    (-5.20, 40.25, 8400.0, 9.0),  # Gredos, Almanzor
    (-4.85, 40.30, 6600.0, 9.0),
    (-4.75, 40.50, 5900.0, 8.0),  # La Paramera
    (-4.30, 40.62, 5600.0, 8.0),  # Malagón
    (-3.95, 40.84, 7900.0, 9.0),  # Guadarrama, Peñalara
    (-3.58, 41.08, 6200.0, 8.0),  # Somosierra
    (-3.40, 41.18, 7400.0, 8.0),  # Ayllón, Pico del Lobo
    (-2.95, 41.26, 5600.0, 8.0),
    (-2.20, 41.32, 4300.0, 8.0),
)
_MONTES_DE_TOLEDO = (
    (-5.40, 39.48, 3200.0, 8.0),
    (-4.95, 39.45, 4000.0, 8.0),
    (-4.40, 39.52, 4500.0, 8.0),  # Rocigalgo
    (-3.90, 39.55, 3500.0, 7.0),
)
_KM_PER_DEG_LAT = 111.2


def _km_xy(lon: np.ndarray | np.floating, lat: np.ndarray | np.floating) -> tuple[np.ndarray, np.ndarray]:
    """Equirectangular km about the region's middle latitude (good enough for terrain shapes)."""
    k = _KM_PER_DEG_LAT * np.cos(np.radians(40.6))
    return lon * k, lat * _KM_PER_DEG_LAT


def _ridge(lon: np.ndarray, lat: np.ndarray, crest: tuple[tuple[float, float, float, float], ...]
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Distance (km) to the crest line, crest height and half-width there, and the signed side
    (positive north of the line), for points (any shape)."""
    px, py = _km_xy(lon, lat)
    best = np.full(px.shape, np.inf)
    height = np.zeros(px.shape)
    width = np.ones(px.shape)
    side = np.zeros(px.shape)
    for (lon0, lat0, h0, w0), (lon1, lat1, h1, w1) in zip(crest[:-1], crest[1:]):
        ax, ay = _km_xy(np.float64(lon0), np.float64(lat0))
        bx, by = _km_xy(np.float64(lon1), np.float64(lat1))
        dx, dy = bx - ax, by - ay
        t = np.clip(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
        cx, cy = ax + t * dx, ay + t * dy
        dist = np.hypot(px - cx, py - cy)
        closer = dist < best
        best = np.where(closer, dist, best)
        height = np.where(closer, h0 + t * (h1 - h0), height)
        width = np.where(closer, w0 + t * (w1 - w0), width)
        cross = dx * (py - ay) - dy * (px - ax)  # > 0 left of the segment (north for west-east)
        side = np.where(closer, np.sign(cross) * dist, side)
    return best, height, width, side


def elevation_at_ft(lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
    """Synthesised elevation (ft) at [lon, lat] degrees (arrays of any equal shape)."""
    lon = np.asarray(lon, dtype=float)
    lat = np.asarray(lat, dtype=float)
    dist, crest, width, side = _ridge(lon, lat, _SISTEMA_CENTRAL)
    # Plains: the Duero basin north of the range, the Tajo basin south of it, lower to the west.
    north_level = 2650.0 + 120.0 * np.sin(lon * 2.1)
    south_level = np.interp(lon, [-6.8, -5.0, -3.6, -2.2], [1000.0, 1250.0, 2050.0, 2600.0])
    blend = 0.5 * (1.0 + np.tanh(side / 18.0))
    plain = south_level + (north_level - south_level) * blend
    # Foothills: a broad shoulder under the narrow crest.
    elevation = plain + (crest - plain) * (0.72 * np.exp(-((dist / width) ** 2)) + 0.28 * np.exp(-((dist / (3.2 * width)) ** 2)))
    dist_t, crest_t, width_t, _ = _ridge(lon, lat, _MONTES_DE_TOLEDO)
    toledo = plain + (crest_t - plain) * np.exp(-((dist_t / width_t) ** 2))
    elevation = np.maximum(elevation, toledo)
    # A fixed ripple (valleys, hills) of a few hundred feet.
    ripple = (
        140.0 * np.sin(lon * 9.3 + lat * 4.1) * np.cos(lat * 7.7 - lon * 2.3)
        + 90.0 * np.sin(lon * 23.0 - lat * 17.0 + 1.3)
        + 60.0 * np.cos(lon * 41.0 + lat * 37.0)
    )
    return np.maximum(elevation + ripple, 0.0)


def region_elevation_ft(west: float, south: float, east: float, north: float) -> tuple[float, float, float, float, np.ndarray]:
    """The grid covering [west, east] x [south, north] on the region's fixed lattice.

    Returns (west, south, east, north, elevation) snapped outwards to multiples of
    `TERRAIN_STEP_DEG`; elevation (rows north to south, columns west to east) in whole feet.
    """
    step = TERRAIN_STEP_DEG
    i_w, i_e = int(np.floor(west / step)), int(np.ceil(east / step))
    i_s, i_n = int(np.floor(south / step)), int(np.ceil(north / step))
    lons = np.arange(i_w, i_e + 1) * step
    lats = np.arange(i_n, i_s - 1, -1) * step
    grid_lon, grid_lat = np.meshgrid(lons, lats)
    elevation = np.round(elevation_at_ft(grid_lon, grid_lat))
    return (round(i_w * step, 4), round(i_s * step, 4), round(i_e * step, 4), round(i_n * step, 4), elevation)
