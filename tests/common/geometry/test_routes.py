"""Tests of common/geometry/routes.py and common/geometry/thetastar.py: exact routes around no-fly zones and Theta*."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from common.geometry.obstacles import ObstacleIndex
from common.geometry.routes import Routes, polyline_length_nm, shortest_routes
from common.geometry.thetastar import theta_star_route

SQUARE = shapely.box(-1.0, -1.0, 1.0, 1.0)


def enters_interior(polyline: np.ndarray, obstacles: list[shapely.Polygon], samples: int = 64) -> bool:
    """Independent check: does any sample along the polyline lie inside an obstacle shrunk by 1e-7 NM?"""
    t = np.linspace(0.0, 1.0, samples)[:, None]
    points = np.concatenate([a + t * (b - a) for a, b in zip(polyline[:-1], polyline[1:])])
    cores = [p.buffer(-1e-7) for p in obstacles]
    return any(shapely.contains_properly(core, shapely.points(points)).any() for core in cores if not core.is_empty)


# --- hand-computed cases -------------------------------------------------------------------


def test_route_around_one_square() -> None:
    """(-3, 0) -> (3, 0) around the square [-1, 1]^2 bends at two corners: 2 + 2 sqrt(5) NM."""
    routes = shortest_routes(np.array([[-3.0, 0.0], [3.0, 0.0]]), [SQUARE])
    expected = 2.0 + 2.0 * math.sqrt(5.0)
    assert routes.length_nm[0, 1] == pytest.approx(expected, abs=1e-12)
    assert routes.length_nm[1, 0] == pytest.approx(expected, abs=1e-12)
    path = routes.path(0, 1)
    assert path is not None and path.shape == (4, 2)
    np.testing.assert_array_equal(path[0], [-3.0, 0.0])
    np.testing.assert_array_equal(path[-1], [3.0, 0.0])
    side = path[1, 1]
    assert side in (-1.0, 1.0)
    np.testing.assert_allclose(path[1:3], [[-1.0, side], [1.0, side]])
    np.testing.assert_allclose(routes.path(1, 0), path[::-1])


def test_point_inside_obstacle_is_unreachable() -> None:
    """A point strictly inside an obstacle has inf length and no path to or from every other point."""
    points = np.array([[-3.0, 0.0], [0.2, 0.1], [3.0, 0.0]])
    routes = shortest_routes(points, [SQUARE])
    for other in (0, 2):
        assert routes.length_nm[1, other] == np.inf and routes.length_nm[other, 1] == np.inf
        assert routes.path(1, other) is None and routes.path(other, 1) is None
    assert routes.length_nm[1, 1] == 0.0
    np.testing.assert_array_equal(routes.path(1, 1), [[0.2, 0.1]])
    assert routes.length_nm[0, 2] == pytest.approx(2.0 + 2.0 * math.sqrt(5.0))


def test_no_obstacles_gives_straight_lines() -> None:
    """Without obstacles every route is the straight segment, collinear points included."""
    points = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [5.0, -3.0]])
    started = time.perf_counter()
    routes = shortest_routes(points, [])
    assert time.perf_counter() - started < 0.1
    expected = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
    np.testing.assert_allclose(routes.length_nm, expected, atol=1e-12)
    for i in range(4):
        for j in range(4):
            path = routes.path(i, j)
            assert path is not None
            np.testing.assert_array_equal(path, points[[i]] if i == j else points[[i, j]])


def test_two_overlapping_obstacles() -> None:
    """Squares [0,2]^2 and [1,3]^2 overlap; (4, 0) -> (0, 3) goes round the union via (3, 3): 3 + sqrt(10).

    The other way round, via (0, 0), is 7; the vertices (2, 2) and (1, 1) lie inside the other
    square and are never used.
    """
    obstacles = [shapely.box(0.0, 0.0, 2.0, 2.0), shapely.box(1.0, 1.0, 3.0, 3.0)]
    routes = shortest_routes(np.array([[4.0, 0.0], [0.0, 3.0]]), obstacles)
    assert routes.length_nm[0, 1] == pytest.approx(3.0 + math.sqrt(10.0), abs=1e-12)
    np.testing.assert_allclose(routes.path(0, 1), [[4.0, 0.0], [3.0, 3.0], [0.0, 3.0]])


def test_boundary_contact_is_allowed() -> None:
    """Segments along an edge or through a vertex stay straight; a point on a vertex is reachable."""
    points = np.array([[-1.0, -2.0], [-1.0, 2.0], [-2.0, 0.0], [0.0, 2.0], [1.0, 1.0]])
    routes = shortest_routes(points, [SQUARE])
    assert routes.length_nm[0, 1] == pytest.approx(4.0)  # along the edge x = -1
    assert routes.path(0, 1).shape == (2, 2)
    assert routes.length_nm[2, 3] == pytest.approx(2.0 * math.sqrt(2.0))  # through the vertex (-1, 1)
    assert routes.path(2, 3).shape == (2, 2)
    # From the corner (1, 1) into the square is blocked: round the corner (1, -1), 2 + sqrt(5).
    assert routes.length_nm[4, 0] == pytest.approx(2.0 + math.sqrt(5.0))


def test_route_through_a_pinch_between_touching_obstacles() -> None:
    """Two squares touching at the corner (0, 0): the route from (-1, 1) to (1, -1) passes through it."""
    obstacles = [shapely.box(-2.0, -2.0, 0.0, 0.0), shapely.box(0.0, 0.0, 2.0, 2.0)]
    routes = shortest_routes(np.array([[-1.0, 1.0], [1.0, -1.0]]), obstacles)
    assert routes.length_nm[0, 1] == pytest.approx(2.0 * math.sqrt(2.0))


def test_hole_of_an_obstacle() -> None:
    """Points in the hole of a ring-shaped obstacle reach each other straight, and nothing outside."""
    ring = shapely.box(-3.0, -3.0, 3.0, 3.0).difference(shapely.box(-1.0, -1.0, 1.0, 1.0))
    points = np.array([[-0.5, 0.0], [0.5, 0.5], [5.0, 0.0]])
    routes = shortest_routes(points, [ring])
    assert routes.length_nm[0, 1] == pytest.approx(math.hypot(1.0, 0.5))
    assert np.isinf(routes.length_nm[2, :2]).all() and np.isinf(routes.length_nm[:2, 2]).all()


def test_routes_arrays_are_read_only() -> None:
    """Routes is immutable: its arrays refuse writes."""
    routes = shortest_routes(np.array([[-3.0, 0.0], [3.0, 0.0]]), [SQUARE])
    for array in (routes.length_nm, routes.vertex_xy, routes.path_start, routes.path_count, routes.path(0, 1)):
        with pytest.raises(ValueError):
            array[0] = 0


def test_polyline_length() -> None:
    """A 3-4-5 polyline plus a unit step is 6 NM; a single point is 0."""
    assert polyline_length_nm(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]])) == pytest.approx(6.0)
    assert polyline_length_nm(np.array([[2.0, 2.0]])) == 0.0


def test_segments_clear_predicate() -> None:
    """The exact test: crossing the interior is blocked; along an edge, at a vertex or outside is clear."""
    index = ObstacleIndex.of([SQUARE])
    a = np.array([[-2.0, 0.0], [-1.0, -1.0], [-2.0, 0.0], [-2.0, 3.0], [0.0, 0.0], [-1.0, -1.0]])
    b = np.array([[2.0, 0.0], [1.0, -1.0], [0.0, 2.0], [2.0, 3.0], [0.0, 0.0], [1.0, 1.0]])
    np.testing.assert_array_equal(index.segments_clear(a, b), [False, True, True, True, False, False])


def test_theta_star_around_square() -> None:
    """Theta* around the square on a 0.5 NM grid finds the exact corner route and never enters it."""
    route = theta_star_route(np.array([-3.0, 0.0]), np.array([3.0, 0.0]), [SQUARE], cell_nm=0.5)
    assert route is not None
    assert polyline_length_nm(route) == pytest.approx(2.0 + 2.0 * math.sqrt(5.0), abs=1e-9)
    assert not enters_interior(route, [SQUARE])
    assert theta_star_route(np.array([0.0, 0.0]), np.array([3.0, 0.0]), [SQUARE]) is None


def test_theta_method_of_shortest_routes() -> None:
    """method='theta' gives valid routes never shorter than the exact ones, inf where those are inf."""
    points = np.array([[-3.0, 0.5], [3.0, -0.2], [0.0, 2.5], [0.0, 0.0]])
    obstacles = [SQUARE, shapely.Polygon([(2.0, 1.0), (4.0, 1.5), (2.5, 3.0)])]
    exact = shortest_routes(points, obstacles)
    theta = shortest_routes(points, obstacles, method="theta", cell_nm=0.5)
    assert np.all(theta.length_nm >= exact.length_nm - 1e-9)
    assert np.array_equal(np.isinf(theta.length_nm), np.isinf(exact.length_nm))
    assert np.isinf(theta.length_nm[3, :3]).all()  # (0, 0) is inside the square
    for i, j in ((0, 1), (0, 2), (1, 2)):
        path = theta.path(i, j)
        assert path is not None and not enters_interior(path, obstacles)


def test_speed_42_points_5_obstacles() -> None:
    """42 points around 5 grown NFZs of ~40 vertices each take well under 1 s (measured ~0.02 s)."""
    rng = np.random.default_rng(7)
    obstacles = [
        shapely.Polygon(rng.uniform(-40, 40, (6, 2))).convex_hull.buffer(4.0, quad_segs=8) for _ in range(5)
    ]
    assert all(30 <= len(o.exterior.coords) <= 60 for o in obstacles)
    index = ObstacleIndex.of(obstacles)
    points = rng.uniform(-60, 60, (200, 2))
    points = points[~index.strictly_inside(points)][:42]
    started = time.perf_counter()
    routes = shortest_routes(points, obstacles)
    elapsed = time.perf_counter() - started
    assert elapsed < 1.0, f"shortest_routes took {elapsed:.3f} s"
    assert np.isfinite(routes.length_nm).all()


# --- property tests ------------------------------------------------------------------------


@st.composite
def polygons(draw: st.DrawFn) -> shapely.Polygon:
    """A convex hull of random points or a star-shaped (generally non-convex) polygon, within [-11, 11]^2."""
    cx = draw(st.floats(-6.0, 6.0))
    cy = draw(st.floats(-6.0, 6.0))
    n = draw(st.integers(3, 9))
    angles = np.sort(np.array(draw(st.lists(st.floats(0.0, 2 * math.pi), min_size=n, max_size=n, unique=True))))
    radii = np.array(draw(st.lists(st.floats(1.0, 5.0), min_size=n, max_size=n)))
    ring = np.stack([cx + radii * np.cos(angles), cy + radii * np.sin(angles)], axis=1)
    polygon = shapely.Polygon(ring)
    if draw(st.booleans()):
        polygon = polygon.convex_hull
    assume(polygon.is_valid and isinstance(polygon, shapely.Polygon) and polygon.area > 0.05)
    return shapely.set_precision(polygon, 0.0)


@st.composite
def scenes(draw: st.DrawFn, max_points: int) -> tuple[np.ndarray, list[shapely.Polygon]]:
    """1-3 obstacles and 2..max_points points outside every obstacle, placed around the obstacles
    (centroid plus 1-9 NM in a random direction) so that many pairs are blocked."""
    obstacles = draw(st.lists(polygons(), min_size=1, max_size=3))
    n = draw(st.integers(2, max_points))
    coords = []
    for _ in range(n):
        around = obstacles[draw(st.integers(0, len(obstacles) - 1))].centroid
        angle = draw(st.floats(0.0, 2 * math.pi))
        distance = draw(st.floats(1.0, 9.0))
        coords.append((around.x + distance * math.cos(angle), around.y + distance * math.sin(angle)))
    points = np.array(coords, dtype=float)
    points = points[~ObstacleIndex.of(obstacles).strictly_inside(points)]
    assume(len(points) >= 2)
    return points, obstacles


PROPERTY = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@PROPERTY
@given(scenes(max_points=5))
def test_exact_routes_never_enter_an_interior(scene: tuple[np.ndarray, list[shapely.Polygon]]) -> None:
    """Every exact route starts and ends at its points and no sample along it is inside an obstacle."""
    points, obstacles = scene
    routes = shortest_routes(points, obstacles)
    for i in range(len(points)):
        for j in range(len(points)):
            path = routes.path(i, j)
            if path is None:
                continue
            np.testing.assert_array_equal(path[0], points[i])
            np.testing.assert_array_equal(path[-1], points[j])
            if i != j:
                assert not enters_interior(path, obstacles)


@PROPERTY
@given(scenes(max_points=3))
def test_exact_routes_bounded_by_straight_line_and_theta_star(scene: tuple[np.ndarray, list[shapely.Polygon]]) -> None:
    """straight distance <= exact route <= Theta* route + 1e-9; Theta* never enters an interior and
    never finds a route where the exact search says none exists."""
    points, obstacles = scene
    routes = shortest_routes(points, obstacles)
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            straight = float(np.hypot(*(points[j] - points[i])))
            exact = routes.length_nm[i, j]
            assert exact >= straight - 1e-9
            theta = theta_star_route(points[i], points[j], obstacles, cell_nm=1.0)
            if theta is None:
                continue
            assert not enters_interior(theta, obstacles)
            assert exact <= polyline_length_nm(theta) + 1e-9


@PROPERTY
@given(scenes(max_points=5))
def test_lengths_match_paths(scene: tuple[np.ndarray, list[shapely.Polygon]]) -> None:
    """length_nm[i, j] is polyline_length_nm(path(i, j)), inf exactly when path is None, and symmetric."""
    points, obstacles = scene
    routes = shortest_routes(points, obstacles)
    assert isinstance(routes, Routes)
    np.testing.assert_array_equal(routes.length_nm, routes.length_nm.T)
    for i in range(len(points)):
        for j in range(len(points)):
            path = routes.path(i, j)
            if path is None:
                assert routes.length_nm[i, j] == np.inf
            else:
                assert routes.length_nm[i, j] == pytest.approx(polyline_length_nm(path), rel=1e-12, abs=1e-12)
