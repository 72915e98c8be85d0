"""The default resolutions of the epsilon archive, computed once per mission before any search
(docs/MODEL.md, "Archives and stopping").

A mission's scale is read off a fixed sample of weighted random plans (the paper's best mix,
its own seed, so every run of a mission gets the same defaults whatever its seed): the
median of each objective over the sample is a "typical plan". Each resolution is 1 % of that
typical value, rounded to 1, 2 or 5 x 10^k in the objective's unit, never finer than a minute
of makespan or flight time, a kilogram, a nautical mile or one cost unit; risk resolves to one
percentage point and UAVs to one UAV. On the bundled datasets this keeps archives of tens to a
few hundred plans (docs/MODEL.md gives the figures). Anchors are 0: boxes count from zero in
every objective.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from common.fitness.evaluator import OBJECTIVES, Fitness
from common.search.plan_archive import ArchiveKind, ArchiveSpec, nice_resolution
from common.search.strategies import StrategyMix
from common.search.variation import random_population

__all__ = [
    "SCALE_SAMPLE_PLANS", "SCALE_SEED", "EPSILON_FRACTION", "typical_objectives", "default_archive_spec", "archive_spec_for",
    "archive_spec_with",
]

SCALE_SAMPLE_PLANS = 1000
SCALE_SEED = 0
EPSILON_FRACTION = 0.01
"""Each default resolution is this share of the typical plan's value."""

_FLOORS = {"cost": 1.0, "makespan_s": 60.0, "risk_pct": 1.0, "uavs": 1.0, "fuel_kg": 1.0,
           "flight_time_s": 60.0, "distance_nm": 1.0}
_FIXED = {"risk_pct": 1.0, "uavs": 1.0}


def typical_objectives(fitness: Fitness, n_plans: int = SCALE_SAMPLE_PLANS) -> np.ndarray:
    """(7,) the median of each objective over a fixed sample of weighted random plans (invalid
    plans included: their objectives are computed all the same, risk aside, which is NaN)."""
    rng = np.random.default_rng(SCALE_SEED)
    sample = random_population(fitness.space, StrategyMix.paper_best(), n_plans, rng)
    objectives = np.asarray(fitness.evaluate(sample).objectives, dtype=np.float64)
    typical = np.full(len(OBJECTIVES), np.nan)
    for i in range(len(OBJECTIVES)):
        column = objectives[:, i]
        column = column[np.isfinite(column)]
        if column.size:
            typical[i] = float(np.median(column))
    return typical


def default_archive_spec(fitness: Fitness) -> ArchiveSpec:
    """The epsilon archive a run of this mission uses unless told otherwise."""
    typical = typical_objectives(fitness)
    epsilon = []
    for name, value in zip(OBJECTIVES, typical):
        if name in _FIXED:
            epsilon.append(_FIXED[name])
            continue
        floor = _FLOORS[name]
        scaled = EPSILON_FRACTION * value if np.isfinite(value) and value > 0 else floor
        epsilon.append(max(floor, nice_resolution(max(scaled, floor))))
    return ArchiveSpec(ArchiveKind.EPSILON, tuple(epsilon), (0.0,) * len(OBJECTIVES))


_DEFAULTS: list[tuple[Fitness, ArchiveSpec]] = []


def archive_spec_for(fitness: Fitness, kind: ArchiveKind | str, epsilon: tuple[float, ...] | None = None) -> ArchiveSpec:
    """The archive of a run: `full`, or `epsilon` with the seven resolutions given or, when
    None, the mission's defaults (computed once per Fitness and kept for the last few)."""
    kind = ArchiveKind(kind)
    if kind is ArchiveKind.FULL:
        return ArchiveSpec.full()
    if epsilon is not None:
        return ArchiveSpec(ArchiveKind.EPSILON, tuple(float(e) for e in epsilon), (0.0,) * len(OBJECTIVES))
    for known, spec in _DEFAULTS:
        if known is fitness:
            return spec
    spec = default_archive_spec(fitness)
    _DEFAULTS.insert(0, (fitness, spec))
    del _DEFAULTS[4:]
    return spec


def archive_spec_with(fitness: Fitness, kind: ArchiveKind | str, overrides: Mapping[str, float] | None) -> ArchiveSpec:
    """The archive of a run whose operator named some resolutions ({front.csv objective name:
    value}, e.g. {"makespan_s": 300}): the mission's defaults with those replaced. ValueError
    for a kind other than epsilon or full, resolutions for a full archive, or an unknown name."""
    try:
        kind = ArchiveKind(kind)
    except ValueError:
        raise ValueError(f"archive must be epsilon or full, got {kind!r}") from None
    spec = archive_spec_for(fitness, kind)
    if not overrides:
        return spec
    if kind is not ArchiveKind.EPSILON:
        raise ValueError("epsilon resolutions need the epsilon archive")
    unknown = sorted(set(overrides) - set(OBJECTIVES))
    if unknown:
        raise ValueError(f"epsilon: unknown objective {', '.join(unknown)}; objectives are {', '.join(OBJECTIVES)}")
    return spec.with_epsilon(overrides, OBJECTIVES)
