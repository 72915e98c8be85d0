"""Crossover, mutation, repair and variation (paper section 3.3): contract tests over every
producer of individuals (the registry `common.search.variation.OPERATORS` plus the initial population
and repair of arbitrary arrays), hand-worked PMX, two-point and insert examples, and seeds."""
from __future__ import annotations

from collections.abc import Callable
from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import binomtest
from spaces import make_space, tiny_space

from common.mission.encoding import Genomes
from common.search.operators import crossover, draw_cuts, insert_mutation, mutate, pmx, two_point
from common.search.space import SearchSpace
from common.search.strategies import StrategyKind, StrategyMix
from common.search.variation import OPERATORS, random_population, repair, vary

KINDS = list(StrategyKind)
FIELDS = ("assign", "path_profile", "sensor", "order", "gcs", "return_profile")
N_PARENTS = 12


def _garbage(space: SearchSpace, n: int, rng: np.random.Generator) -> Genomes:
    """Arrays of the right shapes and dtypes with anything in them: tasks with no or too many
    UAVs, wrong sensors, orders with repeats, GCS indices out of range, profiles above 1."""
    t, u = space.n_tasks, space.n_uavs
    return Genomes.from_arrays(
        {
            "assign": rng.random((n, t, u)) < 0.3,
            "path_profile": rng.integers(0, 4, (n, t, u)),
            "sensor": rng.integers(-2, space.n_sensor_types + 2, (n, t, u)),
            "order": rng.integers(-1, t + 1, (n, t)),
            "gcs": rng.integers(-1, space.n_gcs + 2, (n, u)),
            "return_profile": rng.integers(0, 3, (n, u)),
        }
    )


Producer = Callable[[SearchSpace, StrategyMix, Genomes, Genomes, np.random.Generator], Genomes]


def _registry_producer(name: str) -> Producer:
    return lambda space, mix, a, b, rng: OPERATORS[name](space, mix, a, b, 0.3, rng)


PRODUCERS: dict[str, Producer] = {
    "random_population": lambda space, mix, a, b, rng: random_population(space, mix, len(a), rng),
    "repair(garbage)": lambda space, mix, a, b, rng: repair(space, mix, _garbage(space, len(a), rng), rng),
    **{name: _registry_producer(name) for name in OPERATORS},
}


def _satisfiable_pairs(space: SearchSpace) -> list[tuple[int, int]]:
    """Precedence pairs (a, b) such that b does not reach a (depth-first search)."""
    successors: dict[int, list[int]] = {}
    for a, b in space.precedences.tolist():
        successors.setdefault(a, []).append(b)

    def reaches(start: int, goal: int) -> bool:
        stack, seen = [start], set()
        while stack:
            node = stack.pop()
            for nxt in successors.get(node, []):
                if nxt == goal:
                    return True
                if nxt not in seen:
                    seen.add(nxt)
                    stack.append(nxt)
        return False

    return [(a, b) for a, b in space.precedences.tolist() if not reaches(b, a)]


def assert_valid(space: SearchSpace, genomes: Genomes) -> None:
    """The invariants every produced individual satisfies (see test_produced_individuals_are_valid)."""
    n = len(genomes)
    assert genomes.shape_problems(space.n_tasks, space.n_uavs, space.n_gcs, space.n_sensor_types) == []
    counts = genomes.assign.sum(axis=2)
    assert (counts >= 1).all()
    assert (counts[:, ~space.multi_uav] == 1).all()
    has_capable = space.capable.any(axis=1)
    # sensor constraint wherever the task can be done at all
    incapable_used = genomes.assign & ~space.capable[None] & has_capable[None, :, None]
    assert not incapable_used.any()
    i, t, u = np.nonzero(genomes.assign & space.capable[None])
    assert space.sensor_ok[t, u, genomes.sensor[i, t, u]].all()
    # GCS-type constraint wherever some GCS accepts the UAV
    accepted = space.gcs_accepts[np.arange(space.n_uavs)[None, :], genomes.gcs]
    assert accepted[:, space.gcs_accepts.any(axis=1)].all()
    # canonical: unassigned genes at their defaults
    canonical = genomes.canonical()
    for field in FIELDS:
        np.testing.assert_array_equal(getattr(canonical, field), getattr(genomes, field))
    assert (genomes.return_profile <= 1).all() and (genomes.path_profile <= 1).all()
    # precedences: every pair not on a cycle (b does not lead back to a), all when acyclic
    position = np.argsort(genomes.order, axis=1)
    for a, b in _satisfiable_pairs(space):
        assert (position[:, a] < position[:, b]).all(), (genomes.order, space.precedences)
    assert len(genomes) == n


