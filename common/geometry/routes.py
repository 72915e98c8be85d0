"""Exact any-angle shortest routes around grown no-fly zones, on a visibility graph (docs/MODEL.md, How a plan flies)."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from scipy.sparse import csr_array
from scipy.sparse.csgraph import dijkstra

from common.arrays import read_only
from common.geometry.obstacles import ObstacleIndex
from common.geometry.thetastar import theta_star_route

__all__ = ["RouteMethod", "Routes", "polyline_length_nm", "shortest_routes"]

# Relative tolerance of the tangency test: a cross product this small against the product of
# the two lengths counts as collinear, and collinear counts as tangent (keeping an edge is safe).
_TANGENT_RTOL = 1e-9

RouteMethod = Literal["visibility", "theta"]


def polyline_length_nm(polyline: np.ndarray) -> float:
    """Length in NM of a (k, 2) polyline in the local plane (0 for a single point)."""
    xy = np.asarray(polyline, dtype=float).reshape(-1, 2)
    if len(xy) < 2:
        return 0.0
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())


@dataclass(frozen=True, slots=True)
class Routes:
    """Shortest routes between P points of the local plane, packed for table building.

    length_nm: (P, P) NM, np.inf where no route exists, 0 on the diagonal; symmetric.
    vertex_xy: (M, 2) NM, every route's polyline one after the other.
    path_start, path_count: (P, P) int64; the route i -> j is
    vertex_xy[path_start[i, j] : path_start[i, j] + path_count[i, j]] (count 0: unreachable).
    All arrays are read-only; the route j -> i is the route i -> j reversed.
    """

    length_nm: np.ndarray
    vertex_xy: np.ndarray
    path_start: np.ndarray
    path_count: np.ndarray

    @property
    def n_points(self) -> int:
        return int(self.length_nm.shape[0])

    def path(self, i: int, j: int) -> np.ndarray | None:
        """(k, 2) NM polyline from point i to point j, endpoints included; None if unreachable.

        path(i, i) is the single point i (k = 1).
        """
        count = int(self.path_count[i, j])
        if count == 0:
            return None
        start = int(self.path_start[i, j])
        return self.vertex_xy[start : start + count]

    @classmethod
    def from_polylines(cls, points_xy: np.ndarray, polylines: dict[tuple[int, int], np.ndarray]) -> "Routes":
        """Pack routes given for pairs i < j ((k, 2) NM each, missing = unreachable).

        The diagonal gets the single points, j -> i the reversed i -> j; lengths are measured on
        the polylines i -> j (length_nm[i, j] == polyline_length_nm(path(i, j)) up to rounding)
        and copied to j -> i, so length_nm is exactly symmetric.
        """
        points_xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        n = len(points_xy)
        pieces: list[np.ndarray] = []
        path_start = np.zeros((n, n), dtype=np.int64)
        path_count = np.zeros((n, n), dtype=np.int64)
        offset = 0

        def add(i: int, j: int, polyline: np.ndarray) -> None:
            nonlocal offset
            pieces.append(polyline)
            path_start[i, j] = offset
            path_count[i, j] = len(polyline)
            offset += len(polyline)

        for i in range(n):
            add(i, i, points_xy[i : i + 1])
        for (i, j), polyline in polylines.items():
            polyline = np.asarray(polyline, dtype=float).reshape(-1, 2)
            add(i, j, polyline)
            add(j, i, polyline[::-1])
        vertex_xy = np.concatenate(pieces) if pieces else np.empty((0, 2))
        # Lengths from the packed vertices: segment lengths summed per route (float order kept).
        length_nm = np.full((n, n), np.inf)
        np.fill_diagonal(length_nm, 0.0)
        segment_nm = np.hypot(*np.diff(vertex_xy, axis=0).T) if len(vertex_xy) > 1 else np.empty(0)
        for i, j in polylines:
            start, count = path_start[i, j], path_count[i, j]
            length_nm[i, j] = length_nm[j, i] = float(segment_nm[start : start + count - 1].sum())
        return cls(read_only(length_nm), read_only(vertex_xy), read_only(path_start), read_only(path_count))


def _obstacle_vertices(index: ObstacleIndex) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices of every obstacle ring with their ring neighbours: three (V, 2) arrays NM.

    Vertices strictly inside another obstacle are dropped (no route can reach them).
    """
    vertices: list[np.ndarray] = []
    previous: list[np.ndarray] = []
    following: list[np.ndarray] = []
    for polygon in index.polygons:
        for ring in (polygon.exterior, *polygon.interiors):
            xy = np.asarray(ring.coords, dtype=float)[:-1]
            keep = np.any(xy != np.roll(xy, 1, axis=0), axis=1)
            xy = xy[keep]
            if len(xy) < 3:
                continue
            vertices.append(xy)
            previous.append(np.roll(xy, 1, axis=0))
            following.append(np.roll(xy, -1, axis=0))
    if not vertices:
        empty = np.empty((0, 2))
        return empty, empty, empty
    vertex_xy, prev_xy, next_xy = (np.concatenate(a) for a in (vertices, previous, following))
    outside = ~index.strictly_inside(vertex_xy)
    return vertex_xy[outside], prev_xy[outside], next_xy[outside]


