"""Adaptive strategy allocation without Zenoh (coordinator/adaptive.py, and RunState with it):
credits from archive contributions over a window, the draw's probabilities with the floor, its
determinism, and which island switches."""
from __future__ import annotations

import numpy as np
import pytest
from samples import DIMS, random_plans

from common.bus.wire import FrontMessage, IslandProgress, IslandStatus, MixOrder
from common.mission.encoding import PlanBatch
from common.search.plan_archive import ArchiveKind, ArchiveSpec
from common.search.strategies import StrategyMix
from coordinator.adaptive import Contribution, Contributions, MixAdapter, least_credited, switch_probabilities
from coordinator.mixes import fixed_order
from coordinator.state import RunState, StopRule

GHH = StrategyMix.parse("geometric,harmonic,harmonic")
GGH = StrategyMix.parse("geometric,geometric,harmonic")
CCC = StrategyMix.constant()


def keys(*names: str) -> frozenset[bytes]:
    return frozenset(n.encode() for n in names)


def test_credits_count_archived_plans_by_contributor_within_the_window() -> None:
    """Slot 0 (mix GHH) brings a, b at round 1 and c at round 3; slot 1 (GGH) brings d at round
    2; then d is pushed out by e from slot 0 at round 4. At round 4 with a window of 2 (rounds
    3 and 4): slot 0 has c and e, slot 1 nothing (d left the archive); window 4 adds a and b."""
    book = Contributions()
    book.update(keys(), keys("a", "b"), Contribution(0, GHH, 1))
    book.update(keys("a", "b"), keys("a", "b", "d"), Contribution(1, GGH, 2))
    book.update(keys("a", "b", "d"), keys("a", "b", "c", "d"), Contribution(0, GHH, 3))
    book.update(keys("a", "b", "c", "d"), keys("a", "b", "c", "e"), Contribution(0, GHH, 4))
    assert book.credits(now=4, window=2) == ({0: 2}, {GHH: 2})
    assert book.credits(now=4, window=4) == ({0: 4}, {GHH: 4})
    assert book.credits(now=3, window=2) == ({0: 1}, {GHH: 1})  # c; d left the archive
    assert len(book) == 4


def test_probabilities_follow_credit_plus_floor_and_never_lose_a_mix() -> None:
    """Worked by hand: credits GHH 6, GGH 2, floor 1, 64 mixes. Without exclusion the weights
    are 7, 3 and 62 x 1, total 72: GHH 7/72, GGH 3/72, every other 1/72. Excluding GGH (the
    switching island's own mix): total 69, GHH 7/69, GGH 0, every other 1/69."""
    p = switch_probabilities({GHH: 6, GGH: 2}, floor=1.0)
    order = fixed_order()
    assert p[order.index(GHH)] == pytest.approx(7 / 72) and p[order.index(GGH)] == pytest.approx(3 / 72)
    assert p[order.index(CCC)] == pytest.approx(1 / 72) and p.sum() == pytest.approx(1.0)
    q = switch_probabilities({GHH: 6, GGH: 2}, floor=1.0, exclude=GGH)
    assert q[order.index(GHH)] == pytest.approx(7 / 69) and q[order.index(GGH)] == 0.0
    assert np.count_nonzero(q) == 63 and q.min(initial=1.0, where=q > 0) == pytest.approx(1 / 69)
    assert switch_probabilities({}, floor=1.0)[0] == pytest.approx(1 / 64)
    with pytest.raises(ValueError, match="floor"):
        switch_probabilities({GHH: 1}, floor=0.0)


def test_the_least_credited_island_switches_ties_to_the_highest_slot() -> None:
    assert least_credited([(0, "a"), (1, "b"), (2, "c")], {0: 5, 1: 2, 2: 9}) == (1, "b")
    assert least_credited([(0, "a"), (1, "b"), (2, "c")], {0: 5}) == (2, "c")


def test_the_draw_is_due_every_k_steps_and_the_same_for_the_same_run_seed() -> None:
    """Slot 0 brings a plan into the archive every step, K = 2 (window 4): island b (no credit)
    switches on the beat once its mix has had a whole window, at steps 2, 6, 10, ...; two
    adapters of one run seed fed alike give the same orders, another seed (after a few draws)
    others; an order never gives the island the mix it has, and `orders` keeps the latest per
    island."""
    def orders(seed: int) -> list[MixOrder]:
        adapter = MixAdapter(seed, every=2)
        archived = keys()
        out = []
        for step in range(1, 21):
            grown = archived | keys(f"a{step}")
            adapter.contributions.update(archived, grown, Contribution(0, adapter.current_mix("a", GHH), step))
            archived = grown
            islands = [(0, "a", adapter.current_mix("a", GHH)), (1, "b", adapter.current_mix("b", GGH))]
            order = adapter.decide(step, islands)
            assert (order is None) == (step % 4 != 2)
            if order is not None:
                assert order.island == "b" and order.mix != dict((i, m) for _, i, m in islands)["b"]
                out.append(order)
        assert adapter.orders[out[-1].island] == out[-1]
        return out

    first, again, other = orders(3), orders(3), orders(4)
    assert first == again and [o.mix for o in first] != [o.mix for o in other]
    assert [o.seq for o in first] == list(range(1, 6))


