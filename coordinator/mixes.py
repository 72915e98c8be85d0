"""Slots, strategy mixes and seeds handed to islands (issue 4: distinct mixes, the paper's best
first, then the other 63 in `all_mixes()` order; or one mix for every island)."""
from __future__ import annotations

import numpy as np

from common.search.strategies import StrategyMix, all_mixes
from common.bus.wire import Assignment

__all__ = ["MixBook", "island_seed"]


def island_seed(run_seed: int, slot: int) -> int:
    """The engine seed of the island in `slot`: independent streams from one run seed."""
    return int(np.random.SeedSequence([int(run_seed), int(slot)]).generate_state(1, np.uint64)[0] >> 1)


class MixBook:
    """Which island holds which slot. An island id asking again gets its slot back; a slot
    released by a lost island is the next one handed out (lowest free slot first), so a late
    island takes over the strategy mix of one that died. A lost island that comes back gets its
    old slot again if nobody took it meanwhile, else the lowest free one."""

    def __init__(self, run_seed: int, mix: StrategyMix | None = None) -> None:
        self._run_seed = int(run_seed)
        self._mix = mix
        self._mixes = all_mixes()
        self._by_island: dict[str, Assignment] = {}
        self._former: dict[str, Assignment] = {}
        self._free: set[int] = set()

    def mix_of_slot(self, slot: int) -> StrategyMix:
        return self._mix if self._mix is not None else self._mixes[slot % len(self._mixes)]

    def assign(self, island: str) -> Assignment:
        known = self._by_island.get(island)
        if known is not None:
            return known
        former = self._former.pop(island, None)
        if former is not None and former.slot in self._free:
            self._free.discard(former.slot)
            self._by_island[island] = former
            return former
        taken = {a.slot for a in self._by_island.values()}
        slot = min(self._free) if self._free else len(taken)
        while slot in taken:
            slot += 1
        self._free.discard(slot)
        assignment = Assignment(island, slot, self.mix_of_slot(slot), island_seed(self._run_seed, slot))
        self._by_island[island] = assignment
        return assignment

    def release(self, island: str) -> None:
        """Free `island`'s slot for a newcomer (the slot keeps its mix and seed)."""
        assignment = self._by_island.pop(island, None)
        if assignment is not None:
            self._free.add(assignment.slot)
            self._former[island] = assignment

    def holder(self, slot: int) -> str | None:
        """The island that holds `slot` now, or None."""
        return next((a.island for a in self._by_island.values() if a.slot == slot), None)

    def snapshot(self) -> dict[str, object]:
        """Plain data for a checkpoint: the held and released assignments."""
        def rows(items: dict[str, Assignment]) -> list[list[object]]:
            return [[a.island, a.slot, str(a.mix), a.seed] for a in sorted(items.values(), key=lambda a: a.slot)]

        return {"held": rows(self._by_island), "former": rows(self._former), "free": sorted(self._free)}

    def restore(self, data: dict[str, object]) -> None:
        """Undo `snapshot` (into a fresh book of the same run seed and mix)."""
        def table(rows: object) -> dict[str, Assignment]:
            out: dict[str, Assignment] = {}
            for island, slot, mix, seed in rows:  # type: ignore[union-attr, misc]
                out[str(island)] = Assignment(str(island), int(slot), StrategyMix.parse(str(mix)), int(seed))
            return out

        self._by_island = table(data["held"])
        self._former = table(data["former"])
        self._free = {int(s) for s in data["free"]}  # type: ignore[union-attr]

    def get(self, island: str) -> Assignment | None:
        return self._by_island.get(island)

    @property
    def assignments(self) -> list[Assignment]:
        return sorted(self._by_island.values(), key=lambda a: a.slot)