spaces = st.builds(
    make_space,
    n_tasks=st.integers(1, 8),
    n_uavs=st.integers(1, 5),
    n_gcs=st.integers(1, 3),
    n_sensor_types=st.integers(1, 3),
    seed=st.integers(0, 2**31),
    multi_uav_share=st.sampled_from([0.0, 0.3, 1.0]),
    precedences=st.sampled_from(["none", "acyclic", "cyclic"]),
)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("producer", list(PRODUCERS))
@settings(max_examples=30, deadline=None)
@given(space=spaces, seed=st.integers(0, 2**31))
def test_produced_individuals_are_valid(producer: str, kind: StrategyKind, space: SearchSpace, seed: int) -> None:
    """Every generated, crossed, mutated or repaired individual: right shapes and ranges, order a
    permutation, every task >= 1 UAV and a single-UAV task exactly 1, only capable UAVs on a task
    some UAV can do, with a valid sensor, a GCS accepting the UAV where one exists, unassigned
    genes canonical, and every precedence satisfied that is not on a cycle of precedences (so
    all of them when they are acyclic)."""
    rng = np.random.default_rng(seed)
    mix = StrategyMix(kind, kind, kind)
    parents = random_population(space, mix, 2 * N_PARENTS, rng)
    children = PRODUCERS[producer](space, mix, parents.take(slice(0, N_PARENTS)), parents.take(slice(N_PARENTS, None)), rng)
    assert len(children) == N_PARENTS
    assert_valid(space, children)


@pytest.mark.parametrize("producer", list(PRODUCERS))
def test_same_seed_same_arrays(producer: str) -> None:
    """Equal Generator seeds give identical arrays; a different seed gives different ones."""
    space = make_space(10, 6, 3, 3, seed=5)
    mix = StrategyMix.paper_best()

    def run(seed: int) -> Genomes:
        rng = np.random.default_rng(seed)
        parents = random_population(space, mix, 40, rng)
        return PRODUCERS[producer](space, mix, parents.take(slice(0, 20)), parents.take(slice(20, None)), rng)

    first, again, other = run(9), run(9), run(10)
    for field in FIELDS:
        np.testing.assert_array_equal(getattr(first, field), getattr(again, field))
    assert any(not np.array_equal(getattr(first, f), getattr(other, f)) for f in FIELDS)


@settings(max_examples=30, deadline=None)
@given(space=spaces, seed=st.integers(0, 2**31))
def test_repair_keeps_valid_genomes(space: SearchSpace, seed: int) -> None:
    """Repair changes nothing of a repaired genome (every gene already valid is kept)."""
    rng = np.random.default_rng(seed)
    mix = StrategyMix.paper_best()
    once = repair(space, mix, _garbage(space, 10, rng), rng)
    twice = repair(space, mix, once, rng)
    for field in FIELDS:
        np.testing.assert_array_equal(getattr(twice, field), getattr(once, field))


# ---- PMX ---------------------------------------------------------------------------------


def test_pmx_textbook_example() -> None:
    """Eiben & Smith's PMX example: P1 = 1 2 3 4 5 6 7 8 9, P2 = 9 3 7 8 2 6 5 1 4, segment
    positions 4-7 (1-based) from P1 gives 9 3 2 4 5 6 7 1 8 (values 0-based here)."""
    p1 = np.array([[1, 2, 3, 4, 5, 6, 7, 8, 9]], np.int16) - 1
    p2 = np.array([[9, 3, 7, 8, 2, 6, 5, 1, 4]], np.int16) - 1
    child = pmx(p1, p2, np.array([[3, 7]]))
    np.testing.assert_array_equal(child[0] + 1, [9, 3, 2, 4, 5, 6, 7, 1, 8])


