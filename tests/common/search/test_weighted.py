"""The weighted random generator (paper Algorithm 1, docs/MODEL.md "The weighted random generator"):
its tables on hand-computed values, its draw kernel, and the frequencies of NUS, DUS and DGS
draws made through `random_population`, for each of the four strategies."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chisquare
from spaces import make_space, tiny_space

from common.mission.encoding import Genomes
from common.search.operators import mutate
from common.search.space import SearchSpace
from common.search.strategies import StrategyKind, StrategyMix, strategy_weights
from common.search.variation import random_population
from common.search.weighted import build_weight_tables, draw_weighted, weight_tables

KINDS = list(StrategyKind)
ALPHA = 1e-4  # generous: a failing chi-square here is a wrong distribution, not bad luck
N_DRAWS = 20_000


def _fits(observed: np.ndarray, probs: np.ndarray) -> None:
    """observed counts fit probs: none where the probability is 0, and a chi-square p-value
    above ALPHA with categories of expected count < 5 pooled into one."""
    observed = np.asarray(observed, float)
    probs = np.asarray(probs, float)
    assert observed[probs == 0].sum() == 0, (observed, probs)
    keep = probs > 0
    observed, expected = observed[keep], probs[keep] / probs[keep].sum() * observed[keep].sum()
    small = expected < 5
    if small.any():
        observed = np.append(observed[~small], observed[small].sum())
        expected = np.append(expected[~small], expected[small].sum())
    if observed.size > 1:
        assert chisquare(observed, expected).pvalue > ALPHA, (observed, expected)


# ---- tables, hand-computed on tiny_space (see its docstring) -------------------------------

DUS_TASK0 = {  # UAVs 0, 1 capable at distances 1, 2; UAV 2 incapable
    StrategyKind.CONSTANT: [0.5, 0.5, 0.0],
    StrategyKind.ARITHMETIC: [1.0, 0.0, 0.0],  # (2 - 1)/2, (2 - 2)/2
    StrategyKind.HARMONIC: [2 / 3, 1 / 3, 0.0],  # 1, 1/2
    StrategyKind.GEOMETRIC: [2 / 3, 1 / 3, 0.0],  # 2^0, 2^-1 (shifted by the minimum)
}
NUS_TASK1_CDF = {  # 3 capable UAVs: k = 1, 2, 3
    StrategyKind.CONSTANT: [1 / 3, 2 / 3, 1.0],
    StrategyKind.ARITHMETIC: [2 / 3, 1.0, 1.0],  # (3 - k)/3 = 2/3, 1/3, 0
    StrategyKind.HARMONIC: [6 / 11, 9 / 11, 1.0],  # 1, 1/2, 1/3 over 11/6
    StrategyKind.GEOMETRIC: [4 / 7, 6 / 7, 1.0],  # 1/2, 1/4, 1/8 over 7/8
}
DGS_UAV1 = {  # both GCSs accept UAV 1, distances 2, 1
    StrategyKind.CONSTANT: [0.5, 0.5],
    StrategyKind.ARITHMETIC: [0.0, 1.0],  # (2 - 2)/2, (2 - 1)/2
    StrategyKind.HARMONIC: [1 / 3, 2 / 3],
    StrategyKind.GEOMETRIC: [1 / 3, 2 / 3],
}


@pytest.mark.parametrize("kind", KINDS)
def test_tables_on_tiny_space(kind: StrategyKind) -> None:
    """NUS, DUS and DGS tables equal Algorithm 2's costs worked by hand: DUS among capable UAVs
    only, uniform when no UAV can do the task; DGS among accepting GCSs, any GCS when none
    accepts; a single-UAV task always gets 1 UAV; sensors drawn among the valid ones."""
    tables = build_weight_tables(tiny_space(), StrategyMix(kind, kind, kind))
    np.testing.assert_allclose(tables.dus[0], DUS_TASK0[kind], atol=1e-12)
    np.testing.assert_allclose(tables.dus[2], [1 / 3] * 3, atol=1e-12)  # nobody capable
    np.testing.assert_allclose(tables.nus_cdf[1], NUS_TASK1_CDF[kind], atol=1e-12)
    np.testing.assert_allclose(tables.nus_cdf[0], [1.0, 1.0, 1.0])
    np.testing.assert_allclose(tables.dgs[0], [1.0, 0.0], atol=1e-12)  # only GCS 0 accepts UAV 0
    np.testing.assert_allclose(tables.dgs[1], DGS_UAV1[kind], atol=1e-12)
    np.testing.assert_allclose(tables.dgs[2], [0.5, 0.5], atol=1e-12)  # none accepts: any, at equal distance
    assert tables.n_sensor_choices.tolist() == [[1, 1, 2], [1, 2, 1], [2, 2, 2]]
    assert tables.sensor_choices[1, 2, 0] == 1  # UAV 2 does task 1 with SAR only
    assert tables.precedences_acyclic


def test_weight_tables_are_memoised_per_space_object() -> None:
    """The same space object and mix give the same tables object; an equal-looking new space
    object gets its own."""
    space, mix = tiny_space(), StrategyMix.paper_best()
    assert weight_tables(space, mix) is weight_tables(space, mix)
    assert weight_tables(tiny_space(), mix) is not weight_tables(space, mix)


def test_cyclic_precedences_are_detected() -> None:
    """precedences_acyclic is False exactly when the precedence graph has a cycle; the pairs on
    a cycle (here 0->1->2->0 and the self-loop 4->4) are left out of the repairable ones."""
    mix = StrategyMix.paper_best()
    pairs = np.array([[0, 1], [1, 2], [2, 0], [2, 3], [4, 4]])
    tables = build_weight_tables(make_space(5, 2, 1, 1, 0, precedences=pairs), mix)
    assert not tables.precedences_acyclic
    assert tables.repairable_precedences.tolist() == [[2, 3]]
    pairs = np.array([[0, 1], [1, 2], [0, 2]])
    tables = build_weight_tables(make_space(5, 2, 1, 1, 0, precedences=pairs), mix)
    assert tables.precedences_acyclic and tables.repairable_precedences.tolist() == pairs.tolist()


def test_draw_weighted_by_hand() -> None:
    """Algorithm 3 with one uniform u: the first candidate whose cumulative weight exceeds
    u * total; zero-weight and taken candidates skipped; zero total uniform over the free ones;
    -1 when none is free; rows of the tables picked by index."""
    weights = np.array([[9.0, 9.0, 9.0, 9.0], [0.0, 0.5, 0.5, 1.0]])
    every = np.ones((2, 4), bool)
    none = np.zeros(4, bool)
    assert draw_weighted(weights, every, 1, none, 0.0) == 1
    assert draw_weighted(weights, every, 1, none, 0.24) == 1
    assert draw_weighted(weights, every, 1, none, 0.26) == 2
    assert draw_weighted(weights, every, 1, none, 0.99) == 3
    assert draw_weighted(weights, every, 1, np.array([False, True, False, False]), 0.0) == 2
    assert draw_weighted(weights, np.array([[True] * 4, [True, True, False, False]]), 1, none, 0.9) == 1
    zeros = np.zeros((1, 4))
    assert [draw_weighted(zeros, every, 0, none, u) for u in (0.0, 0.3, 0.6, 0.99)] == [0, 1, 2, 3]
    assert draw_weighted(weights, every, 1, np.array([False, True, True, True]), 0.5) == 0  # only zero weight left
    assert draw_weighted(weights, every, 1, np.ones(4, bool), 0.5) == -1


# ---- frequencies through random_population -------------------------------------------------


def _chi_space() -> SearchSpace:
    space = make_space(8, 6, 3, 2, seed=11, multi_uav_share=0.5, precedences="acyclic")
    return space


@pytest.fixture(scope="module")
def chi_space() -> SearchSpace:
    space = _chi_space()
    n_capable = space.capable.sum(axis=1)
    n_accepting = space.gcs_accepts.sum(axis=1)
    # the test only means something if the space has every kind of draw
    assert (space.multi_uav & (n_capable >= 3)).any()
    assert (~space.multi_uav & (n_capable >= 2)).any()
    assert (n_accepting >= 2).any()
    return space


@pytest.mark.parametrize("kind", KINDS)
def test_nus_frequencies_fit_weights(chi_space: SearchSpace, kind: StrategyKind) -> None:
    """For each multi-UAV task with n capable UAVs, the number of UAVs drawn is k = 1..n with
    probability strategy_weights(1..n) (Algorithm 1 lines 4-8)."""
    population = random_population(chi_space, StrategyMix(nus=kind), N_DRAWS, np.random.default_rng(1))
    counts = population.assign.sum(axis=2)
    for t in np.flatnonzero(chi_space.multi_uav):
        n_able = int(chi_space.capable[t].sum())
        if n_able == 0:
            assert (counts[:, t] == 1).all()
            continue
        observed = np.bincount(counts[:, t], minlength=n_able + 1)
        assert observed[0] == 0 and observed.size == n_able + 1
        _fits(observed[1:], strategy_weights(np.arange(1, n_able + 1, dtype=float), kind))


@pytest.mark.parametrize("kind", KINDS)
def test_dus_frequencies_fit_weights(chi_space: SearchSpace, kind: StrategyKind) -> None:
    """For each single-UAV task, UAV u is drawn with probability strategy_weights of the
    distances among the capable UAVs, and never an incapable one (Algorithm 1 lines 10-14); a
    task nobody can do gets a uniform UAV."""
    population = random_population(chi_space, StrategyMix(dus=kind), N_DRAWS, np.random.default_rng(2))
    for t in np.flatnonzero(~chi_space.multi_uav):
        observed = population.assign[:, t, :].sum(axis=0)
        assert observed.sum() == N_DRAWS
        capable = chi_space.capable[t]
        probs = np.zeros(chi_space.n_uavs)
        if capable.any():
            probs[capable] = strategy_weights(chi_space.task_distance[t, capable], kind)
        else:
            probs[:] = 1.0
        _fits(observed, probs)


@pytest.mark.parametrize("kind", KINDS)
def test_dus_draws_without_replacement(kind: StrategyKind) -> None:
    """On tiny_space's multi-UAV task 1 (weights w of UAVs 0, 1, 2), the two UAVs of a pair are
    drawn one after the other without replacement: P({a, b}) = w_a w_b / (1 - w_a) + w_b w_a /
    (1 - w_b), i.e. the paper's loop adding weighted draws to a set until it has k members."""
    space = tiny_space()
    population = random_population(space, StrategyMix(nus=StrategyKind.CONSTANT, dus=kind), 3 * N_DRAWS, np.random.default_rng(3))
    rows = population.assign[:, 1, :]
    pairs = rows[rows.sum(axis=1) == 2]
    w = strategy_weights(space.task_distance[1], kind)
    names = [(0, 1), (0, 2), (1, 2)]
    observed = np.array([(pairs[:, a] & pairs[:, b]).sum() for a, b in names])
    probs = np.array(
        [
            (w[a] * w[b] / (1 - w[a]) if w[a] < 1 else 0.0) + (w[b] * w[a] / (1 - w[b]) if w[b] < 1 else 0.0)
            for a, b in names
        ]
    )
    if kind is StrategyKind.ARITHMETIC:
        # UAV 2 (the farthest) has weight 0: only drawn when nothing else is left, so {0, 1}
        probs = np.array([1.0, 0.0, 0.0])
    _fits(observed, probs)