def _tangent(vertex_xy: np.ndarray, prev_xy: np.ndarray, next_xy: np.ndarray, node_xy: np.ndarray) -> np.ndarray:
    """(V, N) bool: whether the line from node n through vertex v leaves v's ring neighbours on one side.

    A shortest route only bends at an obstacle vertex along such a tangent (the obstacle then lies
    inside the bend); other edges can never be on a shortest route and are pruned. Collinear
    counts as tangent.
    """
    d = vertex_xy[:, None, :] - node_xy[None, :, :]  # (V, N, 2)
    d_len = np.hypot(d[..., 0], d[..., 1])
    sides = []
    for neighbour_xy in (prev_xy, next_xy):
        e = neighbour_xy - vertex_xy  # (V, 2)
        cross = d[..., 0] * e[:, None, 1] - d[..., 1] * e[:, None, 0]
        tol = _TANGENT_RTOL * d_len * np.hypot(e[:, 0], e[:, 1])[:, None]
        sides.append(np.where(cross > tol, 1, np.where(cross < -tol, -1, 0)))
    return sides[0] * sides[1] >= 0


def _visibility_routes(points_xy: np.ndarray, index: ObstacleIndex) -> Routes:
    """Routes by Dijkstra on the tangent visibility graph of points and obstacle vertices."""
    n_points = len(points_xy)
    inside = index.strictly_inside(points_xy)
    vertex_xy, prev_xy, next_xy = _obstacle_vertices(index)
    node_xy = np.concatenate([points_xy, vertex_xy])
    n_nodes = len(node_xy)

    blocked_node = np.concatenate([inside, np.zeros(len(vertex_xy), dtype=bool)])
    i_idx, j_idx = np.triu_indices(n_nodes, k=1)
    usable = ~(blocked_node[i_idx] | blocked_node[j_idx])
    if len(vertex_xy):
        tangent = _tangent(vertex_xy, prev_xy, next_xy, node_xy)  # (V, N)
        at_i = i_idx >= n_points
        at_j = j_idx >= n_points
        usable[at_i] &= tangent[i_idx[at_i] - n_points, j_idx[at_i]]
        usable[at_j] &= tangent[j_idx[at_j] - n_points, i_idx[at_j]]
    i_idx, j_idx = i_idx[usable], j_idx[usable]
    clear = index.segments_clear(node_xy[i_idx], node_xy[j_idx])
    i_idx, j_idx = i_idx[clear], j_idx[clear]
    weight = np.hypot(*(node_xy[i_idx] - node_xy[j_idx]).T)
    graph = csr_array((weight, (i_idx, j_idx)), shape=(n_nodes, n_nodes))
    _, predecessors = dijkstra(graph, directed=False, indices=np.arange(n_points), return_predecessors=True)

    direct = np.zeros((n_points, n_points), dtype=bool)
    point_pairs = j_idx < n_points
    direct[i_idx[point_pairs], j_idx[point_pairs]] = True
    polylines: dict[tuple[int, int], np.ndarray] = {}
    for i in range(n_points):
        for j in range(i + 1, n_points):
            if direct[i, j]:
                # A clear straight segment is the shortest route; never bend at collinear nodes.
                polylines[(i, j)] = points_xy[[i, j]]
                continue
            if predecessors[i, j] < 0:
                continue
            nodes = [j]
            while nodes[-1] != i:
                nodes.append(int(predecessors[i, nodes[-1]]))
            polylines[(i, j)] = node_xy[nodes[::-1]]
    return Routes.from_polylines(points_xy, polylines)


def _theta_routes(points_xy: np.ndarray, index: ObstacleIndex, cell_nm: float) -> Routes:
    """Routes by Theta* for every pair (the paper's planner; slow, for comparison)."""
    polylines: dict[tuple[int, int], np.ndarray] = {}
    for i in range(len(points_xy)):
        for j in range(i + 1, len(points_xy)):
            route = theta_star_route(points_xy[i], points_xy[j], index.polygons, cell_nm=cell_nm)
            if route is not None:
                polylines[(i, j)] = route
    return Routes.from_polylines(points_xy, polylines)


def shortest_routes(
    points_xy: np.ndarray,
    obstacles: Sequence[shapely.Polygon],
    method: RouteMethod = "visibility",
    cell_nm: float = 1.0,
) -> Routes:
    """Shortest routes between every pair of `points_xy` (P, 2) NM avoiding `obstacles`' interiors.

    obstacles: grown NFZ polygons in the same plane. A route may touch an obstacle's boundary but
    never enters its interior; a point strictly inside an obstacle reaches no other point.
    method "visibility" (default) is exact: Dijkstra on the visibility graph of the points and
    the obstacle vertices. "theta" runs Theta* on a `cell_nm` grid for every pair, as the paper
    does; its routes are never shorter than the exact ones.
    """
    points_xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    index = ObstacleIndex.of(obstacles)
    if method == "theta":
        return _theta_routes(points_xy, index, cell_nm)
    if method != "visibility":
        raise ValueError(f"route method: expected 'visibility' or 'theta', got {method!r}")
    return _visibility_routes(points_xy, index)