def _pmx_reference(a: list[int], b: list[int], c1: int, c2: int) -> list[int]:
    """PMX as textbooks state it: copy a's segment, place each of b's segment values that is
    missing by following the mapping, fill the rest from b."""
    child: list[int | None] = [None] * len(a)
    child[c1:c2] = a[c1:c2]
    for j in range(c1, c2):
        value = b[j]
        if value in child:
            continue
        k = j
        while c1 <= k < c2:
            k = b.index(a[k])
        child[k] = value
    return [b[j] if v is None else v for j, v in enumerate(child)]


@settings(max_examples=100, deadline=None)
@given(data=st.data(), n=st.integers(1, 12))
def test_pmx_matches_textbook_and_keeps_permutations(data: st.DataObject, n: int) -> None:
    """On random permutations and cut points, PMX gives a permutation, with a's segment, equal to
    the textbook construction."""
    a = data.draw(st.permutations(range(n)))
    b = data.draw(st.permutations(range(n)))
    c1, c2 = sorted(data.draw(st.tuples(st.integers(0, n), st.integers(0, n))))
    child = pmx(np.array([a], np.int16), np.array([b], np.int16), np.array([[c1, c2]]))[0]
    assert sorted(child.tolist()) == list(range(n))
    assert child[c1:c2].tolist() == a[c1:c2]
    assert child.tolist() == _pmx_reference(a, b, c1, c2)


# ---- two-point crossover -----------------------------------------------------------------


def test_two_point_by_hand() -> None:
    """child takes a inside [c1, c2) and b elsewhere, along axis 1, trailing axes carried along."""
    a = np.arange(10).reshape(2, 5)
    b = -np.arange(10).reshape(2, 5)
    child = two_point(a, b, np.array([[1, 3], [0, 0]]))
    np.testing.assert_array_equal(child, [[0, 1, 2, -3, -4], [-5, -6, -7, -8, -9]])
    a3, b3 = np.ones((1, 4, 2)), np.zeros((1, 4, 2))
    np.testing.assert_array_equal(two_point(a3, b3, np.array([[2, 4]]))[0], [[0, 0], [0, 0], [1, 1], [1, 1]])


def test_draw_cuts_sorted_within_range() -> None:
    """Cut points are sorted pairs in 0..length, reaching both ends."""
    cuts = draw_cuts(5000, 4, np.random.default_rng(0))
    assert (cuts[:, 0] <= cuts[:, 1]).all() and cuts.min() == 0 and cuts.max() == 4


def _one_block(only_a: np.ndarray, only_b: np.ndarray) -> bool:
    """Some segment [c1, c2) holds every gene only a has and no gene only b has."""
    inside = np.flatnonzero(only_a)
    return inside.size == 0 or not only_b[inside[0] : inside[-1] + 1].any()


@pytest.mark.parametrize("kind", KINDS)
def test_crossover_children_take_every_gene_from_a_parent(kind: StrategyKind) -> None:
    """Each child task row (UAVs, profiles and sensors together) is its parent a's or b's, the
    rows from a (where the parents differ) forming one block; likewise each UAV's (GCS, return
    profile); the order is a permutation whose PMX segment comes from a."""
    space = make_space(12, 6, 3, 3, seed=2, multi_uav_share=0.5)
    mix = StrategyMix(kind, kind, kind)
    rng = np.random.default_rng(8)
    pop = random_population(space, mix, 400, rng)
    a, b = pop.take(slice(0, 200)), pop.take(slice(200, None))
    child = crossover(a, b, rng)

    def rows(g: Genomes) -> np.ndarray:
        return np.concatenate([g.assign, g.path_profile, g.sensor], axis=2).astype(int)

    def uav_genes(g: Genomes) -> np.ndarray:
        return np.stack([g.gcs, g.return_profile], axis=2).astype(int)

    for whole_c, whole_a, whole_b in ((rows(child), rows(a), rows(b)), (uav_genes(child), uav_genes(a), uav_genes(b))):
        from_a = (whole_c == whole_a).all(axis=2)
        from_b = (whole_c == whole_b).all(axis=2)
        assert (from_a | from_b).all()
        for i in range(len(child)):
            assert _one_block(from_a[i] & ~from_b[i], from_b[i] & ~from_a[i])
    assert (np.sort(child.order, axis=1) == np.arange(space.n_tasks)).all()


