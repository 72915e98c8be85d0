"""The coordinator's epochs of a sync run without Zenoh (coordinator/sync.py, and RunState with it):
merge order, the stop decision in epochs, and every fault recorded with its epoch."""
from __future__ import annotations

import itertools

import numpy as np
from samples import DIMS, random_plans

from common.mission.encoding import PlanBatch
from common.search.plan_archive import ArchiveKind, ArchiveSpec
from common.search.strategies import StrategyMix
from common.bus.wire import FrontMessage, IslandProgress, IslandStatus, SyncBreak
from coordinator.state import RunState, StopRule
from coordinator.sync import EpochReport, EpochSync

MEMBERS = [(0, "a"), (1, "b"), (2, "c")]


def book(stall_epochs: int = 3, timeout_s: float = 5.0, grace_s: float = 2.0) -> EpochSync:
    sync = EpochSync(stall_epochs, timeout_s, grace_s)
    sync.start(MEMBERS, 3, now=0.0)
    return sync


def rep(slot: int, epoch: int, *, final: bool = False, finished: bool = False, front: PlanBatch | None = None) -> EpochReport:
    return EpochReport(slot, "abc"[slot], epoch, final, finished, front)


def test_an_epoch_waits_for_every_starting_island_and_comes_out_in_slot_order_whatever_the_arrival() -> None:
    """Epoch 1 is handed out only once slots 0, 1 and 2 reported for it, always as 0, 1, 2; a
    report for epoch 2 arriving early is held until epoch 1 is merged."""
    for order in itertools.permutations(range(3)):
        sync = book()
        sync.add(rep(order[0], 2), 0.5)  # someone already at epoch 2
        for k, slot in enumerate(order):
            assert sync.next_epoch(1.0) is None
            sync.add(rep(slot, 1), 1.0 + k)
        ready = sync.next_epoch(4.0)
        assert ready is not None and ready[0] == 1
        assert [r.slot for r in ready[1]] == [0, 1, 2]
        sync.epoch_merged(1, progressed=True, has_valid=True, now=4.0)
        assert sync.next_epoch(4.0) is None  # epoch 2 has one report of three
        assert sync.reproducible


def valid(objectives: list[list[float]], seed: int) -> PlanBatch:
    plans = random_plans(len(objectives), DIMS, seed)
    return PlanBatch(plans.genomes, np.asarray(objectives, dtype=np.float64), np.zeros(len(objectives), np.int32))


def test_merging_in_slot_order_makes_the_in_box_winner_independent_of_arrival() -> None:
    """Two plans in one epsilon box (boxes of 10), neither dominating, at the same distance from
    the box's corner (1,2,1,... and 2,1,1,...): the incumbent wins ties, so merged on arrival the
    winner is whoever came first; merged per epoch in slot order it is always slot 0's."""
    spec = ArchiveSpec(ArchiveKind.EPSILON, (10.0,) * 7, (0.0,) * 7)
    mine = valid([[1, 2, 1, 1, 1, 1, 1]], seed=1)
    theirs = valid([[2, 1, 1, 1, 1, 1, 1]], seed=2)
    winners = set()
    on_arrival = set()
    for first, second in ((0, 1), (1, 0)):
        fronts = {0: mine, 1: theirs}
        sync = EpochSync(3, 5.0, 2.0)
        sync.start([(0, "a"), (1, "b")], 2, 0.0)
        state = RunState(StopRule(), 1, None, 0.0, spec)
        arrival = RunState(StopRule(), 1, None, 0.0, spec)
        for slot in (first, second):
            sync.add(EpochReport(slot, "ab"[slot], 1, False, False, fronts[slot]), 1.0)
            arrival.merge(fronts[slot])
        ready = sync.next_epoch(1.0)
        assert ready is not None
        for report in ready[1]:
            assert report.front is not None
            state.merge(report.front)
        assert state.front is not None and arrival.front is not None
        winners.add(tuple(state.front.objectives[0]))
        on_arrival.add(tuple(arrival.front.objectives[0]))
    assert winners == {(1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0)}
    assert len(on_arrival) == 2  # the order did matter


