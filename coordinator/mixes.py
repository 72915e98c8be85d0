"""Slots, strategy mixes and seeds handed to islands (issue 4: distinct mixes, strongest first
by our strategy study, `fixed_order()`; or one mix for every island)."""
from __future__ import annotations

import numpy as np

from common.search.strategies import StrategyKind, StrategyMix, all_mixes
from common.bus.wire import Assignment

__all__ = ["MixBook", "fixed_order", "island_seed"]

# The order slots take mixes in, from results/study/tables.md (15 datasets x 10 runs, each
# function varied with the other two constant; EXPERIMENTS.md, "Reading"). Rank of each
# strategy per function, 0 = strongest:
#   * DUS: harmonic (the best DUS on datasets 1, 2, 4, 8-11, 13; the paper's choice), geometric
#     (best on 3, 5-7, 12, 14, 15), constant, arithmetic (significantly worse than constant on
#     every one of datasets 1-7: its weight is 0 for the farthest UAV, part of the front is lost).
#   * DGS: harmonic (the paper's choice; best on 12, 13), geometric (best on 6, 10, 11),
#     constant, arithmetic (no valid plan in any run of dataset 10; worse on 6, 12, 13).
#   * NUS: geometric (the paper's choice; best on 4, 5, 8, 11, 13, 14), harmonic (7, 10, 12, 15),
#     arithmetic (3, 6, 9), constant. NUS differences are small (significant only on 3-5, 11, 14).
# Mixes are sorted by: how many of DUS and DGS are arithmetic (those failed outright, so they go
# last whatever else they hold), then the sum of the three ranks, then the NUS rank and the DGS
# rank (so that among equals DUS, the function with by far the largest effect, varies first).
# The paper's best, geometric,harmonic,harmonic (ranks 0, 0, 0), stays first: the study found it
# at least as good as constant on every dataset and significantly better on 11 and 14. Then
# geometric,geometric,harmonic (geometric DUS: the strongest single function on the largest
# datasets, 14 and 15), geometric,harmonic,geometric, harmonic,harmonic,harmonic, ...
_NUS_RANK = {StrategyKind.GEOMETRIC: 0, StrategyKind.HARMONIC: 1, StrategyKind.ARITHMETIC: 2, StrategyKind.CONSTANT: 3}
_DUS_RANK = {StrategyKind.HARMONIC: 0, StrategyKind.GEOMETRIC: 1, StrategyKind.CONSTANT: 2, StrategyKind.ARITHMETIC: 3}
_DGS_RANK = _DUS_RANK


def _strength(mix: StrategyMix) -> tuple[int, int, int, int]:
    arithmetic = (mix.dus is StrategyKind.ARITHMETIC) + (mix.dgs is StrategyKind.ARITHMETIC)
    nus, dus, dgs = _NUS_RANK[mix.nus], _DUS_RANK[mix.dus], _DGS_RANK[mix.dgs]
    return (arithmetic, nus + dus + dgs, nus, dgs)


def fixed_order() -> list[StrategyMix]:
    """The 64 mixes, strongest first by the study (see above); slot k takes `fixed_order()[k]`."""
    return sorted(all_mixes(), key=_strength)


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
        self._mixes = fixed_order()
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
            for island, slot, mix, seed in rows:  # type: ignore[union-attr,misc,attr-defined]
                out[str(island)] = Assignment(str(island), int(slot), StrategyMix.parse(str(mix)), int(seed))
            return out

        self._by_island = table(data["held"])
        self._former = table(data["former"])
        self._free = {int(s) for s in data["free"]}  # type: ignore[union-attr,attr-defined]

    def get(self, island: str) -> Assignment | None:
        return self._by_island.get(island)

    @property
    def assignments(self) -> list[Assignment]:
        return sorted(self._by_island.values(), key=lambda a: a.slot)
