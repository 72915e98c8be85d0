"""Lawnmower (boustrophedon) survey patterns over a Polygon task's zone, in the mission's local
plane (NM), for the autopilot exports (docs/EXPORTS.md, "Survey of an area").

The model keeps a UAV at a Polygon task's representative point for the task's duration
(MODEL.md, "Tasks"); an autopilot is better used sweeping the area in that time. A pattern is a
set of parallel lanes across the zone (along the long side of its minimum rotated rectangle,
so that turns are few), clipped to the zone less the grown no-fly zones, split into contiguous
blocks of lanes when several UAVs share the task, each block flown back and forth from the
entry and back to it. The densest pattern whose every path fits in its UAV's time, at lanes at
least `MIN_LANE_SPACING_NM` apart, and whose every straight piece stays out of the grown no-fly
zones, is chosen; when none fits, the caller loiters at the entry as the model does.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from common.geometry.obstacles import ObstacleIndex

__all__ = ["MIN_LANE_SPACING_NM", "MAX_LANES", "SurveyPattern", "survey_lanes", "plan_survey"]

# Lanes closer than this would ask a fixed-wing UAV for turns tighter than it flies: at
# 100-400 kn a rate-one turn has a radius of 0.5-2 NM. The operator can tighten the lanes in
# QGroundControl; the exporter never asks for less.
MIN_LANE_SPACING_NM = 0.5
# A bound on the items one task adds to an autopilot mission (two per lane).
MAX_LANES = 60
# Lane ends stop this far inside the zone: its edges are straight in (lon, lat) and the lanes
# straight in the local plane, which differ by metres over a few NM; the inset keeps every lane
# end inside the zone as drawn.
_BOUNDARY_INSET_NM = 0.02


@dataclass(frozen=True, slots=True)
class SurveyPattern:
    """A survey of one Polygon task shared by k UAVs.

    n_lanes: lanes over the whole zone; spacing_nm: the distance between neighbouring lanes;
    paths: per UAV (in the order of `plan_survey`'s budgets), the (m, 2) NM polyline it flies,
    from the entry over its block of lanes and back to the entry; lengths_nm: their lengths.
    """

    n_lanes: int
    spacing_nm: float
    paths: tuple[np.ndarray, ...]
    lengths_nm: tuple[float, ...]


def _lane_frame(zone: shapely.Polygon) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors (along, across): along the longest side of the zone's minimum rotated rectangle."""
    corners = np.asarray(shapely.oriented_envelope(zone).exterior.coords)[:4]
    sides = np.diff(np.vstack([corners, corners[:1]]), axis=0)
    longest = sides[int(np.argmax(np.hypot(sides[:, 0], sides[:, 1])))]
    norm = float(np.hypot(*longest))
    along = longest / norm if norm > 0 else np.array([1.0, 0.0])
    return along, np.array([-along[1], along[0]])


def survey_lanes(zone: shapely.Polygon, flyable: shapely.Geometry, n_lanes: int) -> list[list[np.ndarray]]:
    """`n_lanes` parallel lanes, evenly spread across `zone` (lane i at (i + 1/2) widths / n
    from its edge), each clipped to `flyable`: per lane its pieces ((2, 2) NM arrays, start and
    end) in order along the lane direction. A lane that misses `flyable` has no pieces."""
    along, across = _lane_frame(zone)
    ring = np.asarray(zone.exterior.coords)
    u, v = ring @ along, ring @ across
    u_lo, u_hi = float(u.min()) - 1.0, float(u.max()) + 1.0
    v_lo, width = float(v.min()), float(v.max() - v.min())
    lanes: list[list[np.ndarray]] = []
    for i in range(n_lanes):
        offset = v_lo + (i + 0.5) * width / n_lanes
        line = shapely.LineString([u_lo * along + offset * across, u_hi * along + offset * across])
        pieces = []
        for part in shapely.get_parts(np.asarray([line.intersection(flyable)], dtype=object)):
            if isinstance(part, shapely.LineString) and part.length > 1e-9:
                ends = np.asarray(part.coords)[[0, -1]]
                if ends[0] @ along > ends[1] @ along:
                    ends = ends[::-1]
                pieces.append(ends)
        pieces.sort(key=lambda ends: float(ends[0] @ along))
        lanes.append(pieces)
    return lanes


def _polyline_nm(points: np.ndarray) -> float:
    return float(np.hypot(*np.diff(points, axis=0).T).sum()) if len(points) > 1 else 0.0


def _block_paths(block: list[list[np.ndarray]], entry_xy: np.ndarray) -> list[np.ndarray]:
    """The four back-and-forth ways of flying a block of lanes (first lane or last lane first,
    first lane forward or backward), each from the entry and back to it."""
    paths = []
    for lanes in (block, block[::-1]):
        for first_forward in (True, False):
            points = [entry_xy]
            for k, pieces in enumerate(lanes):
                forward = first_forward == (k % 2 == 0)
                ordered = pieces if forward else [p[::-1] for p in pieces[::-1]]
                points.extend(end for piece in ordered for end in piece)
            points.append(entry_xy)
            paths.append(np.asarray(points, dtype=float))
    return paths


def _clear(path: np.ndarray, obstacles: ObstacleIndex) -> bool:
    return bool(obstacles.segments_clear(path[:-1], path[1:]).all())


def plan_survey(zone_xy: np.ndarray, entry_xy: np.ndarray, obstacles: ObstacleIndex,
                budgets_nm: Sequence[float]) -> SurveyPattern | None:
    """The densest survey of the zone (ring (k, 2) NM) by len(budgets_nm) UAVs, UAV j flying at
    most budgets_nm[j] NM (its speed times its share of the task's duration), every straight
    piece clear of `obstacles` (the grown NFZs; touching their boundary is allowed). Lanes are
    at least `MIN_LANE_SPACING_NM` apart (or one per UAV when the zone is narrower), at most
    `MAX_LANES`. None when not even the sparsest pattern fits."""
    zone = shapely.Polygon(zone_xy)
    k = len(budgets_nm)
    if k == 0 or not zone.is_valid or zone.area <= 0:
        return None
    inset = zone.buffer(-_BOUNDARY_INSET_NM)
    inner = inset if inset.area > 0 else zone
    flyable = inner.difference(shapely.union_all(obstacles.polygons)) if obstacles.polygons else inner
    _, across = _lane_frame(zone)
    v = np.asarray(zone.exterior.coords) @ across
    width = float(v.max() - v.min())
    densest = max(k, min(MAX_LANES, int(width / MIN_LANE_SPACING_NM)))
    entry = np.asarray(entry_xy, dtype=float)
    for n_lanes in range(densest, k - 1, -1):
        lanes = survey_lanes(zone, flyable, n_lanes)
        blocks = [[lanes[i] for i in idx] for idx in np.array_split(np.arange(n_lanes), k)]
        paths: list[np.ndarray] = []
        for block, budget in zip(blocks, budgets_nm):
            if not any(block):
                break
            fitting = [p for p in _block_paths([pieces for pieces in block if pieces], entry)
                       if _polyline_nm(p) <= budget and _clear(p, obstacles)]
            if not fitting:
                break
            paths.append(min(fitting, key=_polyline_nm))
        if len(paths) == k:
            return SurveyPattern(n_lanes, width / n_lanes, tuple(paths), tuple(_polyline_nm(p) for p in paths))
    return None
