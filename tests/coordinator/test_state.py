"""The coordinator's run state without Zenoh: assignments, rounds, the stopping rule."""
from __future__ import annotations

import logging

import msgpack
import numpy as np
import pytest
from samples import DIMS, random_plans, valid_plans

from common.mission.encoding import PlanBatch
from common.search.pareto import front_of
from common.search.strategies import StrategyMix
from coordinator.mixes import fixed_order
from common.bus.wire import FrontMessage, IslandProgress, IslandStatus
from coordinator.mixes import MixBook, island_seed
from common.search.plan_archive import ArchiveKind, ArchiveSpec
from coordinator.state import IslandState, RunState, StopRule


def report(island: str, seq: int, status: IslandStatus = IslandStatus.RUNNING, front: PlanBatch | None = None,
           dropped: dict[str, int] | None = None) -> FrontMessage:
    progress = IslandProgress(generation=seq, evaluations=10 * seq, dropped=dropped or {})
    return FrontMessage("r", island, seq, status, StrategyMix.paper_best(), progress, front)


def test_mixes_are_distinct_in_the_fixed_order_and_rejoin_keeps_the_slot() -> None:
    book = MixBook(run_seed=7)
    got = [book.assign(f"i{k}") for k in range(5)]
    assert [a.slot for a in got] == [0, 1, 2, 3, 4]
    assert [a.mix for a in got] == fixed_order()[:5] and got[0].mix == StrategyMix.paper_best()
    assert len({a.seed for a in got}) == 5 and got[2].seed == island_seed(7, 2)
    assert book.assign("i3") == got[3]
    book.release("i1")
    assert book.assign("new").slot == 1
    one = MixBook(run_seed=7, mix=StrategyMix.constant())
    assert {one.assign(f"i{k}").mix for k in range(3)} == {StrategyMix.constant()}


def started_state(n: int = 2, stall_rounds: int = 3) -> RunState:
    state = RunState(StopRule(expected_islands=n, stall_rounds=stall_rounds, grace_s=100.0), 1, None, began_at=0.0)
    for k in range(n):
        state.assign(f"i{k}", 0.0)
        state.island_up(f"i{k}", 0.0)
    assert state.started_at is not None
    return state


def test_stall_counts_rounds_in_which_every_island_reported() -> None:
    """A round ends only when both islands reported; rounds without a new plan stall; the rule
    fires after `stall_rounds` such rounds."""
    state = started_state(stall_rounds=3)
    plans = valid_plans(4, 0)
    assert state.accept_report(report("i0", 1, front=plans), None if False else plans, 1.0)
    assert state.rounds == 0
    state.accept_report(report("i1", 1), None, 1.0)
    assert state.rounds == 1 and state.stalled_rounds == 0
    for seq in range(2, 5):
        state.accept_report(report("i0", seq), None, 2.0)
        state.accept_report(report("i0", seq + 10), None, 2.0)
        assert state.stop_reason(2.0) is None or seq == 4
        state.accept_report(report("i1", seq), None, 2.0)
    assert state.stalled_rounds == 3
    assert state.stop_reason(3.0) == "global archive without change for 3 rounds"


def test_a_report_that_covers_several_intervals_counts_them_all_toward_the_stall() -> None:
    """Islands that report every 5th interval (report_interval 2: generations 0, 10, 20): each
    round after the first covers 5 ticks, so stall_rounds 10 fires after 2 stalled rounds, as
    10 rounds of a report per interval would; the islands' generations decide, not their seq."""
    state = RunState(StopRule(expected_islands=2, stall_rounds=10, grace_s=100.0), 1, None, began_at=0.0,
                     report_interval=2)
    for k in range(2):
        state.assign(f"i{k}", 0.0)
        state.island_up(f"i{k}", 0.0)
    plans = valid_plans(4, 0)

    def at(island: str, seq: int, generation: int, front: PlanBatch | None = None) -> None:
        progress = IslandProgress(generation=generation, evaluations=10 * generation)
        state.accept_report(FrontMessage("r", island, seq, IslandStatus.RUNNING, StrategyMix.paper_best(), progress,
                                         front), front, 1.0)

    at("i0", 1, 0, plans)
    at("i1", 1, 0)
    assert state.rounds == 1 and state.stalled_rounds == 0
    at("i0", 2, 10)
    at("i1", 2, 10)
    assert state.rounds == 2 and state.stalled_rounds == 5
    assert state.stop_reason(1.0) is None
    at("i0", 3, 20)
    at("i1", 3, 16)  # the slower island covered 3 ticks (generations 12, 14, 16): the round counts 3
    assert state.stalled_rounds == 8 and state.stop_reason(1.0) is None
    at("i0", 4, 30)
    at("i1", 4, 26)
    assert state.stalled_rounds == 13
    assert state.stop_reason(1.0) == "global archive without change for 13 rounds"


