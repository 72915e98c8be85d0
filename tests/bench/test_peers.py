"""The peer survivals of bench/peers.py (pymoo's NSGA-III and AGE-MOEA2 under our engine): equal
budgets, feasibility first, distinct survivors, repeatable runs, scores on shared bounds."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench.peers import (
    ALGORITHMS,
    PeerRun,
    budget_settings,
    make_survival,
    mann_whitney_p,
    reference_directions,
    run_one,
    score_runs,
    summarise,
    _median_iqr,
)
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from common.reports.time_to_target import TARGETS, ArchiveHistory, target_key

TESTS = Path(__file__).resolve().parents[1]
TINY = TESTS / "data" / "tiny.json"
DATASET_1 = TESTS.parent / "missions" / "dataset-01.json"
PEERS = [a for a in ALGORITHMS if a != "wrnsga2"]
BUDGET = 400  # 12 + 40: generation 0 and 9 more


@pytest.fixture(scope="module")
def tiny() -> Fitness:
    return Fitness.of(load_mission(TINY))


@pytest.fixture(scope="module")
def dataset_1_runs() -> list[PeerRun]:
    """Two seeds of every algorithm on dataset 1 at the tiny budget, scored together."""
    fitness = Fitness.of(load_mission(DATASET_1))
    settings = budget_settings(BUDGET, 12, 40)
    runs = [run_one(fitness, "1", a, seed, settings) for seed in (1, 2) for a in ALGORITHMS]
    score_runs(runs)
    return runs


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_every_algorithm_spends_exactly_the_budget(tiny: Fitness, algorithm: str) -> None:
    """400 evaluations with 40 offspring: generation 0 and 9 more, never stopped early, and the
    archive log's last count is the budget."""
    run = run_one(tiny, "tiny", algorithm, 1, budget_settings(BUDGET, 12, 40))
    assert (run.evaluations, run.generations) == (BUDGET, 9)
    assert max(run.archive_log["evaluations"].values()) <= BUDGET  # type: ignore[union-attr]


def test_a_budget_that_is_not_whole_generations_is_refused() -> None:
    """A budget must be a whole number of generations of offspring, else some algorithm would
    spend less than the others."""
    with pytest.raises(ValueError, match="multiple of the offspring size 40"):
        budget_settings(410, 12, 40)


