"""Choosing a few plans from a front for an operator (the paper's future work, section 5).

The front's valid plans are normalised per objective to [0, 1] (0 = the front's best value,
1 = its worst); an operator's preference is a weight per objective (a named `ChoiceProfile`
or explicit weights). Three scalarisations rank the plans:

* `asf`    achievement scalarising function (Wierzbicki): max_m w_m z_m + rho * sum_m w_m z_m,
           distance to the ideal point along the preference direction; reaches every Pareto
           optimal plan, convex front or not;
* `topsis` closeness to the ideal relative to the anti-ideal, with weighted Euclidean distances
           (Hwang and Yoon): d- / (d+ + d-), larger is better;
* `knee`   the weighted sum of normalised objectives, i.e. the plan furthest below the
           hyperplane through the front's extremes (a knee in the sense of Das, 1999).

Plans with the same objective vector are offered once. Each pick is explained in one line
against the median plan of the front ("12 % cheaper than the median plan, 40 min longer").
"""
from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from common.errors import PlanError, Problem
from common.fitness.evaluator import OBJECTIVES
from common.search.pareto import non_dominated

__all__ = [
    "ChoiceProfile",
    "ChoiceMethod",
    "PROFILE_WEIGHTS",
    "FrontFile",
    "Pick",
    "read_front",
    "parse_weights",
    "profile_weights",
    "normalise_front",
    "scores",
    "pick_plans",
    "explain",
]

ASF_RHO = 1e-4
NOTABLE = 0.01  # relative differences from the median below 1 % are not worth a word


class ChoiceProfile(str, Enum):
    """Named operator preferences."""

    BALANCED = "balanced"
    CHEAP = "cheap"
    FAST = "fast"
    SAFE = "safe"
    LEAN = "lean"


class ChoiceMethod(str, Enum):
    ASF = "asf"
    TOPSIS = "topsis"
    KNEE = "knee"


# Weights per objective in `OBJECTIVES` order: cost, makespan_s, risk_pct, uavs, fuel_kg,
# flight_time_s, distance_nm. A profile leans hard on its objectives but never ignores the rest.
PROFILE_WEIGHTS: dict[ChoiceProfile, tuple[float, ...]] = {
    ChoiceProfile.BALANCED: (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0),
    ChoiceProfile.CHEAP: (6.0, 0.3, 0.3, 0.5, 2.0, 0.5, 0.5),
    ChoiceProfile.FAST: (0.3, 6.0, 0.3, 0.3, 0.3, 1.0, 0.3),
    ChoiceProfile.SAFE: (0.3, 0.3, 6.0, 0.5, 0.3, 0.3, 0.3),
    ChoiceProfile.LEAN: (0.5, 0.3, 0.3, 6.0, 2.0, 1.0, 1.0),
}


@dataclass(frozen=True, slots=True)
class FrontFile:
    """The valid plans of a `front.json`: objectives (N, 7) in `OBJECTIVES` order, the plans'
    indices in the file (N,), the plan documents (`wrnsga-plan/1`) and the mission name."""

    path: Path
    mission: str
    objectives: np.ndarray
    indices: np.ndarray
    plans: tuple[Mapping[str, object], ...]
    n_plans: int

    def __len__(self) -> int:
        return int(self.objectives.shape[0])