def test_gaps_in_seq_count_lost_reports_and_a_dropped_report_is_not_one(caplog: pytest.LogCaptureFixture) -> None:
    """Reports 1, 2, 5 arrive: 3 and 4 were lost (one warning); report 6 arrives but is dropped
    (a drop, counted elsewhere), then 7 comes: no loss. A report that arrives late (seq 4 after 5)
    is stale, not a recovery. The counts survive a checkpoint."""
    state = started_state()
    with caplog.at_level(logging.INFO, logger="coordinator.state"):
        for seq in (1, 2, 5):
            state.accept_report(report("i0", seq), None, 1.0)
        state.skip_report(report("i0", 6))
        state.accept_report(report("i0", 7), None, 1.0)
        assert not state.accept_report(report("i0", 4), None, 1.0)
        state.accept_report(report("i1", 1), None, 1.0)
        state.accept_report(report("i1", 3), None, 1.0)
        state.accept_report(report("i1", 5), None, 1.0)
    assert state.islands["i0"].lost_reports == 2 and state.islands["i1"].lost_reports == 2
    assert state.lost_reports == 4
    warned = [r for r in caplog.records if "reports_lost" in r.getMessage() and r.levelno == logging.WARNING]
    assert len(warned) == 2  # the first gap of each island
    assert {row["id"]: row["lost_reports"] for row in state.islands_summary()} == {"i0": 2, "i1": 2}
    fresh = RunState(state.rule, 1, None, began_at=0.0)
    fresh.restore(msgpack.unpackb(msgpack.packb(state.snapshot(2.0)), raw=False, strict_map_key=False), DIMS, 5.0)
    assert fresh.lost_reports == 4


def test_an_unknown_island_s_earlier_reports_are_not_this_coordinator_s_losses() -> None:
    """An island this coordinator never assigned (it restarted without a checkpoint) reports
    with seq 40: the 39 before went to the coordinator it joined, none is counted lost."""
    state = started_state()
    state.accept_report(report("elsewhere", 40), None, 1.0)
    assert state.lost_reports == 0


def test_a_lost_island_does_not_hold_rounds_and_all_finished_stops() -> None:
    state = started_state()
    state.accept_report(report("i0", 1), None, 1.0)
    state.island_down("i1", 1.5)
    assert state.islands["i1"].state is IslandState.LOST and state.rounds == 1
    state.accept_report(report("i0", 2, IslandStatus.FINISHED), None, 2.0)
    assert state.stop_reason(2.0) is None, "the lost island's last report may still be on its way"
    assert state.stop_reason(1.5 + state.rule.last_report_grace_s) == "no island left running"
    state2 = started_state()
    state2.accept_report(report("i0", 1, IslandStatus.FINISHED), None, 1.0)
    state2.accept_report(report("i1", 1, IslandStatus.FINISHED), None, 1.0)
    assert state2.stop_reason(1.0) == "every island reached the generation limit"


def test_a_last_report_seen_after_the_token_loss_still_finishes_the_island() -> None:
    """An island that reached its limit: its token's loss arrives before its last report. The
    run waits for that report and ends with every island finished, not "no island left"."""
    state = started_state()
    state.accept_report(report("i0", 1, IslandStatus.FINISHED), None, 1.0)
    state.island_down("i1", 1.2)
    assert state.stop_reason(1.3) is None
    state.accept_report(report("i1", 1, IslandStatus.FINISHED), None, 1.4)
    assert state.islands["i1"].state is IslandState.FINISHED
    assert state.stop_reason(1.4) == "every island reached the generation limit"


