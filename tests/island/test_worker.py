"""Island pieces that need no network: neighbours, overrides, the bounded inbox."""
from __future__ import annotations

import numpy as np
import pytest

from common.bus.wire import DropCounter, RunSettings, TopologyKind
from island.neighbours import neighbours
from island.worker import IslandOverrides, _Inbox

ISLANDS = ("a", "b", "c", "d")


def test_ring_sends_to_the_next_island_wrapping_around() -> None:
    rng = np.random.default_rng(0)
    assert [neighbours(TopologyKind.RING, ISLANDS, me, rng) for me in ISLANDS] == [["b"], ["c"], ["d"], ["a"]]


def test_full_sends_to_every_other_island() -> None:
    assert neighbours(TopologyKind.FULL, ISLANDS, "b", np.random.default_rng(0)) == ["a", "c", "d"]


def test_random_sends_to_one_other_island_drawn_from_the_generator() -> None:
    draws = [neighbours(TopologyKind.RANDOM, ISLANDS, "a", np.random.default_rng(s))[0] for s in range(200)]
    assert set(draws) == {"b", "c", "d"}
    again = [neighbours(TopologyKind.RANDOM, ISLANDS, "a", np.random.default_rng(s))[0] for s in range(200)]
    assert draws == again


@pytest.mark.parametrize("topology", list(TopologyKind))
def test_alone_or_unknown_means_nobody(topology: TopologyKind) -> None:
    rng = np.random.default_rng(0)
    assert neighbours(topology, ("a",), "a", rng) == []
    assert neighbours(topology, ISLANDS, "z", rng) == []


def test_overrides_replace_only_what_is_given() -> None:
    base = RunSettings(migration_interval=5, migrants=3)
    got = IslandOverrides(migrants=7).apply(base)
    assert (got.migration_interval, got.migrants, got.topology) == (5, 7, TopologyKind.RING)


def test_a_full_inbox_drops_and_counts_overflow() -> None:
    drops = DropCounter()
    inbox = _Inbox(2, drops)
    for k in range(5):
        inbox.put("migrants", f"k{k}", b"x")
    assert [key for _, key, _ in inbox.drain(10)] == ["k0", "k1"]
    assert drops.as_dict() == {"overflow": 3}


def test_an_inbox_wakes_a_waiting_island_at_once() -> None:
    """A sync island waits at an epoch on the inboxes' shared event: every put sets it (even one
    that overflows), so the wait ends when something arrives, not at its next poll."""
    import threading

    wake = threading.Event()
    inbox = _Inbox(1, DropCounter(), wake)
    inbox.put("migrants", "k0", b"x")
    assert wake.is_set()
    wake.clear()
    inbox.put("migrants", "k1", b"y")  # full: dropped, still a wake-up
    assert wake.is_set()


def test_a_sync_run_refuses_an_island_that_would_migrate_otherwise() -> None:
    """Epochs, migrants and topology must be the same on every island of a sync run; the
    coordinator timeout is the island's own business."""
    from island.worker import IslandError, _refuse_migration_overrides

    _refuse_migration_overrides(IslandOverrides(coordinator_timeout_s=3.0))
    with pytest.raises(IslandError, match="migration_interval, topology"):
        _refuse_migration_overrides(IslandOverrides(migration_interval=2, topology=TopologyKind.FULL))


def test_an_island_may_rank_and_restart_its_own_way() -> None:
    """`wrnsga island --constraints cv --restart-after 5` replaces the coordinator's ranking and
    restart setting, and its engine runs with them; unset overrides keep the coordinator's."""
    from common.search.survival import ConstraintRule
    from island.worker import _engine_settings

    coordinator = RunSettings(restart_after=2)
    assert IslandOverrides().apply(coordinator) == coordinator
    mine = IslandOverrides(constraints="cv", restart_after=5).apply(coordinator)
    engine = _engine_settings(mine)
    assert engine.constraints is ConstraintRule.CV and engine.restart_after == 5
    assert _engine_settings(coordinator).constraints is ConstraintRule.COUNT