def _pool(n_valid: int, n: int = 60, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """(n, 7) objectives on very different scales (cost in thousands, UAVs 1-10) and violation
    counts: n_valid valid rows, the others 1-5 violations, NaN risk for invalid rows."""
    rng = np.random.default_rng(seed)
    objectives = rng.random((n, 7)) * np.array([5000.0, 3600.0, 40.0, 10.0, 80.0, 9000.0, 300.0])
    objectives[:, 3] = rng.integers(1, 11, n)
    violations = np.zeros(n, dtype=np.int32)
    invalid = rng.permutation(n)[: n - n_valid]
    violations[invalid] = rng.integers(1, 6, invalid.size)
    objectives[violations > 0, 2] = np.nan
    return objectives, violations


@pytest.mark.parametrize("algorithm", PEERS)
def test_a_peer_survival_keeps_distinct_plans_valid_ones_first(algorithm: str) -> None:
    """8 valid plans among 60, 20 survivors: 20 distinct rows, all 8 valid ones, then the
    least-violating invalid ones; their tournament rank puts every valid plan before every
    invalid one. With 50 valid plans, no invalid plan survives."""
    survival = make_survival(algorithm, 1, 20, "das-dennis")
    objectives, violations = _pool(8)
    survivors = survival(objectives, violations, 20)
    kept = survivors.indices
    assert kept.shape == (20,) and np.unique(kept).size == 20
    assert set(np.flatnonzero(violations == 0)) <= set(kept.tolist())
    dropped = np.setdiff1d(np.arange(60), kept)
    assert violations[kept].max() <= violations[dropped].min()
    valid = violations[kept] == 0
    assert survivors.rank[valid].max() < survivors.rank[~valid].min()
    objectives, violations = _pool(50)
    survivors = survival(objectives, violations, 20)
    assert np.unique(survivors.indices).size == 20 and (violations[survivors.indices] == 0).all()


@pytest.mark.parametrize("algorithm", PEERS)
def test_a_peer_run_repeats_with_the_same_seed(tiny: Fitness, algorithm: str) -> None:
    """Same seed, same archive and same archive log but for its wall-clock seconds (NSGA-III's
    niching draws from the survival's own seeded generator, nothing from global state)."""
    settings = budget_settings(BUDGET, 12, 40)
    first, second = (run_one(tiny, "tiny", algorithm, 7, settings) for _ in range(2))
    assert np.array_equal(first.front, second.front)
    untimed = [{k: v for k, v in run.archive_log.items() if k != "seconds"} for run in (first, second)]
    assert untimed[0] == untimed[1] and "seconds" in first.archive_log


def test_only_the_survival_differs(dataset_1_runs: list[PeerRun]) -> None:
    """Same seed: every algorithm evaluates the same generation 0 (the initial population comes
    before any survival) and so starts from the same archive; afterwards the survivals lead
    somewhere different."""
    seed_1 = [r for r in dataset_1_runs if r.seed == 1]
    at_0 = [ArchiveHistory.of(r.archive_log).archive_at(0) for r in seed_1]
    assert len(at_0[0]) > 0
    assert all(np.array_equal(a, at_0[0]) for a in at_0[1:])
    finals = [r.archive_log["objectives"] for r in seed_1]
    assert finals[0] != finals[1] or finals[0] != finals[2]


def test_scores_lie_in_the_unit_box_and_the_best_run_reaches_every_target(dataset_1_runs: list[PeerRun]) -> None:
    """Hypervolumes on the shared bounds lie in [0, 1]; the reference is the best final
    archive, so the run that holds it reaches 99 % (at the latest at its last generation) and
    a run reaches 90 % no later than 95 %, no later than 99 %."""
    assert all(0.0 <= r.hypervolume <= 1.0 for r in dataset_1_runs)
    best = max(dataset_1_runs, key=lambda r: r.hypervolume)
    assert best.time_to_target[target_key(0.99, "generation")] is not None
    for run in dataset_1_runs:
        reached = [run.time_to_target[target_key(t, "generation")] for t in TARGETS]
        known = [g for g in reached if g is not None]
        assert known == sorted(known) and reached[: len(known)] == known
        assert all(0 <= g <= run.generations for g in known)


def test_the_union_reference_is_never_reached_sooner(dataset_1_runs: list[PeerRun]) -> None:
    """The union of every final archive dominates at least what the best one does, so against
    it every run reaches each target no sooner than against the best run's."""
    best_run = {id(r): dict(r.time_to_target) for r in dataset_1_runs}
    union = score_runs(dataset_1_runs, reference_kind="union")
    assert union.reference_hv is not None
    for run in dataset_1_runs:
        for target in TARGETS:
            key = target_key(target, "generation")
            against_union, against_best = run.time_to_target[key], best_run[id(run)][key]
            assert against_union is None or (against_best is not None and against_union >= against_best)
    score_runs(dataset_1_runs)  # back to the fixture's scores


def test_the_summary_compares_each_peer_with_wrnsga2(dataset_1_runs: list[PeerRun]) -> None:
    """One row per algorithm with 2 runs; peers carry a p-value in [0, 1] and a verdict, the
    baseline none; rows and run figures are strict JSON (--json)."""
    rows = summarise(dataset_1_runs, ALGORITHMS)
    json.dumps({"summaries": rows, "runs": [r.figures() for r in dataset_1_runs]}, allow_nan=False)
    assert [r["algorithm"] for r in rows] == list(ALGORITHMS) and all(r["runs"] == 2 for r in rows)
    assert "hv_p_vs_wrnsga2" not in rows[0]
    for row in rows[1:]:
        assert 0.0 <= float(row["hv_p_vs_wrnsga2"]) <= 1.0  # type: ignore[arg-type]
        assert row["hv_verdict"] in ("better", "worse", "no difference")


def test_median_and_iqr_with_unreached_targets() -> None:
    """Worked by hand: 1..5 -> median 3, IQR 4 - 2 = 2; with one target never reached (inf) of
    three, the median is the middle reached value and the IQR unbounded."""
    assert _median_iqr([1, 2, 3, 4, 5]) == (3.0, 2.0)
    assert _median_iqr([100.0, 200.0, float("inf")]) == (200.0, float("inf"))


def test_a_target_never_reached_ranks_after_every_reached_one() -> None:
    """Mann-Whitney on times to target: a run that never reached counts as later than any that
    did, so inf behaves as a value above all the others; identical samples give p = 1."""
    inf = float("inf")
    assert mann_whitney_p([1, 2, 3], [inf, inf, inf]) == mann_whitney_p([1, 2, 3], [99, 99, 99])
    assert mann_whitney_p([1, 2, 3], [inf, inf, inf]) < mann_whitney_p([1, 2, 3], [2, 3, inf])  # type: ignore[operator]
    assert mann_whitney_p([inf, inf], [inf, inf]) == 1.0
    assert mann_whitney_p([1.0], [2.0, 3.0]) is None


def test_reference_directions_fit_the_population() -> None:
    """7 objectives, population 30: Riesz energy gives 30 directions; the largest Das-Dennis
    lattice not above 30 has 2 partitions, C(8, 2) = 28 directions; all on the unit simplex."""
    for kind, count in (("energy", 30), ("das-dennis", 28)):
        directions = reference_directions(kind, 7, 30)  # type: ignore[arg-type]
        assert directions.shape == (count, 7)
        assert np.allclose(directions.sum(axis=1), 1.0) and (directions >= -1e-12).all()
