"""The mission's local plane: an azimuthal-equidistant projection in nautical miles (docs/MODEL.md, Units)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["EARTH_RADIUS_NM", "LocalProjection", "geodesic_nm"]

EARTH_RADIUS_NM = 3440.065


@dataclass(frozen=True, slots=True)
class LocalProjection:
    """Spherical azimuthal-equidistant projection centred on (`lon0`, `lat0`) degrees.

    Distances from the centre are exact on the sphere and other distances stay within 1 % for
    missions a few hundred NM across. x points east, y north, both in NM.
    """

    lon0: float
    lat0: float

    @classmethod
    def centred_on(cls, lonlat: np.ndarray) -> "LocalProjection":
        """Centre on the mean of `lonlat` (N, 2) degrees."""
        points = np.asarray(lonlat, dtype=float).reshape(-1, 2)
        return cls(float(points[:, 0].mean()), float(points[:, 1].mean()))

    def to_local(self, lonlat: np.ndarray) -> np.ndarray:
        """(..., 2) [lon, lat] degrees to (..., 2) [x, y] NM."""
        lonlat = np.asarray(lonlat, dtype=float)
        lam = np.radians(lonlat[..., 0] - self.lon0)
        phi = np.radians(lonlat[..., 1])
        phi0 = np.radians(self.lat0)
        cos_c = np.sin(phi0) * np.sin(phi) + np.cos(phi0) * np.cos(phi) * np.cos(lam)
        c = np.arccos(np.clip(cos_c, -1.0, 1.0))
        k = np.where(c > 1e-12, c / np.sin(np.where(c > 1e-12, c, 1.0)), 1.0)
        x = k * np.cos(phi) * np.sin(lam)
        y = k * (np.cos(phi0) * np.sin(phi) - np.sin(phi0) * np.cos(phi) * np.cos(lam))
        return np.stack([x, y], axis=-1) * EARTH_RADIUS_NM

    def to_lonlat(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) [x, y] NM back to (..., 2) [lon, lat] degrees."""
        xy = np.asarray(xy, dtype=float) / EARTH_RADIUS_NM
        x, y = xy[..., 0], xy[..., 1]
        c = np.hypot(x, y)
        phi0 = np.radians(self.lat0)
        safe_c = np.where(c > 1e-12, c, 1.0)
        phi = np.where(
            c > 1e-12,
            np.arcsin(np.cos(c) * np.sin(phi0) + y * np.sin(c) * np.cos(phi0) / safe_c),
            phi0,
        )
        lam = np.arctan2(x * np.sin(c), safe_c * np.cos(phi0) * np.cos(c) - y * np.sin(phi0) * np.sin(c))
        return np.stack([self.lon0 + np.degrees(lam), np.degrees(phi)], axis=-1)


def geodesic_nm(a_lonlat: np.ndarray, b_lonlat: np.ndarray) -> np.ndarray:
    """Great-circle distance in NM between (..., 2) [lon, lat] arrays (haversine)."""
    a = np.radians(np.asarray(a_lonlat, dtype=float))
    b = np.radians(np.asarray(b_lonlat, dtype=float))
    dlat = b[..., 1] - a[..., 1]
    dlon = b[..., 0] - a[..., 0]
    h = np.sin(dlat / 2) ** 2 + np.cos(a[..., 1]) * np.cos(b[..., 1]) * np.sin(dlon / 2) ** 2
    return 2 * EARTH_RADIUS_NM * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))