@pytest.mark.parametrize("kind", KINDS)
def test_dgs_frequencies_fit_weights(chi_space: SearchSpace, kind: StrategyKind) -> None:
    """For each UAV, GCS g is drawn with probability strategy_weights of the distances among the
    GCSs accepting its type, never a refusing one; any GCS when none accepts (lines 20-23)."""
    population = random_population(chi_space, StrategyMix(dgs=kind), N_DRAWS, np.random.default_rng(4))
    for u in range(chi_space.n_uavs):
        observed = np.bincount(population.gcs[:, u], minlength=chi_space.n_gcs)
        accepts = chi_space.gcs_accepts[u]
        if not accepts.any():
            accepts = np.ones(chi_space.n_gcs, bool)
        probs = np.zeros(chi_space.n_gcs)
        probs[accepts] = strategy_weights(chi_space.gcs_distance[u, accepts], kind)
        _fits(observed, probs)


def test_uniform_genes_are_uniform(chi_space: SearchSpace) -> None:
    """Path profiles, return profiles and sensors are uniform among valid values (Algorithm 1
    lines 18, 19, 24); each task is equally likely at each place of the order, precedences
    aside (checked on a space without precedences)."""
    population = random_population(chi_space, StrategyMix.paper_best(), N_DRAWS, np.random.default_rng(5))
    _fits(np.bincount(population.path_profile[population.assign], minlength=2), np.array([0.5, 0.5]))
    _fits(np.bincount(population.return_profile.ravel(), minlength=2), np.array([0.5, 0.5]))
    for t in range(chi_space.n_tasks):
        for u in range(chi_space.n_uavs):
            valid = chi_space.sensor_ok[t, u]
            if valid.sum() < 2:
                continue
            drawn = population.sensor[population.assign[:, t, u], t, u]
            _fits(np.bincount(drawn, minlength=chi_space.n_sensor_types), valid / valid.sum())
    free = make_space(5, 3, 2, 2, seed=0, precedences="none")
    orders = random_population(free, StrategyMix.paper_best(), N_DRAWS, np.random.default_rng(6)).order
    _fits(np.bincount(orders[:, 0], minlength=5), np.full(5, 0.2))