# ---- mutation ----------------------------------------------------------------------------


def test_insert_mutation_by_hand() -> None:
    """With rate 0.5, task t moves when u[t] < 0.5, to position floor(u[t] / 0.5 * T), tasks taken
    in index order: [0 1 2 3] -> task 0 to position 3 -> [1 2 3 0] -> task 2 to position 0 -> [2 1 3 0]."""
    order = np.array([[0, 1, 2, 3]], np.int16)
    u = np.array([[0.49, 0.9, 0.01, 0.7]])
    np.testing.assert_array_equal(insert_mutation(order, u, 0.5), [[2, 1, 3, 0]])
    np.testing.assert_array_equal(insert_mutation(order, u, 0.0), order)


def test_mutation_rate_zero_changes_nothing() -> None:
    """mutate with rate 0 returns a copy equal to its input."""
    space = make_space(9, 5, 2, 3, seed=4)
    rng = np.random.default_rng(0)
    pop = random_population(space, StrategyMix.paper_best(), 50, rng)
    same = mutate(space, StrategyMix.paper_best(), pop, 0.0, rng)
    for field in FIELDS:
        np.testing.assert_array_equal(getattr(same, field), getattr(pop, field))
        assert getattr(same, field) is not getattr(pop, field)


@pytest.mark.parametrize("rate", [0.1, 0.6])
def test_mutation_rate_is_per_gene(rate: float) -> None:
    """mutation_rate is each gene's probability of a redraw: a return profile and the path
    profile of a pair assigned before and after (uniform over 2 values) change with probability
    rate / 2; a task's UAV set changes with probability rate x P(redraw differs). Here every UAV
    can do every multi-UAV task (n = 6) and the mix is constant, so old and new sets are both a
    uniform k-subset with k uniform on 1..6: P(equal) = (1/36) sum_k 1 / C(6, k)."""
    space = make_space(10, 6, 3, 1, seed=3, multi_uav_share=1.0, precedences="none")
    assert space.capable.all() and space.multi_uav.all()
    rng = np.random.default_rng(12)
    mix = StrategyMix.constant()
    pop = random_population(space, mix, 4000, rng)
    out = mutate(space, mix, pop, rate, rng)
    changed = int((out.return_profile != pop.return_profile).sum())
    assert binomtest(changed, pop.return_profile.size, rate / 2).pvalue > 1e-4
    kept = pop.assign & out.assign
    changed = int((out.path_profile != pop.path_profile)[kept].sum())
    assert binomtest(changed, int(kept.sum()), rate / 2).pvalue > 1e-4
    p_equal = sum(1 / comb(6, k) for k in range(1, 7)) / 36
    redrawn = int((out.assign != pop.assign).any(axis=2).sum())
    assert binomtest(redrawn, pop.assign.shape[0] * pop.assign.shape[1], rate * (1 - p_equal)).pvalue > 1e-4