def test_the_stall_counts_epochs_and_the_run_stops_one_epoch_later_for_everyone() -> None:
    """stall_epochs=2: epochs 2 and 3 make no progress, so the verdict of epoch 3 is stop; epoch 4
    is the islands' last (final reports), after which the run is done with the verdict's reason.
    Epochs before a valid plan exists do not count as stalled."""
    sync = book(stall_epochs=2)
    for epoch, progressed, has_valid in ((1, False, False), (2, True, True), (3, False, True)):
        for slot in range(3):
            sync.add(rep(slot, epoch), float(epoch))
        ready = sync.next_epoch(float(epoch))
        assert ready is not None and ready[0] == epoch
        sync.epoch_merged(epoch, progressed, has_valid, float(epoch))
        assert sync.stop_epoch is None
    for slot in range(3):
        sync.add(rep(slot, 4), 4.0)
    sync.epoch_merged(*[sync.next_epoch(4.0)[0]], False, True, 4.0)  # type: ignore[index]
    assert sync.stalled == 2 and sync.stop_epoch == 4 and not sync.done
    assert sync.word() == (4, 4, "global archive without epsilon-progress for 2 epochs", True)
    for slot in range(3):
        sync.add(rep(slot, 5, final=True), 5.0)
    ready = sync.next_epoch(5.0)
    assert ready is not None
    sync.epoch_merged(5, False, True, 5.0)
    assert sync.done and sync.stop_reason == "global archive without epsilon-progress for 2 epochs"
    assert sync.summary() == {"mode": "sync", "reproducible": True, "broken_at_epoch": None, "reason": None,
                              "epochs_merged": 5}


def test_every_island_at_its_generation_limit_ends_the_run() -> None:
    sync = book()
    for slot in range(3):
        sync.add(rep(slot, 1, final=True, finished=True), 1.0)
    ready = sync.next_epoch(1.0)
    assert ready is not None
    sync.epoch_merged(1, True, True, 1.0)
    assert sync.done and sync.stop_reason == "every island reached the generation limit"


def test_a_missing_report_breaks_the_run_after_the_timeout_at_its_epoch() -> None:
    """Epoch 2 waits 5 s from its first report (or epoch 1's merge, if later) for slot 2, then
    records the fault at epoch 2 naming the island; the held reports then come out by epoch and slot."""
    sync = book(timeout_s=5.0)
    for slot in range(3):
        sync.add(rep(slot, 1), 1.0)
    assert sync.next_epoch(1.0) is not None
    sync.epoch_merged(1, True, True, now=3.0)
    sync.add(rep(1, 2), 2.0)
    sync.add(rep(0, 2), 2.5)
    sync.add(rep(0, 3), 3.0)
    assert sync.next_epoch(7.9) is None and sync.reproducible  # 4.9 s after epoch 1's merge
    assert sync.next_epoch(8.0) is None
    assert not sync.reproducible and sync.broken is not None and sync.broken.epoch == 2
    assert "c (slot 2)" in sync.broken.reason
    assert [(r.epoch, r.slot) for r in sync.take_held()] == [(2, 0), (2, 1), (3, 0)]
    assert sync.word()[3] is False


def test_a_lost_island_is_a_fault_only_when_its_last_report_does_not_follow_within_the_grace() -> None:
    """An island that ends drops its token right after its last report, and the loss may be seen
    first: within the grace its last report still closes the epoch; past it, the loss is a fault
    at the first epoch not merged."""
    sync = book(grace_s=2.0)
    sync.member_lost((2, "c"), 1.0)
    sync.add(rep(0, 1, final=True, finished=True), 1.1)
    sync.add(rep(1, 1, final=True, finished=True), 1.1)
    assert sync.next_epoch(2.9) is None and sync.reproducible
    sync.add(rep(2, 1, final=True, finished=True), 2.95)
    assert sync.next_epoch(2.95) is not None and sync.reproducible

    lost = book(grace_s=2.0)
    lost.member_lost((1, "b"), 1.0)
    assert lost.next_epoch(3.1) is None
    assert lost.broken == SyncBreak(1, "island b (slot 1) lost")


