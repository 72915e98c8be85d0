"""Theta* any-angle grid search (Daniel et al. 2010), the route planner the paper uses (docs/MODEL.md, How a plan flies)."""
from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np
import shapely

from common.geometry.obstacles import ObstacleIndex

__all__ = ["theta_star_route"]

# Grid margin around the obstacles' (and endpoints') bounding box, in cells.
_MARGIN_CELLS = 2

_NEIGHBOUR_STEPS = ((-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1))


def theta_star_route(
    start_xy: np.ndarray,
    goal_xy: np.ndarray,
    obstacles: Sequence[shapely.Polygon],
    cell_nm: float = 1.0,
) -> np.ndarray | None:
    """Theta* route (k, 2) NM from `start_xy` (2,) to `goal_xy` (2,) around `obstacles`, or None.

    The grid has `cell_nm` spacing over the bounding box of the obstacles and both endpoints,
    plus a two-cell margin; start and goal are extra nodes linked to the corners of their cells.
    Line of sight is the exact test of `ObstacleIndex.segments_clear` (the open segment enters
    no obstacle interior), so the route never enters an interior either. None when start or
    goal lies strictly inside an obstacle or the search finds no way through the grid.
    """
    if not cell_nm > 0:
        raise ValueError(f"cell_nm: expected a positive cell size in NM, got {cell_nm!r}")
    start = np.asarray(start_xy, dtype=float).reshape(2)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    index = ObstacleIndex.of(obstacles)
    if index.strictly_inside(np.stack([start, goal])).any():
        return None
    if index.segments_clear(start[None], goal[None])[0]:
        return np.stack([start, goal])

    lo = np.minimum(np.minimum(start, goal), index.bounds[:, :2].min(axis=0)) - _MARGIN_CELLS * cell_nm
    hi = np.maximum(np.maximum(start, goal), index.bounds[:, 2:].max(axis=0)) + _MARGIN_CELLS * cell_nm
    nx, ny = (np.ceil((hi - lo) / cell_nm).astype(int) + 1).tolist()
    gx, gy = np.meshgrid(lo[0] + cell_nm * np.arange(nx), lo[1] + cell_nm * np.arange(ny))
    n_grid = nx * ny
    # Node n < n_grid is grid node (ix, iy) = (n % nx, n // nx); then start, then goal.
    node_xy = np.concatenate([np.stack([gx.ravel(), gy.ravel()], axis=1), start[None], goal[None]])
    start_id, goal_id = n_grid, n_grid + 1
    open_node = np.ones(n_grid + 2, dtype=bool)
    open_node[:n_grid] = ~index.strictly_inside(node_xy[:n_grid])

    def cell_corners(xy: np.ndarray) -> list[int]:
        ix, iy = np.floor((xy - lo) / cell_nm).astype(int).tolist()
        return [
            cy * nx + cx
            for cx in (ix, ix + 1)
            for cy in (iy, iy + 1)
            if 0 <= cx < nx and 0 <= cy < ny and open_node[cy * nx + cx]
        ]

    goal_corners = set(cell_corners(goal))

    def neighbours(node: int) -> list[int]:
        if node == start_id:
            return cell_corners(start)
        ix, iy = node % nx, node // nx
        found = [
            (iy + sy) * nx + ix + sx
            for sx, sy in _NEIGHBOUR_STEPS
            if 0 <= ix + sx < nx and 0 <= iy + sy < ny and open_node[(iy + sy) * nx + ix + sx]
        ]
        if node in goal_corners:
            found.append(goal_id)
        return found

    def heuristic(node: int) -> float:
        return float(np.hypot(*(node_xy[node] - goal)))

    g_nm = np.full(n_grid + 2, np.inf)
    parent = np.full(n_grid + 2, -1, dtype=np.int64)
    closed = np.zeros(n_grid + 2, dtype=bool)
    g_nm[start_id] = 0.0
    parent[start_id] = start_id
    heap: list[tuple[float, int]] = [(heuristic(start_id), start_id)]
    while heap:
        _, node = heapq.heappop(heap)
        if closed[node]:
            continue
        if node == goal_id:
            break
        closed[node] = True
        candidates = np.array([n for n in neighbours(node) if not closed[n]], dtype=np.int64)
        if not len(candidates):
            continue
        # Path 2 of Theta*: straight from the parent where it can see the neighbour; else path 1.
        via_parent = index.segments_clear(np.broadcast_to(node_xy[parent[node]], (len(candidates), 2)), node_xy[candidates])
        via = np.where(via_parent, parent[node], node)
        need_own = ~via_parent
        if need_own.any():
            own_clear = index.segments_clear(
                np.broadcast_to(node_xy[node], (int(need_own.sum()), 2)), node_xy[candidates[need_own]]
            )
            reachable = np.ones(len(candidates), dtype=bool)
            reachable[need_own] = own_clear
            candidates, via = candidates[reachable], via[reachable]
        cost = g_nm[via] + np.hypot(*(node_xy[candidates] - node_xy[via]).T)
        for neighbour, through, new_g in zip(candidates.tolist(), via.tolist(), cost.tolist()):
            if new_g < g_nm[neighbour]:
                g_nm[neighbour] = new_g
                parent[neighbour] = through
                heapq.heappush(heap, (new_g + heuristic(neighbour), neighbour))
    if parent[goal_id] < 0:
        return None
    route = [goal_id]
    while route[-1] != start_id:
        route.append(int(parent[route[-1]]))
    return node_xy[route[::-1]].copy()
