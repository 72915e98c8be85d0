"""The coordinator's memory of settled plans: resent plans are not judged again, and the global
archive ends the same as when every plan is judged every time."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from samples import random_plans

from common.bus.keys import RunKeys
from common.bus.wire import FrontMessage, IslandProgress, IslandStatus, RunSettings
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from common.mission.encoding import PlanBatch
from common.search.pareto import plan_keys
from common.search.strategies import all_mixes
from coordinator.service import Coordinator, CoordinatorOptions
from coordinator.settled import SettledPlans
from coordinator.state import StopRule
from island.engine import Engine, EngineSettings

TINY = Path(__file__).resolve().parents[1] / "data" / "tiny.json"


def test_a_key_holds_the_genes_and_the_claimed_figures() -> None:
    """The same genes with other figures are another claim: settling one leaves the other to be
    judged; settled plans are let through uncounted no more."""
    plans = random_plans(4, seed=1)
    liar = PlanBatch(plans.genomes, plans.objectives + 1.0, plans.violations)
    settled = SettledPlans(1 << 20)
    settled.settle(settled.keys_of(plans.take(np.arange(2))))
    assert len(settled) == 2
    left = settled.unsettled(plans, settled.keys_of(plans))
    assert len(left) == 2 and settled.skipped == 2
    assert [bytes(k) for k in plan_keys(left.genomes)] == [bytes(k) for k in plan_keys(plans.take(np.arange(2, 4)).genomes)]
    assert len(settled.unsettled(liar, settled.keys_of(liar))) == 4


def test_the_memory_is_emptied_rather_than_grown_past_its_bound() -> None:
    plans = random_plans(50, seed=2)
    keys = SettledPlans.keys_of(plans)
    settled = SettledPlans(max_bytes=30 * (len(keys[0]) + 100))
    settled.settle(keys[:20])
    settled.settle(keys[20:40])  # 40 would not fit: the first 20 are forgotten
    assert len(settled) == 20
    nothing = SettledPlans(max_bytes=0)
    nothing.settle(keys)
    assert len(nothing) == 0


@pytest.fixture(scope="module")
def island_reports() -> list[tuple[str, bytes]]:
    """Reports of three engines on the tiny mission, 30 generations each: the plans new to the
    front in every report and the whole front every third one (so plans come again and again)."""
    fitness = Fitness.of(load_mission(TINY))
    settings = EngineSettings(population_size=12, offspring_size=40)
    keys = RunKeys("r1")
    engines = [Engine(fitness, all_mixes()[k], settings, seed=k) for k in range(3)]
    sent: list[set[bytes]] = [set() for _ in engines]
    reports = []
    for generation in range(30):
        for k, engine in enumerate(engines):
            engine.step()
            front = engine.front()
            front_keys = [bytes(key) for key in plan_keys(front.genomes)]
            complete = generation % 3 == 2
            batch = front if complete else front.take(np.asarray(
                [i for i, key in enumerate(front_keys) if key not in sent[k]], dtype=np.int64))
            sent[k] = set(front_keys)
            message = FrontMessage("r1", f"isl-{k}", generation + 1, IslandStatus.RUNNING, all_mixes()[k],
                                   IslandProgress(generation=generation), batch, complete)
            reports.append((keys.front(f"isl-{k}"), message.encode()))
    return reports


@pytest.mark.parametrize("archive", ["epsilon", "full"])
def test_the_global_archive_is_the_same_with_and_without_the_memory(island_reports: list[tuple[str, bytes]],
                                                                    archive: str) -> None:
    """Fed the same reports, a coordinator that remembers settled plans holds, after every
    report, the very plans of one that judges every plan every time; and it skipped most of the
    resent plans."""
    mission = load_mission(TINY)
    fitness = Fitness.of(mission)

    def coordinator(memory: int) -> Coordinator:
        options = CoordinatorOptions(run_id="r1", settings=RunSettings(archive=archive),
                                     rule=StopRule(expected_islands=3), settled_plans_bytes=memory)
        return Coordinator(mission, options, fitness)

    remembering, judging = coordinator(1 << 24), coordinator(0)
    for key, payload in island_reports:
        for c in (remembering, judging):
            c._on_front(key, payload, 0.0)
        mine, theirs = remembering.state.front, judging.state.front
        assert (mine is None) == (theirs is None)
        if mine is not None and theirs is not None:
            assert sorted(bytes(k) for k in plan_keys(mine.genomes)) == sorted(bytes(k) for k in plan_keys(theirs.genomes))
            assert np.array_equal(np.sort(mine.objectives, axis=0), np.sort(theirs.objectives, axis=0))
    assert remembering.drops.as_dict() == judging.drops.as_dict() == {}
    resent = sum(len(FrontMessage.decode(p, run="r1", dims=None).front or ()) for _, p in island_reports)
    assert remembering._settled.skipped > resent // 3