def test_other_faults_are_recorded_with_their_epoch_and_the_earliest_is_kept() -> None:
    short = EpochSync(3, 5.0, 2.0)
    short.start([(0, "a")], 2, 0.0)
    assert short.broken == SyncBreak(0, "the run started with 1 of 2 islands")

    late = book()
    for slot in range(3):
        late.add(rep(slot, 1), 1.0)
    late.epoch_merged(late.next_epoch(1.0)[0], True, True, 1.0)  # type: ignore[index]
    late.add(rep(0, 1), 2.0)  # a second report for a merged epoch
    assert late.broken is not None and late.broken.epoch == 1 and "after that epoch was merged" in late.broken.reason

    joined = book()
    joined.joined_late((3, "d"))
    assert joined.broken == SyncBreak(1, "island d (slot 3) joined after the start")
    joined.fault(4, "later")
    joined.fault(0, "earlier")
    assert joined.broken == SyncBreak(0, "earlier")

    stranger = book()
    stranger.add(EpochReport(1, "b-r1", 1, False, False, None), 1.0)  # a replacement in a lost island's slot
    assert stranger.broken is not None and "not a starting island" in stranger.broken.reason


def sync_report(island: str, seq: int, epoch: int, status: IslandStatus = IslandStatus.RUNNING,
                broken: SyncBreak | None = None) -> FrontMessage:
    return FrontMessage("r", island, seq, status, StrategyMix.paper_best(), IslandProgress(generation=epoch * 5),
                        None, True, epoch, broken)


def test_run_state_starts_the_epochs_with_the_starting_islands_and_hands_the_stop_to_them() -> None:
    """With a sync book, RunState freezes the starting islands at the start, does not stop on
    stalled rounds while the run is reproducible (the epochs decide), reports a late join and a
    lost island to the book, and once the book is done stops with its reason."""
    sync = EpochSync(2, 5.0, 2.0)
    state = RunState(StopRule(expected_islands=2, stall_rounds=1, grace_s=100.0), 1, None, 0.0, None, sync)
    for island in ("a", "b"):
        state.assign(island, 0.0)
        state.island_up(island, 0.0)
    assert sync.started and sync.members == ((0, "a"), (1, "b"))
    state.merge(valid([[1, 1, 1, 1, 1, 1, 1]], seed=3))  # rounds stall only once a valid plan exists
    for seq in range(1, 4):
        for island in ("a", "b"):
            state.accept_report(sync_report(island, seq, seq), None, float(seq))
    assert state.stalled_rounds >= 1 and state.stop_reason(4.0) is None  # rounds do not stop a sync run
    sync.done, sync.stop_reason = True, "every island reached the generation limit"
    assert state.stop_reason(4.0) == "every island reached the generation limit"

    other = EpochSync(2, 5.0, 2.0)
    watched = RunState(StopRule(expected_islands=2, grace_s=100.0), 1, None, 0.0, None, other)
    for island in ("a", "b"):
        watched.assign(island, 0.0)
        watched.island_up(island, 0.0)
    watched.assign("late", 1.0)
    watched.island_up("late", 1.0)
    assert other.broken == SyncBreak(1, "island late (slot 2) joined after the start")
    watched.island_down("b", 2.0)
    assert other.next_epoch(4.5) is None and other.broken.epoch == 1


def test_the_sync_book_survives_a_checkpoint_as_plain_data() -> None:
    sync = book()
    sync.closed, sync.stalled, sync.stop_epoch, sync.stop_reason = 4, 2, 4, "stalled"
    sync.fault(3, "a wait timed out")
    again = EpochSync(3, 5.0, 2.0)
    again.restore(sync.snapshot())
    assert again.word() == sync.word() and again.broken == SyncBreak(3, "a wait timed out")