def test_an_island_is_reported_lost_only_when_its_last_report_is_overdue(caplog: pytest.LogCaptureFixture) -> None:
    """A finishing island's token often goes before its last report: no `island_lost` warning
    for it; one whose report never comes is warned of once, after the grace."""
    state = started_state(3)
    with caplog.at_level(logging.INFO, logger="coordinator.state"):
        state.island_down("i1", 1.0)
        state.island_down("i2", 1.0)
        state.accept_report(report("i1", 1, IslandStatus.FINISHED), None, 1.5)
        assert state.stop_reason(1.5) is None and state.stop_reason(2.9) is None
        assert "island_lost" not in caplog.text
        for now in (3.0, 3.5, 4.0):
            state.stop_reason(now)
    lost = [r.getMessage() for r in caplog.records if "island_lost" in r.getMessage()]
    assert len(lost) == 1 and "island=i2 " in lost[0] and all(r.levelno == logging.WARNING for r in caplog.records
                                                            if "island_lost" in r.getMessage())
    assert state.islands["i1"].state is IslandState.FINISHED


def test_time_limit_grace_and_no_island() -> None:
    rule = StopRule(expected_islands=3, time_limit_s=50.0, grace_s=10.0, join_timeout_s=20.0)
    state = RunState(rule, 1, None, began_at=0.0)
    assert state.stop_reason(5.0) is None
    assert state.stop_reason(21.0) == "no island joined"
    state.assign("i0", 21.0)
    state.island_up("i0", 21.0)
    assert state.started_at == 21.0  # fewer than expected, after the grace period
    assert state.stop_reason(70.0) is None  # the limit counts from the start
    assert state.stop_reason(71.0) == "time limit"


def test_global_front_is_the_non_dominated_merge_and_entering_filters() -> None:
    """Merging batch after batch gives the front of their union; `entering` keeps only plans
    that would change it."""
    state = started_state()
    batches = [valid_plans(12, seed) for seed in range(4)]
    for b in batches:
        state.merge(state.entering(b))
    offline = front_of(PlanBatch.concat(batches), one_per_objective_vector=True)
    assert state.front is not None
    assert sorted(map(tuple, state.front.objectives)) == sorted(map(tuple, offline.objectives))
    assert len(state.entering(batches[1])) == 0
    assert not state.merge(state.entering(batches[2]))


def test_dropped_totals_add_the_islands_latest_counts() -> None:
    state = started_state()
    state.accept_report(report("i0", 1, dropped={"garbage": 2}), None, 1.0)
    state.accept_report(report("i0", 2, dropped={"garbage": 3, "run": 1}), None, 1.0)
    state.accept_report(report("i1", 1, dropped={"shape": 1}), None, 1.0)
    assert state.dropped_totals({"garbage": 1}) == {"garbage": 4, "run": 1, "shape": 1}
    summary = state.islands_summary()
    assert [s["id"] for s in summary] == ["i0", "i1"]
    assert {"id", "mix", "generations", "evaluations", "migrants_sent", "migrants_received", "front_size", "status"} <= summary[0].keys()


def test_a_lost_island_frees_its_slot_for_a_late_island_and_a_returning_one_shares() -> None:
    """Loss releases the slot: the next island to join takes the dead island's slot and mix; a
    lost island that comes back while its slot is free gets it back."""
    state = started_state(3)
    mix_of_1 = state.islands["i1"].mix
    state.island_down("i1", 1.0)
    assert state.islands["i1"].state is IslandState.LOST and "i1" not in state.topology()
    late = state.assign("late", 2.0)
    assert (late.slot, late.mix) == (1, mix_of_1)
    state.island_down("i2", 3.0)
    assert state.island_up("i2", 4.0) and state.islands["i2"].state is IslandState.RUNNING
    assert state.book.holder(2) == "i2" and state.assign("another", 5.0).slot == 3


