"""Pareto helpers on plan batches: non-dominated filtering and duplicate-aware front merging
(the engine's elitist archive, and the coordinator's merge of island fronts).

A "front" here is the non-dominated set of the valid plans (all objectives minimised). When a
batch holds no valid plan at all, its front is the set of plans with the fewest violations.
"""
from __future__ import annotations

import moocore
import numpy as np

from .encoding import Genomes, PlanBatch

__all__ = ["non_dominated", "plan_keys", "unique_rows", "front_of", "merge_fronts"]


def non_dominated(objectives: np.ndarray) -> np.ndarray:
    """Mask (N,) bool of the rows of `objectives` (N, M) that no other row dominates.

    Rows equal to each other do not dominate one another, so duplicates are all kept.
    """
    points = np.asarray(objectives, dtype=np.float64)
    if points.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    return np.asarray(moocore.is_nondominated(points, keep_weakly=True), dtype=bool)


def plan_keys(genomes: Genomes) -> np.ndarray:
    """One key per plan, (N,) of numpy void scalars, byte-for-byte equal to `Genomes.keys()`
    (the canonical genes concatenated) but built without a Python loop over plans, so that
    `np.unique` can deduplicate a whole pool at once. `bytes(plan_keys(g)[i]) == g.keys()[i]`."""
    canon = genomes.canonical()
    n = len(canon)
    parts = [np.ascontiguousarray(a).reshape(n, -1).view(np.uint8) for a in canon.as_arrays().values()]
    rows = np.ascontiguousarray(np.concatenate(parts, axis=1))
    return rows.view(np.dtype((np.void, rows.shape[1]))).reshape(n)


def unique_rows(keys: np.ndarray) -> np.ndarray:
    """Indices (K,) ascending of the first occurrence of each distinct key in `keys` (N,)."""
    if keys.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    _, first = np.unique(keys, return_index=True)
    return np.sort(first)


def _first_per_objective_vector(objectives: np.ndarray) -> np.ndarray:
    """Indices (K,) ascending of the first row of each distinct objective vector."""
    _, first = np.unique(np.ascontiguousarray(objectives), axis=0, return_index=True)
    return np.sort(first)


def front_of(batch: PlanBatch, *, one_per_objective_vector: bool = False) -> PlanBatch:
    """The front of one batch, deduplicated by plan key (earlier rows win), in batch order.

    Valid plans present: their non-dominated set. None valid: the plans with the fewest
    violations. With `one_per_objective_vector`, plans whose seven objectives are all equal to
    those of an earlier plan are dropped too (plans that fly the same figures count once).
    """
    if len(batch) == 0:
        return batch
    keep = unique_rows(plan_keys(batch.genomes))
    batch = batch.take(keep)
    valid = np.flatnonzero(batch.violations == 0)
    if valid.size == 0:
        return batch.take(np.flatnonzero(batch.violations == batch.violations.min()))
    batch = batch.take(valid)
    if one_per_objective_vector:
        batch = batch.take(_first_per_objective_vector(batch.objectives))
    return batch.take(np.flatnonzero(non_dominated(batch.objectives)))


def merge_fronts(a: PlanBatch, b: PlanBatch, *, one_per_objective_vector: bool = False) -> PlanBatch:
    """The front of the union of `a` and `b` (both usually fronts already), deduplicated by
    `Genomes.keys()`; rows of `a` come first and win ties, so merging incrementally keeps the
    incumbents: `merge_fronts(merge_fronts(a, b), c)` has the same plans as the front of a + b + c.
    """
    if len(a) == 0:
        return front_of(b, one_per_objective_vector=one_per_objective_vector)
    if len(b) == 0:
        return front_of(a, one_per_objective_vector=one_per_objective_vector)
    return front_of(PlanBatch.concat([a, b]), one_per_objective_vector=one_per_objective_vector)
