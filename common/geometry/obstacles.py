"""Grown no-fly zones as obstacles, with the exact segment and point tests that routes are built on."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from common.arrays import read_only

__all__ = ["ObstacleIndex"]

# DE-9IM pattern: the open segment (the line's interior) meets the polygon's interior.
_CROSSES_INTERIOR = "T********"


def _polygon_parts(obstacles: Sequence[shapely.Geometry]) -> tuple[shapely.Polygon, ...]:
    """The non-empty polygons of `obstacles`, MultiPolygons split into their parts."""
    parts: list[shapely.Polygon] = []
    for geometry in obstacles:
        for part in shapely.get_parts(np.asarray([geometry], dtype=object)):
            if isinstance(part, shapely.Polygon) and not part.is_empty and part.area > 0:
                parts.append(part)
    return tuple(parts)


@dataclass(frozen=True, slots=True)
class ObstacleIndex:
    """Obstacles (grown NFZs, local plane NM) with the exact tests routes are built on.

    polygons: the K obstacle polygons; bounds: (K, 4) [xmin, ymin, xmax, ymax] NM.
    A segment is clear when its open interior does not meet any obstacle's interior: it may run
    along an edge or touch a vertex (GEOS evaluates the DE-9IM relation with robust predicates,
    so shared coordinates are compared exactly).
    """

    polygons: tuple[shapely.Polygon, ...]
    bounds: np.ndarray

    @classmethod
    def of(cls, obstacles: Sequence[shapely.Geometry]) -> "ObstacleIndex":
        """Index `obstacles` (Polygons or MultiPolygons, NM); empty ones are dropped."""
        polygons = _polygon_parts(obstacles)
        bounds = shapely.bounds(np.asarray(polygons, dtype=object)) if polygons else np.empty((0, 4))
        for polygon in polygons:
            shapely.prepare(polygon)
        return cls(polygons, read_only(np.asarray(bounds, dtype=float).reshape(-1, 4)))

    def strictly_inside(self, xy: np.ndarray) -> np.ndarray:
        """(N,) bool: which points (N, 2) NM lie in the interior of some obstacle."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        inside = np.zeros(len(xy), dtype=bool)
        if not self.polygons or not len(xy):
            return inside
        points = shapely.points(xy)
        for polygon in self.polygons:
            inside |= shapely.contains_properly(polygon, points)
        return inside

    def segments_clear(self, a_xy: np.ndarray, b_xy: np.ndarray) -> np.ndarray:
        """(M,) bool: which segments a_xy[m] -> b_xy[m] ((M, 2) NM each) enter no obstacle interior.

        A zero-length segment is clear when its point is not strictly inside an obstacle.
        """
        a_xy = np.asarray(a_xy, dtype=float).reshape(-1, 2)
        b_xy = np.asarray(b_xy, dtype=float).reshape(-1, 2)
        clear = np.ones(len(a_xy), dtype=bool)
        if not self.polygons or not len(a_xy):
            return clear
        degenerate = np.all(a_xy == b_xy, axis=1)
        if degenerate.any():
            clear[degenerate] = ~self.strictly_inside(a_xy[degenerate])
        lo = np.minimum(a_xy, b_xy)
        hi = np.maximum(a_xy, b_xy)
        overlap = (
            (lo[:, None, 0] <= self.bounds[None, :, 2])
            & (hi[:, None, 0] >= self.bounds[None, :, 0])
            & (lo[:, None, 1] <= self.bounds[None, :, 3])
            & (hi[:, None, 1] >= self.bounds[None, :, 1])
        )
        overlap[degenerate] = False
        segment_idx, polygon_idx = np.nonzero(overlap)
        if not len(segment_idx):
            return clear
        lines = shapely.linestrings(np.stack([a_xy[segment_idx], b_xy[segment_idx]], axis=1))
        polygons = np.asarray(self.polygons, dtype=object)[polygon_idx]
        crosses = shapely.relate_pattern(lines, polygons, _CROSSES_INTERIOR)
        clear[segment_idx[crosses]] = False
        return clear