def test_snapshot_and_restore_keep_the_front_islands_rounds_and_slots() -> None:
    """A restored state has the same global front, rounds, slots and island counters; islands
    that were running are lost until their tokens show again, and the stopping rule waits
    `resume_grace_s` before "no island left running"."""
    import msgpack

    state = started_state(2, stall_rounds=50)
    plans = valid_plans(6, 3)
    state.accept_report(report("i0", 1, front=plans), plans, 1.0)
    state.accept_report(report("i1", 1), None, 1.0)
    data = msgpack.unpackb(msgpack.packb(state.snapshot(10.0)), raw=False, strict_map_key=False)
    fresh = RunState(StopRule(expected_islands=2, stall_rounds=50, grace_s=100.0, resume_grace_s=5.0), 1, None, began_at=0.0)
    fresh.restore(data, DIMS, 1000.0)
    assert fresh.front is not None and state.front is not None
    assert sorted(map(tuple, fresh.front.objectives)) == sorted(map(tuple, state.front.objectives))
    assert fresh.rounds == state.rounds and fresh.started_at == pytest.approx(1000.0 - (10.0 - state.started_at))
    assert {i: r.slot for i, r in fresh.islands.items()} == {"i0": 0, "i1": 1}
    assert fresh.islands["i0"].last_seq == 1 and fresh.islands["i0"].state is IslandState.LOST
    assert fresh.stop_reason(1001.0) is None
    assert fresh.stop_reason(1006.0) == "no island left running"
    assert fresh.island_up("i0", 1001.0) and fresh.islands["i0"].state is IslandState.RUNNING
    assert not fresh.accept_report(report("i0", 1, front=plans), plans, 1002.0)  # an old seq is ignored
    assert fresh.assign("new", 1003.0).slot == 2


def test_a_better_plan_in_an_occupied_box_is_no_epsilon_progress() -> None:
    """Epsilon archive: a round in which a plan replaces a dominated one inside its box is kept
    (the front changes) but is no progress, a stalled round; the full archive counts the same
    round as a change; the stop reason names epsilon-progress."""
    states = {}
    for kind in (ArchiveKind.FULL, ArchiveKind.EPSILON):
        spec = ArchiveSpec.full() if kind is ArchiveKind.FULL else ArchiveSpec(kind, (1e12,) * 7, (0.0,) * 7)
        state = RunState(StopRule(expected_islands=1, stall_rounds=1, grace_s=100.0), 1, None, began_at=0.0, archive=spec)
        state.assign("i0", 0.0)
        state.island_up("i0", 0.0)
        states[kind] = state
    start = front_of(valid_plans(40, 0))
    better = start.objectives[:1].copy()
    better[0] *= 0.5  # dominates start's first plan (and, in one box, whatever holds it)
    newcomer = PlanBatch(valid_plans(1, 99).genomes, better, np.zeros(1, np.int32))
    for state in states.values():
        state.accept_report(report("i0", 1, front=start), start, 1.0)
        assert state.rounds == 1 and state.stalled_rounds == 0
        assert state.accept_report(report("i0", 2, front=newcomer), newcomer, 2.0)
        assert state.rounds == 2
    assert states[ArchiveKind.FULL].stalled_rounds == 0 and states[ArchiveKind.EPSILON].stalled_rounds == 1
    assert len(states[ArchiveKind.EPSILON].front) == 1
    np.testing.assert_array_equal(states[ArchiveKind.EPSILON].front.objectives, better)
    assert states[ArchiveKind.EPSILON].stop_reason(2.0) == "global archive without epsilon-progress for 1 rounds"


def test_the_fixed_order_puts_the_study_s_strong_mixes_first_and_arithmetic_distances_last() -> None:
    """All 64 mixes once; the paper's best first, geometric DUS second (coordinator/mixes.py);
    every mix with an arithmetic DUS or DGS (the study's outright failures) after every other."""
    order = [str(m) for m in fixed_order()]
    assert len(set(order)) == 64
    assert order[:4] == ["geometric,harmonic,harmonic", "geometric,geometric,harmonic", "geometric,harmonic,geometric",
                         "harmonic,harmonic,harmonic"]
    arithmetic = [i for i, m in enumerate(fixed_order()) if "arithmetic" in (m.dus.value, m.dgs.value)]
    assert arithmetic == list(range(64 - len(arithmetic), 64)) and len(arithmetic) == 28


