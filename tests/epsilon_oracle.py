"""The brute-force test oracle of the epsilon archive: plain sequential code, one point at a
time in Python floats, independent of `common.search.epsilon_archive.EpsilonArchive`'s
vectorised update (moved out of the package: only tests use it)."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["epsilon_nondominated"]


def epsilon_nondominated(
    objectives: np.ndarray, epsilon: np.ndarray, anchors: np.ndarray
) -> np.ndarray:
    """Brute-force reference: indices kept when offering the rows one by one to an empty archive.

    Parameters
    ----------
    objectives : (m, k) float.
    epsilon, anchors : (k,) float.

    Returns
    -------
    (n,) int64 indices into ``objectives`` of the archived points, ascending.
    """
    points = [[float(value) for value in row] for row in np.asarray(objectives, dtype=np.float64)]
    resolutions = [float(value) for value in epsilon]
    origins = [float(value) for value in anchors]

    def box_and_sq_distance(point: list[float]) -> tuple[tuple[int, ...], float]:
        box = []
        sq_distance = 0.0
        for value, origin, resolution in zip(point, origins, resolutions):
            scaled = (value - origin) / resolution
            lower = math.floor(scaled)
            offset = scaled - lower
            box.append(lower)
            sq_distance = sq_distance + offset * offset
        return tuple(box), sq_distance

    def weakly_dominates(a: tuple[int, ...] | list[float], b: tuple[int, ...] | list[float]) -> bool:
        return all(x <= y for x, y in zip(a, b))

    def dominates(a: tuple[int, ...] | list[float], b: tuple[int, ...] | list[float]) -> bool:
        return weakly_dominates(a, b) and any(x < y for x, y in zip(a, b))

    archive: list[int] = []
    for index, point in enumerate(points):
        box, sq_distance = box_and_sq_distance(point)
        archived_boxes = [box_and_sq_distance(points[kept])[0] for kept in archive]
        if any(dominates(other, box) for other in archived_boxes):
            continue
        same = [position for position, other in enumerate(archived_boxes) if other == box]
        if same:
            incumbent = archive[same[0]]
            incumbent_point = points[incumbent]
            if dominates(point, incumbent_point):
                archive[same[0]] = index
            elif dominates(incumbent_point, point):
                pass
            elif sq_distance < box_and_sq_distance(incumbent_point)[1]:
                archive[same[0]] = index
            continue
        archive = [
            kept for kept, other in zip(archive, archived_boxes) if not dominates(box, other)
        ]
        archive.append(index)
    return np.array(sorted(archive), dtype=np.int64)