def test_nobody_switches_without_evidence() -> None:
    """On the beat, but every island holds as much credit (none in the window, or the same
    number of plans): no order, no switch recorded. One plan more for slot 0 and b switches."""
    adapter = MixAdapter(3, every=2)
    islands = [(0, "a", GHH), (1, "b", GGH)]
    assert adapter.decide(2, islands) is None
    adapter.contributions.update(keys(), keys("a1"), Contribution(0, GHH, 2))
    adapter.contributions.update(keys("a1"), keys("a1", "b1"), Contribution(1, GGH, 2))
    assert adapter.decide(2, islands) is None and adapter.switches == []
    adapter.contributions.update(keys("a1", "b1"), keys("a1", "b1", "a2"), Contribution(0, GHH, 4))
    order = adapter.decide(4, islands)
    assert order is not None and order.island == "b" and len(adapter.switches) == 1


def valid(n: int, seed: int, offset: float) -> PlanBatch:
    plans = random_plans(n, DIMS, seed)
    objectives = np.zeros((n, 7))
    objectives[:, 0] = np.arange(n) + offset
    objectives[:, 1] = -np.arange(n) - offset
    return PlanBatch(plans.genomes, objectives + 100.0, np.zeros(n, np.int32))


def report(island: str, seq: int, mix: StrategyMix, front: PlanBatch | None, since: int = 0) -> FrontMessage:
    return FrontMessage("r", island, seq, IslandStatus.RUNNING, mix, IslandProgress(generation=seq), front, True,
                        mix_since=since)


def test_run_state_orders_the_least_credited_island_to_switch_every_k_rounds() -> None:
    """Two islands, K = 2: in round 1 only island b's plans enter the archive (a's are dominated
    copies of nothing: it sends none), in round 2 too; at the end of round 2 the coordinator
    orders a (credit 0) to switch, to a mix other than its own, and says so in `mix_orders`.
    A later report of a with the new mix and its `mix_since` is a step in a's mix_history."""
    spec = ArchiveSpec(ArchiveKind.EPSILON, (1.0,) * 7, (0.0,) * 7)
    state = RunState(StopRule(expected_islands=2), run_seed=9, mix=None, began_at=0.0, archive=spec,
                     adapter=MixAdapter(9, every=2))
    for island in ("a", "b"):
        state.assign(island, 0.0)
        state.island_up(island, 0.0)
    a_mix, b_mix = state.islands["a"].mix, state.islands["b"].mix
    state.accept_report(report("a", 1, a_mix, None), None, 1.0)
    state.accept_report(report("b", 1, b_mix, valid(3, 1, 0.0)), valid(3, 1, 0.0), 1.0)
    assert state.rounds == 1 and state.mix_orders() == ()
    state.accept_report(report("a", 2, a_mix, None), None, 2.0)
    state.accept_report(report("b", 2, b_mix, valid(2, 2, 10.0)), valid(2, 2, 10.0), 2.0)
    assert state.rounds == 2
    (order,) = state.mix_orders()
    assert order.island == "a" and order.mix != a_mix and order.seq == 1 and order.epoch == 0
    assert state.adapter is not None and state.adapter.switches[0]["credits"] == {"0": 0, "1": 5}
    state.accept_report(report("a", 3, order.mix, None, since=7), None, 3.0)
    history = {row["id"]: row["mix_history"] for row in state.islands_summary()}
    assert history["a"] == [{"generation": 0, "mix": str(a_mix)}, {"generation": 7, "mix": str(order.mix)}]
    assert history["b"] == [{"generation": 0, "mix": str(b_mix)}]
    # A checkpoint keeps the adapter: the restored state draws what this one draws next.
    restored = RunState(StopRule(expected_islands=2), 9, None, 0.0, spec, adapter=MixAdapter(9, every=2))
    restored.restore(state.snapshot(5.0), DIMS, 5.0)
    assert restored.mix_orders() == state.mix_orders()
    assert restored.islands["a"].mix_history == state.islands["a"].mix_history
    islands = [(0, "a", order.mix), (1, "b", b_mix)]
    assert restored.adapter is not None
    assert restored.adapter.decide(4, islands) == state.adapter.decide(4, islands)