def test_the_full_global_front_is_the_paper_s_incremental_set() -> None:
    """The coordinator's full global archive (a `PlanArchive`): from invalid fronts to valid
    ones and on, batches of valid plans give the hand-built paper's archive in entry order,
    and `entering` predicts exactly the plans a merge lets in."""
    from common.search.pareto import dominance_update, plan_keys

    state = RunState(StopRule(expected_islands=1), run_seed=1, mix=None, began_at=0.0, archive=ArchiveSpec.full())
    invalid = random_plans(10, DIMS, 40)
    invalid = PlanBatch(invalid.genomes, invalid.objectives, np.ones(10, np.int32))
    state.merge(invalid)
    assert not state.front_is_valid
    first = valid_plans(30, 41)
    state.merge(PlanBatch.concat([first, invalid]))  # mixed: the merge of whole fronts
    assert state.front_is_valid
    objectives = np.zeros((0, 7))
    enter, leave = dominance_update(objectives, first.objectives)
    objectives = first.objectives[enter]
    keys = [plan_keys(first.genomes)[i] for i in np.flatnonzero(enter)]
    assert sorted(map(bytes, plan_keys(state.front.genomes))) == sorted(map(bytes, keys))  # type: ignore[union-attr]
    keys = [bytes(k) for k in plan_keys(state.front.genomes)]  # type: ignore[union-attr]
    objectives = state.front.objectives.copy()  # type: ignore[union-attr]
    for seed in range(42, 50):
        batch = valid_plans(25, seed)
        predicted = {bytes(k) for k in plan_keys(state.entering(batch).genomes)}
        enter, leave = dominance_update(objectives, batch.objectives)
        assert state.merge(batch) == bool(enter.any())
        assert predicted == {bytes(plan_keys(batch.genomes)[i]) for i in np.flatnonzero(enter)}
        objectives = np.concatenate([objectives[~leave], batch.objectives[enter]])
        keys = [k for k, gone in zip(keys, leave) if not gone] + [bytes(plan_keys(batch.genomes)[i])
                                                                  for i in np.flatnonzero(enter)]
        np.testing.assert_array_equal(state.front.objectives, objectives)  # type: ignore[union-attr]
        assert [bytes(k) for k in plan_keys(state.front.genomes)] == keys  # type: ignore[union-attr]


@pytest.mark.parametrize("constraints", ["count", "cv"])
def test_a_global_front_without_valid_plans_follows_the_runs_ranking(constraints: str) -> None:
    """No valid plan yet: under count the global front keeps the plans with the fewest
    violations, under cv those with the least cv (as each island's engine does), whichever
    island sent them first; `entering` predicts the same."""
    from common.search.survival import ConstraintRule

    plans = random_plans(2, DIMS, seed=5)
    few_but_far = PlanBatch(plans.genomes.take(np.array([0])), plans.objectives[:1], np.array([1], np.int32),
                            np.array([9.0]))
    many_but_near = PlanBatch(plans.genomes.take(np.array([1])), plans.objectives[1:], np.array([3], np.int32),
                              np.array([0.5]))
    rule = ConstraintRule(constraints)
    state = RunState(StopRule(expected_islands=2, grace_s=100.0), 1, None, began_at=0.0, constraints=rule)
    state.merge(few_but_far)
    assert len(state.entering(many_but_near)) == (1 if rule is ConstraintRule.CV else 0)
    state.merge(many_but_near)
    assert state.front is not None and len(state.front) == 1
    expected = many_but_near if rule is ConstraintRule.CV else few_but_far
    assert state.front.violations.tolist() == expected.violations.tolist()
    assert state.front.cv.tolist() == expected.cv.tolist()
