"""The mission in its local plane (NM): points, task zones and no-fly zones grown by the margin."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from common.arrays import read_only
from common.mission.model import Mission
from common.geometry.projection import LocalProjection

__all__ = ["NFZ_QUAD_SEGMENTS", "MissionGeometry", "grow_no_fly_zone"]

# DE-9IM pattern: the line's interior meets the zone's interior (running along the zone's edge
# or touching a vertex is no crossing, as for route segments in `common.geometry.obstacles`).
_CROSSES_INTERIOR = "T********"

# Segments per quarter circle when growing an NFZ. The grown polygon is what routes avoid; its
# chords cut inside the true offset curve by margin * (1 - cos(pi / 16)), under 2 % of the margin.
NFZ_QUAD_SEGMENTS = 4


def grow_no_fly_zone(ring_xy: np.ndarray, margin_nm: float) -> shapely.Polygon:
    """The NFZ polygon (local plane, NM) grown outward by `margin_nm`."""
    polygon = shapely.Polygon(ring_xy)
    if margin_nm <= 0:
        return polygon
    return polygon.buffer(margin_nm, quad_segs=NFZ_QUAD_SEGMENTS)


@dataclass(frozen=True, slots=True)
class MissionGeometry:
    """Everything positional about a mission, projected once.

    base_xy (U, 2), gcs_xy (G, 2), entry_xy (T, 2), exit_xy (T, 2): NM in the local plane.
    task_paths: per task, the (k, 2) polyline a LineString task follows (k = 1 otherwise).
    grown_nfz: the no-fly zones grown by `settings.nfz_margin_nm`.
    """

    projection: LocalProjection
    base_xy: np.ndarray
    gcs_xy: np.ndarray
    entry_xy: np.ndarray
    exit_xy: np.ndarray
    task_paths: tuple[np.ndarray, ...]
    nfz_xy: tuple[np.ndarray, ...]
    grown_nfz: tuple[shapely.Polygon, ...]

    @classmethod
    def of(cls, mission: Mission) -> "MissionGeometry":
        projection = LocalProjection.centred_on(mission.all_lonlat())
        to_xy = projection.to_local

        def frozen(a: np.ndarray) -> np.ndarray:
            return read_only(a, float)

        task_paths = tuple(
            frozen(to_xy(np.array(t.zone.coordinates)))
            if t.zone.type == "LineString"
            else frozen(to_xy(np.array([t.zone.entry])))
            for t in mission.tasks
        )
        nfz_xy = tuple(frozen(to_xy(np.array(n.ring))) for n in mission.no_fly_zones)
        margin = mission.settings.nfz_margin_nm
        return cls(
            projection=projection,
            base_xy=frozen(to_xy(np.array([u.base for u in mission.uavs]).reshape(-1, 2))),
            gcs_xy=frozen(to_xy(np.array([g.position for g in mission.ground_stations]).reshape(-1, 2))),
            entry_xy=frozen(to_xy(np.array([t.zone.entry for t in mission.tasks]).reshape(-1, 2))),
            exit_xy=frozen(to_xy(np.array([t.zone.exit for t in mission.tasks]).reshape(-1, 2))),
            task_paths=task_paths,
            nfz_xy=nfz_xy,
            grown_nfz=tuple(grow_no_fly_zone(ring, margin) for ring in nfz_xy),
        )

    def inside_grown_nfz(self, xy: np.ndarray) -> np.ndarray:
        """(N,) bool: which of the points (N, 2) lie strictly inside some grown NFZ."""
        points = shapely.points(np.asarray(xy, dtype=float).reshape(-1, 2))
        inside = np.zeros(len(points), dtype=bool)
        for zone in self.grown_nfz:
            inside |= shapely.contains_properly(zone, points)
        return inside

    def task_crossings(self) -> tuple[tuple[int, int, int], ...]:
        """(task, NFZ, segment) index triples, in task then NFZ order, of every LineString task
        whose line enters the interior of that grown NFZ, with the first of its segments that
        does (docs/MODEL.md, "Tasks": a `path` violation for each UAV that performs it). Point
        and Polygon tasks are held at one point by the model and never cross."""
        crossings: list[tuple[int, int, int]] = []
        for t, path in enumerate(self.task_paths):
            if len(path) < 2:
                continue
            line = shapely.LineString(path)
            for k, zone in enumerate(self.grown_nfz):
                if not shapely.relate_pattern(line, zone, _CROSSES_INTERIOR):
                    continue
                segments = shapely.linestrings(np.stack([path[:-1], path[1:]], axis=1))
                first = int(np.argmax(shapely.relate_pattern(segments, zone, _CROSSES_INTERIOR)))
                crossings.append((t, k, first))
        return tuple(crossings)
