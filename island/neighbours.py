"""Whom an island sends its migrants to, given the coordinator's topology (docs/PROTOCOL.md)."""
from __future__ import annotations

import numpy as np

from common.bus.wire import TopologyKind

__all__ = ["neighbours"]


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
