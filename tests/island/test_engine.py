"""Tests of the transport-free engine `island.engine` on the tiny mission and on fed fronts."""
from __future__ import annotations

from pathlib import Path

import msgpack
import numpy as np
import pytest

from common.mission.encoding import Genomes, PlanBatch
from common.search.pareto import non_dominated, plan_keys
from common.search.strategies import StrategyMix
from island.engine import Engine, EngineOrderError, EngineSettings

TINY = Path(__file__).resolve().parents[1] / "data" / "tiny.json"


@pytest.fixture(scope="module")
def fitness():  # type: ignore[no-untyped-def]
    from common.fitness.evaluator import Fitness
    from common.files.mission_file import load_mission

    return Fitness.of(load_mission(TINY))


SMALL = EngineSettings(population_size=12, offspring_size=40, stall_generations=4, max_generations=60)


def _keys(batch: PlanBatch) -> frozenset[bytes]:
    return frozenset(bytes(k) for k in plan_keys(batch.genomes))


def test_the_epsilon_archive_stops_a_real_run_the_full_one_does_not() -> None:
    """Dataset 3 (full fronts that keep growing): the paper's full archive runs to the limit of
    200 generations, the epsilon archive converges well before it; until then both runs are the
    same search (the archive never feeds back into selection), only the stopping differs; the
    epsilon archive holds far fewer plans, one per box."""
    from common.fitness.evaluator import Fitness
    from common.files.mission_file import load_mission

    fitness = Fitness.of(load_mission(Path(__file__).resolve().parents[2] / "missions" / "dataset-03.json"))
    settings = EngineSettings(population_size=12, offspring_size=40, stall_generations=3, max_generations=200)
    full = Engine(fitness, StrategyMix.paper_best(), EngineSettings(**{**settings.as_dict(), "archive": "full"}), seed=3)
    epsilon = Engine(fitness, StrategyMix.paper_best(), settings, seed=3)
    while not epsilon.finished:
        epsilon.step()
        full.step()
        assert _keys(epsilon.population()) == _keys(full.population())
    while not full.finished:
        full.step()
    assert not full.report().converged and full.report().generation == 200
    assert epsilon.report().converged and epsilon.report().generation < 150
    front = epsilon.front()
    spec = epsilon.archive_spec
    boxes = np.floor((front.objectives - np.asarray(spec.anchors)) / np.asarray(spec.epsilon)).astype(np.int64)
    assert len(np.unique(boxes, axis=0)) == len(front) < len(full.front())


def test_calls_out_of_order_raise(fitness) -> None:  # type: ignore[no-untyped-def]
    """front, emigrants and report before the first step raise EngineOrderError."""
    engine = Engine(fitness, StrategyMix.paper_best(), SMALL, seed=0)
    for call in (engine.front, engine.report, lambda: engine.emigrants(2)):
        with pytest.raises(EngineOrderError):
            call()


def test_reports_follow_the_full_archive_and_the_rule(fitness) -> None:  # type: ignore[no-untyped-def]
    """Full archive: each report's front_changed is 'archive keys differ from the previous
    generation's'; stalled_generations counts the trailing unchanged ones; the engine finishes
    exactly when that count reaches stall_generations (or at max_generations); the archive is
    non-dominated and no plan of any population dominates an archived plan; evaluations add up."""
    engine = Engine(fitness, StrategyMix.paper_best(), EngineSettings(**{**SMALL.as_dict(), "archive": "full"}), seed=3)
    previous: frozenset[bytes] = frozenset()
    stalled = 0
    seen_valid: list[np.ndarray] = []
    while not engine.finished:
        report = engine.step()
        front = engine.front()
        keys = _keys(front) if report.first_valid_generation is not None else frozenset()
        assert report.front_changed == (keys != previous)
        stalled = 0 if (report.front_changed or not keys) else stalled + 1
        assert report.stalled_generations == stalled
        assert report.converged == (keys != frozenset() and stalled >= SMALL.stall_generations)
        assert report.evaluations == SMALL.offspring_size * (report.generation + 1)
        previous = keys
        pop = engine.population()
        seen_valid.append(pop.objectives[pop.violations == 0])
        if keys:
            assert (front.violations == 0).all() and non_dominated(front.objectives).all()
            assert len(np.unique(front.objectives, axis=0)) == len(front)
    final = engine.report()
    assert final.converged or final.generation == SMALL.max_generations
    assert final.first_valid_generation is not None
    front = engine.front().objectives
    union = np.concatenate([front, *seen_valid])
    assert non_dominated(union)[: len(front)].all()


