"""An island's side of sync mode without a network (island/sync.py, island/neighbours.py): epoch
arithmetic, migrants applied per epoch in slot order, and who waits for whom."""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from samples import random_plans

from common.bus.wire import TopologyKind
from common.mission.encoding import Genomes
from island.neighbours import in_neighbours, neighbours, sync_targets
from island.sync import EpochMigrants, IslandSync, epoch_of, is_epoch_end

ISLANDS = ("s0", "s1", "s2", "s3")


@pytest.mark.parametrize(("generation", "epoch"), [(0, 0), (1, 1), (5, 1), (6, 2), (10, 2), (12, 3)])
def test_epoch_k_covers_the_generations_after_the_previous_epoch_up_to_k_times_the_interval(generation: int, epoch: int) -> None:
    assert epoch_of(generation, 5) == epoch


def test_epochs_end_at_multiples_of_the_interval_and_at_the_last_generation() -> None:
    """Interval 5, 12 generations: epochs end at 5, 10 and 12 (a shorter last epoch), not at 0."""
    assert [g for g in range(0, 13) if is_epoch_end(g, 5, 12)] == [5, 10, 12]
    with pytest.raises(ValueError):
        epoch_of(3, 0)


def batches() -> dict[str, Genomes]:
    return {sender: random_plans(k + 1, seed=k).genomes for k, sender in enumerate(ISLANDS)}


def test_migrants_come_out_in_slot_order_whatever_order_they_arrived_in() -> None:
    """Three senders' batches for epoch 4 arrive in every order; take(4) gives them in the
    members' (slot) order each time, and an empty batch (random topology) adds nothing."""
    plans = batches()
    expected = [plans["s0"].order.tobytes(), plans["s2"].order.tobytes(), plans["s3"].order.tobytes()]
    for order in itertools.permutations(["s3", "s0", "s2", "s1"]):
        held = EpochMigrants(ISLANDS)
        for sender in order:
            held.add(4, sender, plans[sender] if sender != "s1" else plans["s1"].take(slice(0, 0)))
        assert held.complete(4, ("s0", "s1", "s2", "s3"))
        assert [g.order.tobytes() for g in held.take(4)] == expected
        assert held.epochs_held == []


def test_an_epoch_is_complete_only_with_every_in_neighbour_and_later_epochs_wait() -> None:
    plans = batches()
    held = EpochMigrants(ISLANDS)
    held.add(2, "s1", plans["s1"])
    held.add(3, "s0", plans["s0"])  # a neighbour already one epoch ahead
    assert not held.complete(2, ("s0", "s1")) and held.missing(2, ("s0", "s1")) == ["s0"]
    held.add(2, "s0", plans["s0"])
    assert held.complete(2, ("s0", "s1"))
    assert len(held.take(2)) == 2 and held.epochs_held == [3]
    held.add(1, "s2", plans["s2"])  # late: comes first at the next take
    assert [len(g) for g in held.take_all()] == [3, 1]


def test_ring_waits_for_the_island_before_it_and_full_and_random_for_every_other() -> None:
    assert [in_neighbours(TopologyKind.RING, ISLANDS, me) for me in ISLANDS] == [("s3",), ("s0",), ("s1",), ("s2",)]
    assert in_neighbours(TopologyKind.FULL, ISLANDS, "s1") == ("s0", "s2", "s3")
    assert in_neighbours(TopologyKind.RANDOM, ISLANDS, "s1") == ("s0", "s2", "s3")
    assert in_neighbours(TopologyKind.RING, ("s0",), "s0") == ()
    assert in_neighbours(TopologyKind.RING, ISLANDS, "zz") == ()


@pytest.mark.parametrize("topology", list(TopologyKind))
def test_every_island_sends_at_each_epoch_to_exactly_those_that_wait_for_it(topology: TopologyKind) -> None:
    """The mirror of in_neighbours: A sends to B exactly when B waits for A, so no wait is in vain."""
    rng = np.random.default_rng(1)
    sends = {(me, to) for me in ISLANDS for to, _ in sync_targets(topology, ISLANDS, me, rng)}
    waits = {(sender, me) for me in ISLANDS for sender in in_neighbours(topology, ISLANDS, me)}
    assert sends == waits


def test_random_topology_carries_plans_to_the_one_island_the_asynchronous_rule_draws() -> None:
    for seed in range(20):
        targets = sync_targets(TopologyKind.RANDOM, ISLANDS, "s2", np.random.default_rng(seed))
        drawn = neighbours(TopologyKind.RANDOM, ISLANDS, "s2", np.random.default_rng(seed))
        assert [to for to, carries in targets if carries] == drawn
        assert [to for to, _ in targets] == ["s0", "s1", "s3"]


def test_the_first_fault_is_kept() -> None:
    sync = IslandSync(ISLANDS, TopologyKind.RING, ("s3",), 5, 100)
    assert not sync.degraded and sync.epoch_of(11) == 3
    assert sync.degrade(3, "no migrants from s3")
    assert not sync.degrade(4, "again")
    assert sync.broken is not None and (sync.broken.epoch, sync.broken.reason) == (3, "no migrants from s3")
