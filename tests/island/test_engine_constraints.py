"""The engine's ranking of invalid plans (`constraints` count or cv) and its restart, on small
real missions: one that has valid plans (tests/data/tiny.json) and one that has none."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from builders import build, mission_dict, station, task, uav

from common.mission.encoding import PlanBatch
from common.search.pareto import plan_keys
from common.search.strategies import StrategyMix
from common.search.survival import ConstraintRule
from island.engine import Engine, EngineSettings

TINY = Path(__file__).resolve().parents[1] / "data" / "tiny.json"
SMALL = {"population_size": 12, "offspring_size": 40, "stall_generations": 4, "max_generations": 60}


@pytest.fixture(scope="module")
def tiny():  # type: ignore[no-untyped-def]
    from common.files.mission_file import load_mission
    from common.fitness.evaluator import Fitness

    return Fitness.of(load_mission(TINY))


@pytest.fixture(scope="module")
def impossible():  # type: ignore[no-untyped-def]
    """Two UAVs, three tasks; t1's window closes before any UAV can get there: no valid plan,
    and plans differ in how late they are and in what else they break."""
    from common.fitness.evaluator import Fitness

    mission = build(mission_dict(
        uavs=[uav("u1", (-3.0, 39.5), fuel_kg=200.0), uav("u2", (-3.0, 41.5), fuel_kg=200.0)],
        ground_stations=[station(at=(-3.0, 40.5), max_uavs=1)],
        tasks=[task("t1", (-3.0, 40.5), window_s=[0, 300]), task("t2", (-3.2, 40.6)), task("t3", (-2.8, 40.4))],
    ))
    return Fitness.of(mission)


def _run(fitness, settings: EngineSettings, seed: int, generations: int) -> Engine:  # type: ignore[no-untyped-def]
    engine = Engine(fitness, StrategyMix.paper_best(), settings, seed)
    for _ in range(generations):
        engine.step()
    return engine


def _distinct(batch: PlanBatch) -> bool:
    keys = [bytes(k) for k in plan_keys(batch.genomes)]
    return len(set(keys)) == len(keys)


@pytest.mark.parametrize("rule", list(ConstraintRule))
def test_survivors_are_distinct_even_when_copies_immigrate(impossible, rule) -> None:  # type: ignore[no-untyped-def]
    """Copies of the population sent back as immigrants never give two survivors the same genes."""
    engine = _run(impossible, EngineSettings(**SMALL, constraints=rule), seed=1, generations=2)
    for _ in range(3):
        population = engine.population()
        engine.immigrate(population.genomes)
        engine.immigrate(population.genomes)
        engine.step()
        assert _distinct(engine.population())
        assert len(engine.population()) == SMALL["population_size"]


def test_cv_ranks_invalid_plans_by_total_violation(impossible) -> None:  # type: ignore[no-untyped-def]
    """Under cv the population of a mission without valid plans is ordered by cv (best first),
    the front is the plans of the least cv, and plans carry the fitness's cv; under count the
    order is by violation count."""
    cv_engine = _run(impossible, EngineSettings(**SMALL, constraints="cv"), seed=2, generations=5)
    population = cv_engine.population()
    assert (np.diff(population.cv) >= 0).all() and (population.cv > 0).all()
    assert np.array_equal(population.cv, impossible.evaluate(population.genomes).cv)
    assert (cv_engine.front().cv == population.cv.min()).all()
    count_engine = _run(impossible, EngineSettings(**SMALL), seed=2, generations=5)
    assert (np.diff(count_engine.population().violations) >= 0).all()


def test_cv_finds_no_worse_best_than_count(impossible) -> None:  # type: ignore[no-untyped-def]
    """Ranking by cv drives the population's least cv at least as low as ranking by count does,
    on the same seeds (a plateau of equal counts is no plateau for cv)."""
    best = {}
    for rule in ConstraintRule:
        best[rule] = min(float(_run(impossible, EngineSettings(**SMALL, constraints=rule), seed=s,
                                    generations=15).population().cv.min()) for s in (1, 2))
    assert best[ConstraintRule.CV] <= best[ConstraintRule.COUNT]


def test_restart_keeps_the_best_and_redraws_the_rest(impossible) -> None:  # type: ignore[no-untyped-def]
    """With restart_after=1 a run without valid plans restarts whenever its best stalls: the
    report counts restarts, the best cv never gets worse (the elites are kept) and survivors
    stay distinct; restart_after=0 never restarts."""
    settings = EngineSettings(**SMALL, constraints="cv", restart_after=1)
    engine = Engine(impossible, StrategyMix.paper_best(), settings, seed=3)
    best = np.inf
    for _ in range(20):
        report = engine.step()
        current = float(engine.population().cv.min())
        assert current <= best
        best = current
        assert _distinct(engine.population())
    assert report.restarts >= 1
    plain = _run(impossible, EngineSettings(**SMALL, constraints="cv"), seed=3, generations=20)
    assert plain.report().restarts == 0


def test_snapshot_carries_the_restart_state(impossible) -> None:  # type: ignore[no-untyped-def]
    """An engine restored mid-run with restarts on continues bit-identically (same reports and
    populations, cv included); a snapshot without the restart entry restores as none yet."""
    settings = EngineSettings(**SMALL, constraints="cv", restart_after=2)
    engine = _run(impossible, settings, seed=4, generations=6)
    copy = Engine.restore(impossible, engine.snapshot())
    for _ in range(8):
        assert engine.step() == copy.step()
        a, b = engine.population(), copy.population()
        assert np.array_equal(a.cv, b.cv) and np.array_equal(a.genomes.assign, b.genomes.assign)
    old = engine.snapshot()
    del old["restart"]
    assert Engine.restore(impossible, old).report().restarts == 0


def test_default_settings_rank_as_the_paper(tiny) -> None:  # type: ignore[no-untyped-def]
    """count and no restarts are the defaults, and a run that finds valid plans never restarts."""
    assert EngineSettings().constraints is ConstraintRule.COUNT and EngineSettings().restart_after == 0
    engine = _run(tiny, EngineSettings(**SMALL, restart_after=1), seed=5, generations=10)
    assert engine.report().first_valid_generation is not None and engine.report().restarts == 0


def test_bad_settings_are_refused() -> None:
    """An unknown rule or a negative restart_after is named."""
    with pytest.raises(ValueError, match="constraints must be count or cv"):
        EngineSettings(constraints="fewest")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"restart_after must be an integer in \[0, 1000000\]"):
        EngineSettings(restart_after=-1)