def test_same_seed_same_front(fitness) -> None:  # type: ignore[no-untyped-def]
    """Two engines with the same seed produce identical fronts, populations and reports."""
    runs = []
    for _ in range(2):
        engine = Engine(fitness, StrategyMix.paper_best(), SMALL, seed=11)
        reports = [engine.step() for _ in range(8)]
        runs.append((reports, engine.front(), engine.population()))
    (r1, f1, p1), (r2, f2, p2) = runs
    assert r1 == r2
    assert [bytes(k) for k in plan_keys(f1.genomes)] == [bytes(k) for k in plan_keys(f2.genomes)]
    np.testing.assert_array_equal(f1.objectives, f2.objectives)
    np.testing.assert_array_equal(p1.genomes.order, p2.genomes.order)


def test_thread_count_does_not_change_the_run(fitness) -> None:  # type: ignore[no-untyped-def]
    """The same seed on 1, 2 and 3 evaluation threads: the same reports, front and population
    (each generation's 40 children are scored in 1, 2 and 3 slices)."""
    runs = []
    for threads in (1, 2, 3):
        engine = Engine(fitness, StrategyMix.paper_best(), SMALL, seed=5, threads=threads)
        reports = [engine.step() for _ in range(8)]
        front, population = engine.front(), engine.population()
        runs.append((reports, front.objectives.tobytes(), [bytes(k) for k in plan_keys(front.genomes)],
                     [bytes(k) for k in plan_keys(population.genomes)]))
    assert runs[0] == runs[1] == runs[2]
    with pytest.raises(ValueError, match="threads must be at least 1"):
        Engine(fitness, StrategyMix.paper_best(), SMALL, seed=5, threads=0)


def test_snapshot_restore_continues_identically(fitness) -> None:  # type: ignore[no-untyped-def]
    """A snapshot passed through msgpack and restored continues bit-identically to the
    original engine, pending immigrants included."""
    engine = Engine(fitness, StrategyMix.constant(), SMALL, seed=5)
    for _ in range(4):
        engine.step()
    donor = Engine(fitness, StrategyMix.paper_best(), SMALL, seed=99)
    donor.step()
    engine.immigrate(donor.emigrants(3).genomes)
    blob = msgpack.packb(engine.snapshot(), use_bin_type=True)
    twin = Engine.restore(fitness, msgpack.unpackb(blob, raw=False))
    assert twin.report() == engine.report()
    for _ in range(6):
        assert engine.step() == twin.step()
    a, b = engine.population(), twin.population()
    for name, array in a.genomes.as_arrays().items():
        np.testing.assert_array_equal(array, b.genomes.as_arrays()[name])
    np.testing.assert_array_equal(engine.front().objectives, twin.front().objectives)


def test_immigrants_are_evaluated_and_join_survival(fitness) -> None:  # type: ignore[no-untyped-def]
    """Immigrants count as evaluations of the receiving engine and compete in its next
    survival: the best plans of an engine migrated into a twin that has seen them survive."""
    source = Engine(fitness, StrategyMix.paper_best(), SMALL, seed=1)
    for _ in range(5):
        source.step()
    target = Engine(fitness, StrategyMix.paper_best(), SMALL, seed=2)
    target.step()
    best = source.emigrants(5)
    before = target.report().evaluations
    target.immigrate(best.genomes)
    target.step()
    assert target.report().evaluations == before + SMALL.offspring_size + 5
    assert len(target.emigrants(100)) == SMALL.population_size
    with pytest.raises(ValueError):
        target.immigrate(Genomes.empty(1, 9, 9))  # shapes of another mission


def test_max_generations_one_finishes_after_one_generation_of_children(fitness) -> None:  # type: ignore[no-untyped-def]
    """max_generations = 1 (the least, common/search/bounds.py): generation 0 and one
    generation of children; offspring_size plans evaluated each, mu kept. 0 is refused."""
    with pytest.raises(ValueError, match=r"max_generations must be an integer in \[1, "):
        EngineSettings(max_generations=0)
    settings = EngineSettings(population_size=7, offspring_size=25, max_generations=1)
    engine = Engine(fitness, StrategyMix.paper_best(), settings, seed=0)
    report = engine.step()
    assert not engine.finished and report.generation == 0 and report.evaluations == 25
    report = engine.step()
    assert engine.finished and report.generation == 1 and report.evaluations == 50
    assert len(engine.population()) == 7


def test_a_survival_rule_replaces_nsga2_and_blocks_snapshots(fitness) -> None:  # type: ignore[no-untyped-def]
    """A survival handed to the engine decides the population: here the plans with the lowest
    cost among those it was offered, valid or not (what NSGA-II would never do); the tournament
    reads its keys. Such an engine refuses to snapshot (the rule's state is not plain data)."""
    from common.search.survival import Survivors

    offered: list[np.ndarray] = []

    def cheapest(objectives: np.ndarray, violations: np.ndarray, n_survivors: int) -> Survivors:
        offered.append(objectives.copy())
        keep = np.argsort(objectives[:, 0], kind="stable")[:n_survivors]
        return Survivors(keep, np.zeros(keep.size, np.int64), np.zeros(keep.size))

    engine = Engine(fitness, StrategyMix.paper_best(), SMALL, seed=4, survival=cheapest)
    for _ in range(3):
        engine.step()
    assert len(offered) == 3
    np.testing.assert_array_equal(engine.population().objectives[:, 0], np.sort(offered[-1][:, 0])[: SMALL.population_size])
    with pytest.raises(EngineOrderError, match="NSGA-II survival"):
        engine.snapshot()


