"""Tests of the generic NSGA-II machinery in `common.search.nsga2`."""
from __future__ import annotations

import numpy as np
import pytest
from deap import base, creator, tools

from common.search.nsga2 import (
    crowding_distance,
    polynomial_mutation,
    rank_and_crowding,
    sbx_crossover,
    survive,
    tournament,
)


def test_crowding_hand_computed_four_points() -> None:
    """Crowding of (0,3) (1,2) (2,1) (4,0): extremes inf; (1,2): (2-0)/4 + (3-1)/3 = 7/6,
    (2,1): (4-1)/4 + (2-0)/3 = 17/12 (each gap over the objective's span)."""
    points = np.array([[0.0, 3.0], [1.0, 2.0], [2.0, 1.0], [4.0, 0.0]])
    distance = crowding_distance(points)
    assert np.isinf(distance[0]) and np.isinf(distance[3])
    assert distance[1] == pytest.approx(7 / 6)
    assert distance[2] == pytest.approx(17 / 12)


def test_crowding_degenerate_objective_adds_nothing() -> None:
    """An objective equal for every point adds nothing (no division by zero)."""
    points = np.array([[0.0, 5.0], [1.0, 5.0], [3.0, 5.0]])
    distance = crowding_distance(points)
    assert np.isfinite(distance[1]) and distance[1] == pytest.approx(1.0)


def test_valid_before_invalid_and_fewer_violations_first() -> None:
    """Every valid plan survives before any invalid one, however bad its objectives; invalid
    plans go by violation count, fewer first, ties to the lower index."""
    objectives = np.array(
        [[0.0, 0.0], [100.0, 100.0], [0.0, 0.0], [50.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
    )
    violations = np.array([3, 0, 1, 0, 1, 5, 2])
    chosen = survive(objectives, violations, 5)
    assert set(chosen[:2]) == {1, 3}
    assert list(chosen[2:]) == [2, 4, 6]
    assert list(survive(objectives, violations, 7)) == [3, 1, 2, 4, 6, 0, 5]


def test_rank_invalid_after_all_valid_fronts() -> None:
    """Invalid rows rank after every valid front, by dense violation-count rank."""
    objectives = np.array([[1.0, 1.0], [2.0, 2.0], [0.0, 0.0], [0.0, 0.0]])
    violations = np.array([0, 0, 4, 2])
    rank, _ = rank_and_crowding(objectives, violations)
    assert list(rank) == [0, 1, 3, 2]


def _make(points: np.ndarray) -> list[list[int]]:
    """DEAP individuals (a list holding the row index) minimising every objective of `points`."""
    m = points.shape[1]
    fitness_name, individual_name = f"FitnessMin{m}", f"IndividualMin{m}"
    if not hasattr(creator, fitness_name):
        creator.create(fitness_name, base.Fitness, weights=(-1.0,) * m)
        creator.create(individual_name, list, fitness=getattr(creator, fitness_name))
    cls = getattr(creator, individual_name)
    population = []
    for i, row in enumerate(points):
        ind = cls([i])
        ind.fitness.values = tuple(row)
        population.append(ind)
    return population


@pytest.mark.parametrize("m", [2, 3, 7])
@pytest.mark.parametrize("seed", range(5))
def test_same_survivors_as_deap_selnsga2(m: int, seed: int) -> None:
    """On random valid objective sets (330 plans, 30 survivors), `survive` keeps the same
    survivors as DEAP's selNSGA2, except where the cut falls among points of equal crowding."""
    rng = np.random.default_rng(seed)
    points = rng.random((330, m))  # continuous: no ties along an objective
    k = 30
    ours = set(survive(points, np.zeros(330, int), k).tolist())
    theirs = {ind[0] for ind in tools.selNSGA2(_make(points), k)}
    rank, crowd = rank_and_crowding(points, np.zeros(330, int))
    differ = ours ^ theirs
    if differ:
        keys = {(int(rank[i]), float(crowd[i])) for i in differ}
        assert len(keys) == 1, f"survivors differ beyond ties: {sorted(differ)} {keys}"
    first = tools.sortNondominated(_make(points), len(points), first_front_only=True)[0]
    assert {ind[0] for ind in first} == set(np.flatnonzero(rank == 0).tolist())


def test_crowding_matches_deap_order() -> None:
    """Within the first front our crowding orders points as DEAP's (DEAP divides by M)."""
    rng = np.random.default_rng(7)
    points = rng.random((40, 3))
    population = _make(points)
    front = tools.sortNondominated(population, len(population), first_front_only=True)[0]
    tools.emo.assignCrowdingDist(front)
    index = [ind[0] for ind in front]
    theirs = np.array([ind.fitness.crowding_dist for ind in front])
    ours = crowding_distance(points[index])
    finite = np.isfinite(theirs)
    assert (np.isinf(ours) == ~finite).all()
    np.testing.assert_allclose(ours[finite] / 3, theirs[finite])


def test_tournament_prefers_rank_then_crowding() -> None:
    """Binary tournament: the lower rank wins; at equal rank the larger crowding; each row
    returned is one of its drawn candidates, so the best row wins every tournament it is in."""
    rank = np.array([0, 0, 1, 2])
    crowding = np.array([1.0, np.inf, 5.0, 0.0])
    rng = np.random.default_rng(0)
    winners = tournament(rank, crowding, 10_000, rng, size=2)
    counts = np.bincount(winners, minlength=4) / 10_000
    # P(win) for a size-2 tournament with replacement: best 1-(3/4)^2, ..., worst (1/4)^2.
    np.testing.assert_allclose(counts, [5 / 16, 7 / 16, 3 / 16, 1 / 16], atol=0.02)
    big = tournament(rank, crowding, 1000, np.random.default_rng(1), size=50)
    assert (big == 1).all()


def test_tournament_same_seed_same_winners() -> None:
    """Selection depends on the given generator only."""
    rank = np.arange(10)
    crowd = np.zeros(10)
    a = tournament(rank, crowd, 20, np.random.default_rng(3))
    b = tournament(rank, crowd, 20, np.random.default_rng(3))
    assert (a == b).all()


def test_real_operators_stay_in_bounds_and_vary() -> None:
    """SBX and polynomial mutation keep variables in [lower, upper] and change some of them."""
    rng = np.random.default_rng(0)
    lower, upper = np.zeros(5), np.ones(5)
    a, b = rng.random((200, 5)), rng.random((200, 5))
    child = polynomial_mutation(sbx_crossover(a, b, lower, upper, rng), lower, upper, rng)
    assert child.shape == (200, 5)
    assert (child >= 0).all() and (child <= 1).all()
    assert not np.allclose(child, a)
