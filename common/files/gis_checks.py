"""Checks of GIS inputs that look wrong though they are legal, and features named as a GIS user
sees them (docs/GIS.md, "Problems and warnings").

A user of QGIS knows a feature by its role and id, not by its place in the file: problems say
`features[4] (task 'coast-road').geometry`, not `features[4].geometry`. A coordinate far from
all the others is most often a feature with longitude and latitude swapped: it is warned
about, with where it would be swapped.
"""
from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from common.errors import Problem, SourcedProblem
from common.geometry.projection import geodesic_nm

__all__ = ["OUTLIER_MEDIAN_FACTOR", "OUTLIER_MIN_NM", "FeatureSpot", "named", "outlier_warnings"]

# A feature is far from the others when its nearest neighbour is further than both of these:
# missions are tens to a few hundred NM across; a swapped lon/lat moves a point by thousands.
OUTLIER_MIN_NM = 100.0
OUTLIER_MEDIAN_FACTOR = 5.0

# Vertices of one feature that the gaps are measured from: a long coastline drawn as a
# polygon needs no thousands of them to tell 100 NM from 1,000.
_MAX_VERTICES = 32

_FEATURE_PATH = re.compile(r"^features\[(\d+)\]")


@dataclass(frozen=True, slots=True)
class FeatureSpot:
    """One feature of one file: its index in `features[]`, how users name it
    (`task 'coast-road'`) and its positions (k, 2) [lon, lat]."""

    source: str
    index: int
    label: str
    lonlat: np.ndarray


def named(problems: Iterable[SourcedProblem], labels: Mapping[tuple[str, int], str]) -> list[SourcedProblem]:
    """The problems with `features[i]` followed by the feature's label (`features[4] (task
    'coast-road').geometry`) wherever (file, i) has one."""
    out: list[SourcedProblem] = []
    for sourced in problems:
        path = sourced.problem.path
        match = _FEATURE_PATH.match(path)
        label = labels.get((sourced.source, int(match.group(1)))) if match else None
        if match and label and not path[match.end():].startswith(" ("):
            path = f"{match.group(0)} ({label}){path[match.end():]}"
            sourced = SourcedProblem(sourced.source, Problem(path, sourced.problem.message))
        out.append(sourced)
    return out


def _thinned(lonlat: np.ndarray) -> np.ndarray:
    """At most `_MAX_VERTICES` of the positions (k, 2), evenly spread, the first kept."""
    if len(lonlat) <= _MAX_VERTICES:
        return lonlat
    return lonlat[np.linspace(0, len(lonlat) - 1, _MAX_VERTICES).round().astype(int)]


def _gap_nm(a: np.ndarray, others: list[np.ndarray]) -> float:
    """The great-circle distance from the nearest position of `a` to the nearest of `others`."""
    if not others:
        return 0.0
    b = np.concatenate(others)
    return float(geodesic_nm(a[:, None, :], b[None, :, :]).min())


def outlier_warnings(spots: list[FeatureSpot]) -> list[SourcedProblem]:
    """A warning for every feature further than `OUTLIER_MIN_NM` and `OUTLIER_MEDIAN_FACTOR`
    times the median of every feature's gap from its nearest neighbour, with where it would
    be with longitude and latitude swapped and how far that is from the others."""
    spots = [FeatureSpot(s.source, s.index, s.label, _thinned(s.lonlat)) for s in spots if len(s.lonlat)]
    if len(spots) < 3:
        return []  # with two features, which one is off cannot be told
    gaps = [_gap_nm(s.lonlat, [o.lonlat for o in spots if o is not s]) for s in spots]
    median = float(np.median(gaps))
    warnings: list[SourcedProblem] = []
    for spot, gap in zip(spots, gaps):
        if gap <= OUTLIER_MIN_NM or gap <= OUTLIER_MEDIAN_FACTOR * median:
            continue
        lon, lat = (float(v) for v in spot.lonlat[0])
        message = (f"{gap:,.0f} NM from the nearest other feature (the median gap is {median:,.0f} NM): "
                   f"is it misplaced?")
        if -90.0 <= lon <= 90.0:
            swapped = spot.lonlat[:, ::-1]
            swapped_gap = _gap_nm(swapped, [o.lonlat for o in spots if o is not spot])
            message += (f" With longitude and latitude swapped its first position [{lon:g}, {lat:g}] would be "
                        f"[{lat:g}, {lon:g}], {swapped_gap:,.0f} NM from the nearest other feature")
        warnings.append(SourcedProblem(spot.source, Problem(f"features[{spot.index}] ({spot.label}).geometry", message)))
    return warnings
