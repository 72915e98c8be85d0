"""GIS inputs that look wrong (`common.files.gis_checks`): a feature far from all the others is
warned about, with its swapped position; problems name features by role and id."""
from __future__ import annotations

import numpy as np

from common.errors import Problem, SourcedProblem
from common.files.gis_checks import FeatureSpot, named, outlier_warnings

# One minute of latitude is one NM (on the model's sphere, 1.0000 NM to within 0.1 %).
NM = 1.0 / 60.0


def _spot(index: int, *lonlat: tuple[float, float]) -> FeatureSpot:
    return FeatureSpot("f.geojson", index, f"task 't{index}'", np.array(lonlat, dtype=float))


def test_a_far_feature_is_warned_about_with_its_swapped_position() -> None:
    """Four features 10 NM apart along a meridian and a fifth at (40, -3): only the fifth is
    warned about (its gap is thousands of NM, the median 10 NM), and swapped back it is at
    (-3, 40), 0 NM from the first."""
    spots = [_spot(i, (-3.0, 40.0 + 10 * NM * i)) for i in range(4)] + [_spot(4, (40.0, -3.0))]
    (warning,) = outlier_warnings(spots)
    assert warning.source == "f.geojson"
    assert warning.problem.path == "features[4] (task 't4').geometry"
    assert "(the median gap is 10 NM)" in warning.problem.message
    assert "would be [-3, 40], 0 NM from the nearest other feature" in warning.problem.message


def test_spread_out_missions_and_two_features_are_not_warned_about() -> None:
    """Features 150 NM apart (over 100 NM, but not 5 times the median gap) and a pair of
    features 1,000 NM apart (which of two is off cannot be told): no warning."""
    spread = [_spot(i, (-3.0, 40.0 + 150 * NM * i)) for i in range(4)]
    assert outlier_warnings(spread) == []
    assert outlier_warnings([_spot(0, (-3.0, 40.0)), _spot(1, (-3.0, 40.0 + 1000 * NM))]) == []


def test_a_feature_beyond_100_nm_but_near_the_median_is_not_warned_about() -> None:
    """Three features 30 NM apart and one 120 NM away: 120 > 100 NM but < 5 x 30 NM: no warning;
    the same feature 160 NM away is (160 > 150)."""
    near = [_spot(i, (-3.0, 40.0 + 30 * NM * i)) for i in range(3)]
    assert outlier_warnings([*near, _spot(3, (-3.0, 40.0 + (60 + 120) * NM))]) == []
    assert len(outlier_warnings([*near, _spot(3, (-3.0, 40.0 + (60 + 160) * NM))])) == 1


def test_problems_name_features_by_role_and_id() -> None:
    """`features[i]` gets its label in brackets, in its own file only; other paths are kept."""
    problems = [
        SourcedProblem("a.geojson", Problem("features[4].geometry", "m")),
        SourcedProblem("b.geojson", Problem("features[4].geometry", "m")),
        SourcedProblem("fleet.json", Problem("uavs[0].base", "m")),
    ]
    out = named(problems, {("a.geojson", 4): "task 'coast-road'"})
    assert [str(p) for p in out] == ["a.geojson: features[4] (task 'coast-road').geometry: m",
                                     "b.geojson: features[4].geometry: m", "fleet.json: uavs[0].base: m"]
