"""Hypervolume of fronts on normalised objectives (paper section 4, docs/MODEL.md "Hypervolume and
statistics").

Objectives are mapped to [0, 1] with bounds shared by every run being compared: the ideal
(per-objective minimum) and nadir (per-objective maximum) of the union of their fronts. The
reference point is 1 in every objective unless stated otherwise. A run without a valid plan
scores 0. An objective whose ideal equals its nadir (every compared plan scores the same on
it) is mapped to 0, so it contributes a factor 1 and the volume is that of the other objectives.

`hypervolume` is exact (`moocore.hypervolume`); for 7 objectives and a few hundred points it
takes seconds, so it is for final figures. `hv_approx` is a fast estimate, for progress
displays only.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import moocore
import numpy as np

__all__ = ["Normalisation", "shared_bounds", "normalise", "hypervolume", "hv_approx"]

DEFAULT_REFERENCE = 1.0


@dataclass(frozen=True, slots=True)
class Normalisation:
    """Bounds of the normalisation: ideal (M,) and nadir (M,) in objective units, and the
    reference point (a value applied to every normalised objective)."""

    ideal: np.ndarray
    nadir: np.ndarray
    reference: float = DEFAULT_REFERENCE

    @property
    def n_objectives(self) -> int:
        return int(self.ideal.shape[0])

    def as_dict(self, names: Sequence[str] | None = None) -> dict[str, object]:
        """Plain data for reports: {"ideal": {...}, "nadir": {...}, "reference_point": [...]}
        (objectives keyed by `names` when given, else lists)."""
        ideal = [float(v) for v in self.ideal]
        nadir = [float(v) for v in self.nadir]
        reference = [float(self.reference)] * self.n_objectives
        if names is None:
            return {"ideal": ideal, "nadir": nadir, "reference_point": reference}
        return {
            "ideal": dict(zip(names, ideal)),
            "nadir": dict(zip(names, nadir)),
            "reference_point": dict(zip(names, reference)),
        }


def shared_bounds(
    fronts: Sequence[np.ndarray], n_objectives: int | None = None, reference: float = DEFAULT_REFERENCE
) -> Normalisation | None:
    """Ideal and nadir of the union of `fronts` (each (N_i, M), valid plans only; empty ones
    are skipped). None when every front is empty (nothing to normalise: every HV is 0)."""
    parts = [np.asarray(f, dtype=np.float64) for f in fronts if len(f)]
    if not parts:
        return None
    union = np.concatenate(parts)
    if n_objectives is not None and union.shape[1] != n_objectives:
        raise ValueError(f"expected {n_objectives} objectives, got {union.shape[1]}")
    return Normalisation(union.min(axis=0), union.max(axis=0), reference)


def normalise(objectives: np.ndarray, bounds: Normalisation) -> np.ndarray:
    """(N, M) objectives -> (N, M) float64, (f - ideal) / (nadir - ideal); degenerate
    objectives (nadir == ideal) -> 0. Values outside the bounds are not clipped."""
    points = np.asarray(objectives, dtype=np.float64)
    span = bounds.nadir - bounds.ideal
    live = span > 0
    out = np.zeros_like(points)
    out[:, live] = (points[:, live] - bounds.ideal[live]) / span[live]
    return out


def _prepared(objectives: np.ndarray, bounds: Normalisation | None) -> np.ndarray | None:
    points = np.asarray(objectives, dtype=np.float64)
    if bounds is None or points.shape[0] == 0:
        return None
    if points.ndim != 2 or points.shape[1] != bounds.n_objectives:
        raise ValueError(f"expected objectives of shape (N, {bounds.n_objectives}), got {points.shape}")
    scaled = normalise(points, bounds)
    # Only points strictly inside the reference box contribute; moocore wants at least one.
    inside = (scaled < bounds.reference).all(axis=1)
    if not inside.any():
        return None
    return moocore.filter_dominated(scaled[inside])


def hypervolume(objectives: np.ndarray, bounds: Normalisation | None) -> float:
    """Exact hypervolume of the normalised `objectives` (N, M) against the reference point.

    N == 0 (no valid plan) or `bounds` None -> 0.0.
    """
    points = _prepared(objectives, bounds)
    if points is None or bounds is None:
        return 0.0
    return float(moocore.hypervolume(points, ref=np.full(bounds.n_objectives, bounds.reference)))


def hv_approx(objectives: np.ndarray, bounds: Normalisation | None, n_samples: int = 4096) -> float:
    """APPROXIMATE hypervolume (deterministic quasi-Monte-Carlo, moocore "Rphi-FWE+"), for
    progress displays only; never report it as a result. Same conventions as `hypervolume`."""
    points = _prepared(objectives, bounds)
    if points is None or bounds is None:
        return 0.0
    if points.shape[1] <= 3:  # exact is instant in 2-3 D
        return float(moocore.hypervolume(points, ref=np.full(bounds.n_objectives, bounds.reference)))
    return float(
        moocore.hv_approx(points, ref=np.full(bounds.n_objectives, bounds.reference), nsamples=n_samples)
    )
