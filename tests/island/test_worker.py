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
