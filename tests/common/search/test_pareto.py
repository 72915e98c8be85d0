"""Tests of `common.search.pareto`: non-dominated filtering and duplicate-aware front merging."""
from __future__ import annotations

import moocore
import numpy as np
import pytest

from common.mission.encoding import Genomes, PlanBatch
from common.search.pareto import dominance_update, front_of, merge_fronts, non_dominated, plan_keys
from common.search.survival import ConstraintRule


def _batch(objectives: list[list[float]], violations: list[int], ids: list[int]) -> PlanBatch:
    """Plans over 3 tasks x 2 UAVs whose identity is `ids[i]` (encoded in the order and GCS
    genes), so equal ids mean identical plans."""
    n = len(ids)
    genomes = Genomes.empty(n, 3, 2)
    for row, ident in enumerate(ids):
        genomes.assign[row, :, ident % 2] = True
        genomes.gcs[row, :] = ident
        genomes.sensor[row][genomes.assign[row]] = 0
    return PlanBatch(genomes, np.array(objectives, float).reshape(n, 2), np.array(violations, np.int32))


def _ids(batch: PlanBatch) -> list[int]:
    return [int(g) for g in batch.genomes.gcs[:, 0]]


def test_non_dominated_hand_case() -> None:
    """(1,3) (2,2) (3,1) are mutually non-dominated, (2,3) is dominated by (2,2) and (1,3);
    two equal points do not dominate each other."""
    points = np.array([[1, 3], [2, 2], [3, 1], [2, 3], [2, 2]], float)
    assert non_dominated(points).tolist() == [True, True, True, False, True]
    assert non_dominated(np.zeros((0, 2))).shape == (0,)


def test_plan_keys_equal_genomes_keys() -> None:
    """The vectorised keys are byte-for-byte `Genomes.keys()`, canonicalisation included."""
    batch = _batch([[0, 0]] * 4, [0] * 4, [1, 2, 3, 1])
    g = batch.genomes
    g.path_profile[0, :, 0] = 1  # genes of unassigned pairs (UAV 0 does nothing in plan 0)
    keys = plan_keys(g)
    assert keys == g.keys()
    assert keys[0] == keys[3] and len(set(keys)) == 3


def test_merge_is_front_of_union_deduplicated() -> None:
    """merge_fronts(a, b) holds exactly the non-dominated valid plans of a + b, each plan once
    (by key), rows of `a` first; the order of merging does not change the set of plans."""
    a = _batch([[1, 5], [3, 3], [4, 4]], [0, 0, 0], [1, 2, 3])
    b = _batch([[3, 3], [2, 4], [0, 9], [0, 0]], [0, 0, 0, 2], [2, 4, 5, 6])
    merged = merge_fronts(a, b)
    assert sorted(_ids(merged)) == [1, 2, 4, 5]
    assert _ids(merged)[:2] == [1, 2]
    assert sorted(_ids(merge_fronts(b, a))) == [1, 2, 4, 5]
    c = _batch([[0, 4.5]], [0], [7])
    incremental = merge_fronts(merge_fronts(a, b), c)
    whole = front_of(PlanBatch.concat([a, b, c]))
    assert sorted(_ids(incremental)) == sorted(_ids(whole)) == [2, 4, 7]


def test_merge_keeps_equal_objectives_unless_asked() -> None:
    """Two different plans with the same objectives are both kept, unless
    one_per_objective_vector, which keeps the earlier one."""
    a = _batch([[1, 1]], [0], [1])
    b = _batch([[1, 1]], [0], [2])
    assert sorted(_ids(merge_fronts(a, b))) == [1, 2]
    assert _ids(merge_fronts(a, b, one_per_objective_vector=True)) == [1]


def test_front_without_valid_plans_is_least_violating() -> None:
    """No valid plan: the front is every distinct plan with the fewest violations; a valid plan
    arriving later replaces them all."""
    a = _batch([[0, 0]] * 3, [2, 1, 1], [1, 2, 3])
    b = _batch([[0, 0]] * 2, [1, 4], [2, 4])
    merged = merge_fronts(a, b)
    assert sorted(_ids(merged)) == [2, 3]
    assert (merged.violations == 1).all()
    valid = _batch([[9, 9]], [0], [8])
    assert _ids(merge_fronts(merged, valid)) == [8]


def test_dominance_update_hand_case() -> None:
    """Front (1,3) (3,1); newcomers (2,2) enters, (1,3) equal to an incumbent does not,
    (0,3) enters and pushes out (1,3), (4,4) is dominated, a second (2,2) is a duplicate."""
    front = np.array([[1.0, 3.0], [3.0, 1.0]])
    new = np.array([[2.0, 2.0], [1.0, 3.0], [0.0, 3.0], [4.0, 4.0], [2.0, 2.0]])
    enter, leave = dominance_update(front, new)
    assert enter.tolist() == [True, False, True, False, False]
    assert leave.tolist() == [True, False]


@pytest.mark.parametrize("seed", range(20))
def test_dominance_update_equals_front_of_union(seed: int) -> None:
    """Applying enter/leave to a front gives the non-dominated set of front + newcomers with
    one point per objective vector (incumbents first), on random small-integer objectives
    (many ties and duplicates)."""
    rng = np.random.default_rng(seed)
    m = int(rng.integers(2, 6))
    union0 = rng.integers(0, 4, size=(40, m)).astype(float)
    front = union0[moocore.is_nondominated(union0, keep_weakly=False)]
    new = rng.integers(0, 4, size=(30, m)).astype(float)
    enter, leave = dominance_update(front, new)
    updated = np.concatenate([front[~leave], new[enter]])
    union = np.concatenate([front, new])
    expected = union[moocore.is_nondominated(union, keep_weakly=False)]
    assert sorted(map(tuple, updated)) == sorted(map(tuple, expected))


def test_front_without_valid_plans_follows_the_runs_rule() -> None:
    """Under the cv rule an invalid front is the plans of least cv, whatever their count (a
    plan breaking two constraints by a hair beats one breaking one by far); the count rule
    keeps the fewest violations, as before."""
    a = _batch([[0, 0]] * 3, [2, 1, 1], [1, 2, 3])
    a = PlanBatch(a.genomes, a.objectives, a.violations, np.array([1.5, 40.0, 9.0]))
    b = _batch([[0, 0]] * 2, [1, 3], [4, 5])
    b = PlanBatch(b.genomes, b.objectives, b.violations, np.array([12.0, 1.5]))
    assert _ids(merge_fronts(a, b, rule=ConstraintRule.CV)) == [1, 5]
    assert sorted(_ids(merge_fronts(a, b))) == [2, 3, 4]
    assert _ids(front_of(a, rule=ConstraintRule.CV)) == [1]