def test_settings_are_validated() -> None:
    """Nonsense settings are refused with the reason."""
    with pytest.raises(ValueError, match="mutation_rate"):
        EngineSettings(mutation_rate=1.5)
    with pytest.raises(ValueError, match="population_size"):
        EngineSettings(population_size=0)
    with pytest.raises(ValueError, match="archive"):
        EngineSettings(archive="every")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="epsilon"):
        EngineSettings(epsilon=(1.0, 2.0))


def test_set_mix_keeps_population_and_archive_and_changes_only_the_breeding(fitness) -> None:  # type: ignore[no-untyped-def]
    """A switch between steps keeps the population, archive, generation and evaluations; the next
    generation is bred with the new mix (it differs from the same engine without the switch), and
    a snapshot taken after the switch restores an engine that continues bit-identically with it."""
    other = StrategyMix.parse("constant,arithmetic,arithmetic")
    kept, switched = (Engine(fitness, StrategyMix.paper_best(), SMALL, seed=5) for _ in range(2))
    for _ in range(4):
        kept.step(), switched.step()
    before = _keys(switched.population()), _keys(switched.front()), switched.report()
    switched.set_mix(other)
    assert switched.mix == other
    assert (_keys(switched.population()), _keys(switched.front()), switched.report()) == before
    restored = Engine.restore(fitness, msgpack.unpackb(msgpack.packb(switched.snapshot())))
    assert restored.mix == other
    a, b, c = kept.step(), switched.step(), restored.step()
    assert a.generation == b.generation == 4 and b.evaluations == a.evaluations
    assert _keys(switched.population()) != _keys(kept.population())
    assert _keys(restored.population()) == _keys(switched.population()) and c == b


class _Recorded:
    """The real fitness, keeping every batch the engine evaluated (in order)."""

    def __init__(self, fitness) -> None:  # type: ignore[no-untyped-def]
        self.fitness, self.space, self.batches = fitness, fitness.space, []

    def evaluate(self, genomes: Genomes, threads: int = 1):  # type: ignore[no-untyped-def]
        evaluation = self.fitness.evaluate(genomes, threads)
        self.batches.append(PlanBatch(genomes.copy(), np.asarray(evaluation.objectives, dtype=np.float64),
                                      np.asarray(evaluation.total, dtype=np.int32)))
        return evaluation


def test_the_full_archive_is_the_paper_s_incremental_set_in_entry_order(fitness) -> None:  # type: ignore[no-untyped-def]
    """The engine's full archive (`PlanArchive` of the full kind) equals the paper's archive
    built by hand from every valid plan it evaluated, generation by generation (newcomers
    dominating archived plans push them out; the rest stay in the order they entered); its
    log's open rows are that archive, and a restored engine goes on with the same archive."""
    from common.search.pareto import dominance_update

    recorded = _Recorded(fitness)
    settings = EngineSettings(**{**SMALL.as_dict(), "archive": "full", "max_generations": 25, "stall_generations": 25})
    engine = Engine(recorded, StrategyMix.paper_best(), settings, seed=8)  # type: ignore[arg-type]
    objectives = np.zeros((0, 7))
    keys: list[bytes] = []
    changes = 0
    for _ in range(12):
        report = engine.step()
        fresh = PlanBatch.concat(recorded.batches)
        recorded.batches.clear()
        valid = fresh.take(np.flatnonzero(fresh.violations == 0))
        enter, leave = dominance_update(objectives, valid.objectives)
        changes += int(enter.any())
        assert report.front_changed == bool(enter.any())
        objectives = np.concatenate([objectives[~leave], valid.objectives[enter]])
        keys = [k for k, gone in zip(keys, leave) if not gone] + [plan_keys(valid.genomes)[i] for i in np.flatnonzero(enter)]
        if keys:
            front = engine.front()
            np.testing.assert_array_equal(front.objectives, objectives)
            assert [bytes(k) for k in plan_keys(front.genomes)] == keys
    assert changes >= 3 and len(keys) >= 3
    log = engine.archive_log()
    open_rows = np.asarray(log["objectives"])[np.asarray(log["left"]) == -1]
    assert sorted(map(tuple, open_rows)) == sorted(map(tuple, objectives))
    twin = Engine.restore(fitness, msgpack.unpackb(msgpack.packb(engine.snapshot(), use_bin_type=True), raw=False))
    np.testing.assert_array_equal(twin.front().objectives, engine.front().objectives)
    for _ in range(5):
        assert twin.step() == engine.step()
        np.testing.assert_array_equal(twin.front().objectives, engine.front().objectives)
