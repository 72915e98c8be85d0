"""Pareto helpers on plan batches: non-dominated filtering and duplicate-aware front merging
(the engine's elitist archive, and the coordinator's merge of island fronts).

A "front" here is the non-dominated set of the valid plans (all objectives minimised). When a
batch holds no valid plan at all, its front is the set of least-violating plans by the run's
rule (`ConstraintRule`): the fewest violations, or the least total violation cv.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import moocore
import numpy as np

from common.mission.encoding import PROFILE_MIN, Genomes, PlanBatch
from common.search.survival import ConstraintRule

__all__ = ["non_dominated", "plan_keys", "unique_rows", "dominance_update", "least_violating", "front_of",
           "merge_fronts"]


def non_dominated(objectives: np.ndarray) -> np.ndarray:
    """Mask (N,) bool of the rows of `objectives` (N, M) that no other row dominates.

    Rows equal to each other do not dominate one another, so duplicates are all kept.
    """
    points = np.asarray(objectives, dtype=np.float64)
    if points.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    return np.asarray(moocore.is_nondominated(points, keep_weakly=True), dtype=bool)


def plan_keys(genomes: Genomes) -> list[bytes]:
    """One key per plan, byte-for-byte equal to `Genomes.keys()` (the canonical genes
    concatenated: profiles and sensors of unassigned pairs set to their defaults) but built
    with whole-array operations, without a copy of the genomes."""
    n = len(genomes)
    if n == 0:
        return []
    assign = genomes.assign
    parts = {
        "assign": assign,
        "path_profile": np.where(assign, genomes.path_profile, np.uint8(PROFILE_MIN)).astype(genomes.path_profile.dtype),
        "sensor": np.where(assign, genomes.sensor, np.int8(-1)).astype(genomes.sensor.dtype),
        "order": genomes.order,
        "gcs": genomes.gcs,
        "return_profile": genomes.return_profile,
    }
    columns = [np.ascontiguousarray(parts[name]).reshape(n, -1).view(np.uint8) for name in genomes.as_arrays()]
    rows = np.ascontiguousarray(np.concatenate(columns, axis=1))
    return cast(list[bytes], rows.view(np.dtype((np.void, rows.shape[1]))).reshape(n).tolist())


def unique_rows(keys: Sequence[bytes]) -> np.ndarray:
    """Indices (K,) ascending of the first occurrence of each distinct key in `keys` (N,)."""
    first: dict[bytes, int] = {}
    for i, key in enumerate(keys):
        first.setdefault(key, i)
    return np.fromiter(first.values(), dtype=np.int64, count=len(first))


def dominance_update(front: np.ndarray, newcomers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How `newcomers` (K, M) change a non-dominated set `front` (A, M) without duplicates.

    Returns enter (K,) bool: newcomers not weakly dominated by any front point nor by another
    newcomer (of equal newcomers, the first enters), and leave (A,) bool: front points
    dominated by an entering newcomer. An equal objective vector never enters: the incumbent
    stays. Cost O(A x K' x M) with K' the newcomers' own non-dominated count.
    """
    front = np.asarray(front, dtype=np.float64)
    newcomers = np.asarray(newcomers, dtype=np.float64)
    enter = np.zeros(newcomers.shape[0], dtype=bool)
    leave = np.zeros(front.shape[0], dtype=bool)
    if newcomers.shape[0] == 0:
        return enter, leave
    own = np.flatnonzero(moocore.is_nondominated(newcomers, keep_weakly=False))
    candidates = newcomers[own]
    if front.shape[0] == 0:
        enter[own] = True
        return enter, leave
    # weakly[a, k]: front point a is <= candidate k in every objective (one objective at a
    # time on contiguous (A, K) arrays: far faster than reducing a short last axis).
    m = front.shape[1]
    weakly = front[:, None, 0] <= candidates[None, :, 0]
    for j in range(1, m):
        weakly &= front[:, None, j] <= candidates[None, :, j]
    entering = ~weakly.any(axis=0)
    enter[own[entering]] = True
    if entering.any():
        incoming = candidates[entering]
        # le[k, a]: incoming k <= front a everywhere; lt: < somewhere -> k dominates a.
        le = incoming[:, None, 0] <= front[None, :, 0]
        lt = incoming[:, None, 0] < front[None, :, 0]
        for j in range(1, m):
            le &= incoming[:, None, j] <= front[None, :, j]
            lt |= incoming[:, None, j] < front[None, :, j]
        leave = np.asarray((le & lt).any(axis=0))
    return enter, leave


def least_violating(batch: PlanBatch, rule: ConstraintRule = ConstraintRule.COUNT) -> np.ndarray:
    """Indices (K,) ascending of the plans of `batch` best by `rule`: the fewest violations
    (COUNT, the paper's), or the least cv (CV), as the engine ranks invalid plans."""
    if len(batch) == 0:
        return np.zeros(0, dtype=np.int64)
    measure = batch.cv if rule is ConstraintRule.CV else batch.violations
    return np.flatnonzero(measure == measure.min())


def front_of(batch: PlanBatch, *, one_per_objective_vector: bool = False,
             rule: ConstraintRule = ConstraintRule.COUNT) -> PlanBatch:
    """The front of one batch, deduplicated by plan key (earlier rows win), in batch order.

    Valid plans present: their non-dominated set. None valid: the least-violating plans by
    `rule` (`least_violating`). With `one_per_objective_vector`, plans whose seven objectives
    are all equal to those of an earlier plan are dropped too (plans that fly the same figures
    count once).
    """
    if len(batch) == 0:
        return batch
    keep = unique_rows(plan_keys(batch.genomes))
    batch = batch.take(keep)
    valid = np.flatnonzero(batch.violations == 0)
    if valid.size == 0:
        return batch.take(least_violating(batch, rule))
    batch = batch.take(valid)
    if one_per_objective_vector:
        keep = moocore.is_nondominated(batch.objectives, keep_weakly=False)  # first of equals
    else:
        keep = non_dominated(batch.objectives)
    return batch.take(np.flatnonzero(keep))


def merge_fronts(a: PlanBatch, b: PlanBatch, *, one_per_objective_vector: bool = False,
                 rule: ConstraintRule = ConstraintRule.COUNT) -> PlanBatch:
    """The front of the union of `a` and `b` (both usually fronts already), deduplicated by
    `Genomes.keys()`; rows of `a` come first and win ties, so merging incrementally keeps the
    incumbents: `merge_fronts(merge_fronts(a, b), c)` has the same plans as the front of a + b + c.
    """
    if len(a) == 0:
        return front_of(b, one_per_objective_vector=one_per_objective_vector, rule=rule)
    if len(b) == 0:
        return front_of(a, one_per_objective_vector=one_per_objective_vector, rule=rule)
    return front_of(PlanBatch.concat([a, b]), one_per_objective_vector=one_per_objective_vector, rule=rule)