def test_repair_precedence_swaps_by_hand() -> None:
    """Broken precedence pairs are swapped: tiny_space (2 before 0) turns [0 1 2] into [2 1 0];
    a chain a->b->c (0->1, 1->2) on [2 1 0] becomes [0 1 2] after the passes worked by hand
    ([2 0 1] -> [1 0 2] -> [0 1 2]); a cycle (0->1->2->0) terminates, leaving orders alone
    but for the pair 3->4 that is not on the cycle."""
    rng = np.random.default_rng(0)
    mix = StrategyMix.paper_best()
    tiny = tiny_space()
    g = random_population(tiny, mix, 1, rng)
    broken = Genomes.from_arrays({**g.as_arrays(), "order": np.array([[0, 1, 2]])})
    np.testing.assert_array_equal(repair(tiny, mix, broken, rng).order, [[2, 1, 0]])
    chain = make_space(3, 2, 1, 1, seed=0, precedences=np.array([[0, 1], [1, 2]]))
    g = random_population(chain, mix, 1, rng)
    reversed_order = Genomes.from_arrays({**g.as_arrays(), "order": np.array([[2, 1, 0]])})
    np.testing.assert_array_equal(repair(chain, mix, reversed_order, rng).order, [[0, 1, 2]])
    cycle = make_space(5, 2, 1, 1, seed=0, precedences=np.array([[0, 1], [1, 2], [2, 0], [4, 3]]))
    g = random_population(cycle, mix, 1, rng)
    broken = Genomes.from_arrays({**g.as_arrays(), "order": np.array([[2, 1, 0, 3, 4]])})
    np.testing.assert_array_equal(repair(cycle, mix, broken, rng).order, [[2, 1, 0, 4, 3]])


def test_repair_by_hand_on_tiny_space() -> None:
    """tiny_space: task 0 (single) with UAVs 1 and 2 keeps UAV 1 (UAV 2 cannot do it); UAV 1's
    SAR on task 0 becomes EOIR (its only valid sensor there); task 1 left empty gets one UAV;
    UAV 0 on GCS 1 (refused) moves to GCS 0; UAV 2 (no GCS accepts it) keeps GCS 1."""
    rng = np.random.default_rng(0)
    mix = StrategyMix.paper_best()
    arrays = Genomes.empty(1, 3, 3).as_arrays()
    arrays["assign"][0] = [[False, True, True], [False, False, False], [True, False, False]]
    arrays["sensor"][0] = [[-1, 1, 1], [-1, -1, -1], [1, -1, -1]]
    arrays["order"][0] = [2, 0, 1]
    arrays["gcs"][0] = [1, 0, 1]
    out = repair(tiny_space(), mix, Genomes.from_arrays(arrays), rng)
    assert out.assign[0, 0].tolist() == [False, True, False]
    assert out.sensor[0, 0].tolist() == [-1, 0, -1]
    assert out.assign[0, 1].sum() == 1
    assert out.assign[0, 2].tolist() == [True, False, False] and out.sensor[0, 2, 0] == 1  # nobody capable: kept
    assert out.gcs[0].tolist() == [0, 0, 1]


def test_bad_arguments_are_refused() -> None:
    """Unequal parent batches and rates outside [0, 1] raise ValueError."""
    space = tiny_space()
    mix = StrategyMix.paper_best()
    rng = np.random.default_rng(0)
    pop = random_population(space, mix, 4, rng)
    with pytest.raises(ValueError):
        vary(space, mix, pop, pop.take(slice(0, 3)), 0.1, rng)
    with pytest.raises(ValueError):
        vary(space, mix, pop, pop, 1.5, rng)
    with pytest.raises(ValueError):
        mutate(space, mix, pop, -0.1, rng)
    with pytest.raises(ValueError):
        random_population(space, mix, -1, rng)


def test_vary_keeps_dtypes_and_leaves_parents_alone() -> None:
    """vary returns new arrays in the canonical dtypes and does not write to its parents."""
    space = make_space(16, 10, 3, 4, seed=1)
    mix = StrategyMix.paper_best()
    rng = np.random.default_rng(0)
    pop = random_population(space, mix, 60, rng)
    before = pop.copy()
    for field in FIELDS:
        getattr(pop, field).setflags(write=False)
    children = vary(space, mix, pop.take(slice(0, 30)), pop.take(slice(30, None)), 0.1, rng)
    empty = Genomes.empty(0, 16, 10)
    for field in FIELDS:
        assert getattr(children, field).dtype == getattr(empty, field).dtype
        np.testing.assert_array_equal(getattr(pop, field), getattr(before, field))