def read_front(path: Path) -> FrontFile:
    """Read `front.json` (wrnsga-front/1) and keep its valid plans. Raises `PlanError` when the
    file is not a front or has no valid plan."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as error:
        raise PlanError(str(path), [Problem("$", f"cannot read a front: {error}")]) from None
    if not isinstance(data, dict) or data.get("format") != "wrnsga-front/1" or not isinstance(data.get("plans"), list):
        raise PlanError(str(path), [Problem("$.format", "expected a wrnsga-front/1 document with 'plans'")])
    rows, indices, plans = [], [], []
    for entry in data["plans"]:
        if not entry.get("valid"):
            continue
        objectives = entry["objectives"]
        rows.append([float(objectives[name]) for name in OBJECTIVES])
        indices.append(int(entry["index"]))
        plans.append(entry["plan"])
    objectives_array = np.asarray(rows, dtype=np.float64).reshape(-1, len(OBJECTIVES))
    return FrontFile(path, str(data.get("mission", "")), objectives_array, np.asarray(indices, dtype=np.int64),
                     tuple(plans), len(data["plans"]))


def parse_weights(text: str) -> np.ndarray:
    """`cost=2,makespan_s=1,...` -> weights (7,); objectives not named get weight 0. Short names
    `makespan`, `risk`, `fuel`, `flight_time`, `distance` are accepted. Raises ValueError."""
    aliases = {name.split("_")[0] if name not in ("flight_time_s",) else "flight_time": name for name in OBJECTIVES}
    aliases.update({name: name for name in OBJECTIVES})
    weights = np.zeros(len(OBJECTIVES))
    for part in filter(None, (p.strip() for p in text.split(","))):
        key, sep, value = part.partition("=")
        name = aliases.get(key.strip())
        if not sep or name is None:
            raise ValueError(f"weights: expected name=value with name one of {', '.join(OBJECTIVES)}; got {part!r}")
        weight = float(value)
        if not np.isfinite(weight) or weight < 0:
            raise ValueError(f"weights: {key} must be a finite non-negative number, got {value!r}")
        weights[OBJECTIVES.index(name)] = weight
    if weights.sum() <= 0:
        raise ValueError(f"weights: at least one weight must be positive; got {text!r}")
    return weights


def profile_weights(profile: ChoiceProfile) -> np.ndarray:
    """The weights (7,) of a named profile."""
    return np.asarray(PROFILE_WEIGHTS[profile], dtype=np.float64)


def normalise_front(objectives: np.ndarray) -> np.ndarray:
    """(N, M) -> (N, M) in [0, 1] per objective over these plans; constant objectives -> 0."""
    points = np.asarray(objectives, dtype=np.float64)
    if points.shape[0] == 0:
        return points.copy()
    low, high = points.min(axis=0), points.max(axis=0)
    span = np.where(high > low, high - low, 1.0)
    return np.where(high > low, (points - low) / span, 0.0)


def scores(objectives: np.ndarray, weights: np.ndarray, method: ChoiceMethod = ChoiceMethod.ASF) -> np.ndarray:
    """(N,) scores of plans (N, M) under `weights` (M,); smaller is better for every method
    (TOPSIS's closeness is returned as 1 - closeness)."""
    z = normalise_front(objectives)
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    if method is ChoiceMethod.ASF:
        weighted = z * w
        return weighted.max(axis=1) + ASF_RHO * weighted.sum(axis=1)
    if method is ChoiceMethod.TOPSIS:
        to_ideal = np.sqrt(((w * z) ** 2).sum(axis=1))
        to_worst = np.sqrt(((w * (1.0 - z)) ** 2).sum(axis=1))
        total = to_ideal + to_worst
        closeness = np.where(total > 0, to_worst / np.where(total > 0, total, 1.0), 1.0)
        return 1.0 - closeness
    return (z * w).sum(axis=1)


@dataclass(frozen=True, slots=True)
class Pick:
    """One suggested plan: its position among the valid plans, its index in front.json, its
    score (smaller is better), its objectives (7,) and a one-line explanation."""

    position: int
    index: int
    score: float
    objectives: tuple[float, ...]
    explanation: str

    def as_dict(self) -> dict[str, object]:
        return {
            "index": self.index,
            "score": self.score,
            "objectives": dict(zip(OBJECTIVES, self.objectives)),
            "explanation": self.explanation,
        }


def pick_plans(
    objectives: np.ndarray,
    weights: np.ndarray,
    k: int = 3,
    method: ChoiceMethod = ChoiceMethod.ASF,
    indices: Sequence[int] | np.ndarray | None = None,
) -> list[Pick]:
    """The k best non-dominated plans of `objectives` (N, 7) under `weights` (7,), best first,
    one per distinct objective vector. `indices` (N,) are the plans' indices to report
    (default 0..N-1)."""
    points = np.asarray(objectives, dtype=np.float64).reshape(-1, len(OBJECTIVES))
    if k < 1 or points.shape[0] == 0:
        return []
    ids = np.arange(points.shape[0]) if indices is None else np.asarray(indices)
    keep = np.flatnonzero(non_dominated(points))
    _, first = np.unique(points[keep], axis=0, return_index=True)
    keep = keep[np.sort(first)]
    candidate_scores = scores(points[keep], weights, method)
    ranked = keep[np.lexsort((keep, candidate_scores))][:k]
    median = np.median(points, axis=0)
    w = np.asarray(weights, dtype=np.float64)
    lookup = dict(zip(keep.tolist(), candidate_scores.tolist()))
    return [
        Pick(int(p), int(ids[p]), float(lookup[int(p)]), tuple(float(v) for v in points[p]),
             explain(points[p], median, w))
        for p in ranked
    ]


def _phrase(name: str, value: float, median: float) -> str | None:
    """How one objective compares with the median, in an operator's words; None if equal."""
    diff = value - median
    if abs(diff) < 1e-9 * max(1.0, abs(median)):
        return None
    percent = abs(diff) / abs(median) * 100.0 if median else float("inf")
    lower = diff < 0
    minutes = abs(diff) / 60.0
    if (name in ("cost", "fuel_kg") and percent < 0.5) or (name.endswith("_s") and minutes < 0.5) \
            or (name == "risk_pct" and abs(diff) < 0.05) or (name == "distance_nm" and abs(diff) < 0.5):
        return None  # too small to say in these units
    if name == "cost":
        return f"{percent:.0f} % {'cheaper' if lower else 'dearer'}"
    if name == "makespan_s":
        return f"{minutes:.0f} min {'shorter' if lower else 'longer'}"
    if name == "risk_pct":
        return f"{abs(diff):.1f} risk points {'lower' if lower else 'higher'}"
    if name == "uavs":
        n = int(round(abs(diff)))
        return f"{n} UAV{'s' if n != 1 else ''} {'fewer' if lower else 'more'}" if n else None
    if name == "fuel_kg":
        return f"{percent:.0f} % {'less' if lower else 'more'} fuel"
    if name == "flight_time_s":
        return f"{minutes:.0f} min {'less' if lower else 'more'} flight time"
    return f"{abs(diff):.0f} NM {'less' if lower else 'more'} flown"


def explain(values: np.ndarray, median: np.ndarray, weights: np.ndarray, n_terms: int = 3) -> str:
    """One line: the plan's strongest gains on the most weighted objectives first, then its
    largest loss, against the median plan (values (7,), median (7,), weights (7,))."""
    values, median = np.asarray(values, dtype=float), np.asarray(median, dtype=float)
    relative = (values - median) / np.where(np.abs(median) > 0, np.abs(median), 1.0)
    weights = np.asarray(weights, dtype=float)
    gains = [m for m in np.argsort(relative * np.maximum(weights, 1e-9)) if relative[m] < -NOTABLE]
    losses = [m for m in np.argsort(-relative) if relative[m] > NOTABLE]
    loss = next((p for m in losses if (p := _phrase(OBJECTIVES[m], values[m], median[m]))), None)
    parts = [p for m in gains if (p := _phrase(OBJECTIVES[m], values[m], median[m]))]
    parts = parts[: n_terms - 1] + [loss] if loss else parts[:n_terms]
    if not parts:
        return "the median plan on every objective"
    parts[0] += " than the median plan"
    return ", ".join(parts)
