"""Tests of `common.reports.survey`: lawnmower patterns worked out by hand on a 4 x 2 NM
rectangle whose entry is its centre (2, 1)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from common.geometry.obstacles import ObstacleIndex
from common.reports.survey import MAX_LANES, MIN_LANE_SPACING_NM, plan_survey

ZONE = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0], [0.0, 0.0]])
ENTRY = np.array([2.0, 1.0])
NO_OBSTACLE = ObstacleIndex.of([])
INSET = 0.02  # lane ends stop this far inside the zone


def _lane_offsets(path: np.ndarray) -> set[float]:
    """The y of the lanes a path flies (every vertex but the entry at both ends)."""
    return {round(float(y), 6) for y in path[1:-1, 1]}


def test_four_lanes_when_the_budget_allows_them():
    """Width 2 NM at 0.5 NM spacing allows 4 lanes, at y = 0.25, 0.75, 1.25, 1.75, each
    3.96 NM long; with 3 turns of 0.5 NM and 2 x hypot(1.98, 0.75) from and back to the entry
    the path is 15.84 + 1.5 + 4.2346 = 21.5746 NM, which a 22 NM budget affords."""
    pattern = plan_survey(ZONE, ENTRY, NO_OBSTACLE, [22.0])
    assert pattern is not None
    assert pattern.n_lanes == 4 and pattern.spacing_nm == pytest.approx(0.5)
    (path,) = pattern.paths
    assert _lane_offsets(path) == {0.25, 0.75, 1.25, 1.75}
    assert pattern.lengths_nm[0] == pytest.approx(15.84 + 1.5 + 2 * math.hypot(1.98, 0.75), abs=1e-9)
    assert np.allclose(path[0], ENTRY) and np.allclose(path[-1], ENTRY)
    assert set(np.round(path[1:-1, 0], 6)) == {INSET, 4 - INSET}


def test_a_smaller_budget_gets_sparser_lanes():
    """At 21 NM four lanes do not fit; three (y = 1/3, 1, 5/3, path 11.88 + 4/3 +
    2 x hypot(1.98, 2/3) = 17.392 NM) do. At 7 NM not even one lane (1.98 + 3.96 + 1.98 =
    7.92 NM) fits: no pattern."""
    pattern = plan_survey(ZONE, ENTRY, NO_OBSTACLE, [21.0])
    assert pattern is not None and pattern.n_lanes == 3
    assert pattern.lengths_nm[0] == pytest.approx(11.88 + 4 / 3 + 2 * math.hypot(1.98, 2 / 3), abs=1e-9)
    assert plan_survey(ZONE, ENTRY, NO_OBSTACLE, [7.0]) is None
    one = plan_survey(ZONE, ENTRY, NO_OBSTACLE, [8.0])
    assert one is not None and one.n_lanes == 1 and one.lengths_nm[0] == pytest.approx(7.92)


def test_two_uavs_share_the_lanes_in_two_blocks():
    """Two UAVs split the 4 lanes into {0.25, 0.75} and {1.25, 1.75}; each flies from the entry
    to one of its lanes and back from the other: hypot(1.98, 0.25) + 3.96 + 0.5 + 3.96 +
    hypot(1.98, 0.75) = 12.533 NM, so budgets of 13 NM afford 4 lanes and of 12 NM do not."""
    pattern = plan_survey(ZONE, ENTRY, NO_OBSTACLE, [13.0, 13.0])
    assert pattern is not None and pattern.n_lanes == 4
    assert _lane_offsets(pattern.paths[0]) == {0.25, 0.75}
    assert _lane_offsets(pattern.paths[1]) == {1.25, 1.75}
    expected = math.hypot(1.98, 0.25) + 3.96 + 0.5 + 3.96 + math.hypot(1.98, 0.75)
    assert pattern.lengths_nm == pytest.approx((expected, expected), abs=1e-9)
    tighter = plan_survey(ZONE, ENTRY, NO_OBSTACLE, [12.0, 12.0])
    assert tighter is not None and tighter.n_lanes < 4


def test_lanes_split_by_an_obstacle_are_never_joined_across_it():
    """An obstacle over x 1.5-2.5, y 0.6-1.4 cuts the lanes at 0.75 and 1.25 (4 lanes) and at 1
    (3 lanes); joining their pieces would cross it, so the pattern falls back to 2 lanes
    (y = 0.5 and 1.5), which pass it; every straight piece stays out of it. An obstacle across
    the whole width leaves no pattern."""
    box = shapely.box(1.5, 0.6, 2.5, 1.4)
    entry = np.array([0.5, 1.0])
    pattern = plan_survey(ZONE, entry, ObstacleIndex.of([box]), [100.0])
    assert pattern is not None and pattern.n_lanes == 2
    assert _lane_offsets(pattern.paths[0]) == {0.5, 1.5}
    path = pattern.paths[0]
    for a, b in zip(path[:-1], path[1:]):
        assert not shapely.LineString([a, b]).intersects(box.buffer(-1e-9))
    wall = shapely.box(1.5, -1.0, 2.5, 3.0)
    assert plan_survey(ZONE, entry, ObstacleIndex.of([wall]), [100.0]) is None


def test_lanes_respect_the_spacing_floor_and_the_lane_cap():
    """However large the budget, lanes are never closer than MIN_LANE_SPACING_NM nor more
    than MAX_LANES: on a 4 NM wide zone that is 8 lanes, on a 100 NM wide one 60."""
    wide = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 4.0], [0.0, 4.0], [0.0, 0.0]])
    pattern = plan_survey(wide, np.array([5.0, 2.0]), NO_OBSTACLE, [1e6])
    assert pattern is not None and pattern.n_lanes == int(4 / MIN_LANE_SPACING_NM)
    huge = np.array([[0.0, 0.0], [200.0, 0.0], [200.0, 100.0], [0.0, 100.0], [0.0, 0.0]])
    pattern = plan_survey(huge, np.array([100.0, 50.0]), NO_OBSTACLE, [1e6])
    assert pattern is not None and pattern.n_lanes == MAX_LANES
    assert pattern.spacing_nm >= MIN_LANE_SPACING_NM


def test_lanes_follow_the_long_side_of_a_rotated_zone():
    """The rectangle turned by 30 degrees gets the same lanes turned with it: the first lane
    runs at 30 degrees, and the path is as long as in the upright case."""
    angle = math.radians(30)
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    zone = ZONE @ rotation.T
    pattern = plan_survey(zone, ENTRY @ rotation.T, NO_OBSTACLE, [22.0])
    assert pattern is not None and pattern.n_lanes == 4
    first_lane = pattern.paths[0][2] - pattern.paths[0][1]
    assert abs(math.degrees(math.atan2(first_lane[1], first_lane[0])) % 180 - 30) < 1e-6
    assert pattern.lengths_nm[0] == pytest.approx(15.84 + 1.5 + 2 * math.hypot(1.98, 0.75), abs=1e-9)
