"""Whom an island sends its migrants to, given the coordinator's topology (docs/PROTOCOL.md)."""
from __future__ import annotations

import numpy as np

from common.bus.wire import TopologyKind

__all__ = ["neighbours", "in_neighbours", "sync_targets"]


def neighbours(topology: TopologyKind, islands: tuple[str, ...], me: str, rng: np.random.Generator) -> list[str]:
    """The islands `me` sends to at one migration.

    islands: every island of the run in slot order (the ring's order). Ring: the next one after
    `me`, wrapping around; full: every other island; random: one other island drawn uniformly
    from `rng`. Empty when `me` is alone or not (yet) in the list.
    """
    if me not in islands:
        return []
    others = [i for i in islands if i != me]
    if not others:
        return []
    if topology is TopologyKind.FULL:
        return others
    if topology is TopologyKind.RANDOM:
        return [others[int(rng.integers(len(others)))]]
    position = islands.index(me)
    return [islands[(position + 1) % len(islands)]]


def in_neighbours(topology: TopologyKind, islands: tuple[str, ...], me: str) -> tuple[str, ...]:
    """The islands whose migrants `me` waits for at each epoch of a sync run, in slot order.

    Ring: the one before `me`; full and random: every other island (in sync mode a random
    topology's sender sends to every other island, plans to the one it drew and an empty
    batch to the rest, so that a receiver knows when it has heard from everyone without
    knowing the sender's draw)."""
    if me not in islands or len(islands) < 2:
        return ()
    if topology is TopologyKind.RING:
        position = islands.index(me)
        return (islands[position - 1],)
    return tuple(i for i in islands if i != me)


def sync_targets(topology: TopologyKind, islands: tuple[str, ...], me: str, rng: np.random.Generator) -> list[tuple[str, bool]]:
    """Whom `me` sends to at one epoch of a sync run, each with whether the message carries
    plans (True) or is an empty batch that only says "nothing from me this epoch" (random
    topology); the mirror of `in_neighbours`. The random draw is the asynchronous one
    (`neighbours`), from the same generator, so it is as reproducible as the engine."""
    if topology is TopologyKind.RANDOM:
        drawn = neighbours(topology, islands, me, rng)
        return [(i, i in drawn) for i in islands if i != me] if drawn else []
    return [(i, True) for i in neighbours(topology, islands, me, rng)]