@pytest.mark.parametrize("kind", KINDS)
def test_mutation_redraws_with_the_weighted_generator(chi_space: SearchSpace, kind: StrategyKind) -> None:
    """The same generator serves mutation (docs/MODEL.md): at rate 1 every task's UAV set is redrawn
    by NUS + DUS, every GCS by DGS, and profiles uniformly, so starting from a population with
    every UAV on every task, GCS 0 everywhere and profiles all 0, the mutated arrays have the
    initial population's distributions."""
    mix = StrategyMix(kind, kind, kind)
    start = random_population(chi_space, mix, N_DRAWS, np.random.default_rng(7))
    arrays = start.as_arrays()
    arrays["assign"][:] = True
    arrays["path_profile"][:] = 0
    arrays["sensor"][:] = 0
    arrays["gcs"][:] = 0
    arrays["return_profile"][:] = 0
    mutated = mutate(chi_space, mix, Genomes.from_arrays(arrays), 1.0, np.random.default_rng(8))
    counts = mutated.assign.sum(axis=2)
    for t in range(chi_space.n_tasks):
        capable = chi_space.capable[t]
        n_able = int(capable.sum())
        if chi_space.multi_uav[t] and n_able > 1:
            observed = np.bincount(counts[:, t], minlength=n_able + 1)
            _fits(observed[1:], strategy_weights(np.arange(1, n_able + 1, dtype=float), kind))
        elif not chi_space.multi_uav[t] and n_able > 1:
            probs = np.zeros(chi_space.n_uavs)
            probs[capable] = strategy_weights(chi_space.task_distance[t, capable], kind)
            _fits(mutated.assign[:, t, :].sum(axis=0), probs)
    for u in range(chi_space.n_uavs):
        accepts = chi_space.gcs_accepts[u] if chi_space.gcs_accepts[u].any() else np.ones(chi_space.n_gcs, bool)
        probs = np.zeros(chi_space.n_gcs)
        probs[accepts] = strategy_weights(chi_space.gcs_distance[u, accepts], kind)
        _fits(np.bincount(mutated.gcs[:, u], minlength=chi_space.n_gcs), probs)
    _fits(np.bincount(mutated.path_profile[mutated.assign], minlength=2), np.array([0.5, 0.5]))
    _fits(np.bincount(mutated.return_profile.ravel(), minlength=2), np.array([0.5, 0.5]))
