"""Adaptive strategy allocation (issue 13; docs/MODEL.md, "Adaptive mixes"), transport-free.

The model is the Borg MOEA's auto-adaptive operator selection (Hadka and Reed, 2013): an
operator is used with a probability proportional to the number of archive members it produced,
plus a floor so that none is ever lost for good. Here the "operators" are the 64 strategy mixes
and the archive is the coordinator's global archive:

  * every plan in the global archive is credited to the island (slot) that contributed it and
    to the mix that island ran then, with the round (sync runs: epoch) it entered; a plan that
    leaves the archive takes its credit with it, and only plans that entered within the last
    `window` rounds count (a sliding window: a mix is judged on what it does now, not on what
    it found in the first generations, when every plan is new);
  * every `every` rounds the island with the least credit (ties: the highest slot, since the
    fixed order puts the weaker mixes last) switches to a mix drawn with probability
    (credit of the mix + floor) / sum over the 64 mixes, its own current mix excluded (a
    switch always changes something). Mixes not in play have credit 0 and keep the floor.
    When that island holds as much credit as any other (late in a run, often none at all),
    nothing tells the mixes apart and nobody switches;
  * a mix is judged on a whole window: an island that switched is not a candidate again until
    `window` rounds later (its new mix has earned credit over a full window by then).

The floor is 0.1 per mix, 6.4 over the 64: Borg's floor of 1 per operator over its six
operators, kept at the same total. A floor of 1 per mix (the first version) outweighed
windows of tens of credited plans, so the draw was close to uniform: on dataset 12 an
island switched 50 times in 300 generations through 33 mixes; without the dwell of a window
the island that had just switched, its new mix judged on a few rounds, was nearly always the
least credited again (dataset 8: 81 switches of 2 islands in 20 s).

The draw uses one generator seeded from the run seed (its own stream, independent of every
island's), and decisions are taken on the merged state of a round or, in a sync run, of an
epoch, so that a sync run makes the same decisions every time.
"""
from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from common.bus.wire import MixOrder
from common.search.strategies import StrategyMix

from coordinator.mixes import fixed_order

__all__ = ["CREDIT_FLOOR", "Contribution", "Contributions", "MixAdapter", "switch_probabilities", "least_credited"]

#: Each mix's share is credit + floor: a mix without credit keeps 0.1 / (total + 6.4).
CREDIT_FLOOR = 0.1
#: The SeedSequence word of the draw's stream (islands use [run seed, slot]).
_ADAPTIVE_STREAM = 13_013


@dataclass(frozen=True, slots=True)
class Contribution:
    """Who brought one plan into the global archive: its slot, the mix it ran, and the round
    (sync runs: epoch) the plan entered."""

    slot: int
    mix: StrategyMix
    step: int


class Contributions:
    """The contributor of every plan in the global archive, by plan key; kept in step with the
    archive by `update` after each merge (the keys before and after it)."""

    def __init__(self) -> None:
        self._by_key: dict[bytes, Contribution] = {}

    def __len__(self) -> int:
        return len(self._by_key)

    def update(self, before: frozenset[bytes], after: frozenset[bytes], contribution: Contribution) -> None:
        """Plans that left take their credit with them; the ones that entered came from `contribution`."""
        for key in before - after:
            self._by_key.pop(key, None)
        for key in after - before:
            self._by_key[key] = contribution

    def credits(self, now: int, window: int) -> tuple[dict[int, int], dict[StrategyMix, int]]:
        """(credit by slot, credit by mix): plans still archived that entered in rounds
        now - window + 1 ... now."""
        by_slot: dict[int, int] = {}
        by_mix: dict[StrategyMix, int] = {}
        for c in self._by_key.values():
            if now - window < c.step <= now:
                by_slot[c.slot] = by_slot.get(c.slot, 0) + 1
                by_mix[c.mix] = by_mix.get(c.mix, 0) + 1
        return by_slot, by_mix

    def keep_only(self, keys: frozenset[bytes]) -> None:
        for key in [k for k in self._by_key if k not in keys]:
            del self._by_key[key]

    def to_plain(self) -> list[list[object]]:
        return [[key, c.slot, str(c.mix), c.step] for key, c in self._by_key.items()]

    def restore(self, rows: Sequence[Sequence[object]]) -> None:
        self._by_key = {bytes(k): Contribution(int(s), StrategyMix.parse(str(m)), int(t))  # type: ignore[call-overload, arg-type]
                        for k, s, m, t in rows}


def switch_probabilities(mix_credits: Mapping[StrategyMix, float], floor: float = CREDIT_FLOOR,
                         exclude: StrategyMix | None = None) -> np.ndarray:
    """(64,) probabilities over `fixed_order()`: (credit + floor) / total, `exclude` at 0."""
    if floor <= 0:
        raise ValueError(f"the floor must be positive (every mix stays possible), got {floor}")
    mixes = fixed_order()
    weights = np.asarray([float(mix_credits.get(m, 0.0)) + floor for m in mixes], dtype=np.float64)
    if exclude is not None:
        weights[mixes.index(exclude)] = 0.0
    return weights / weights.sum()


def least_credited(islands: Sequence[tuple[int, str]], slot_credits: Mapping[int, int]) -> tuple[int, str]:
    """The (slot, island) with the least credit; ties go to the highest slot."""
    if not islands:
        raise ValueError("no island to choose from")
    return min(islands, key=lambda member: (slot_credits.get(member[0], 0), -member[0]))


class MixAdapter:
    """The coordinator's adaptive allocation: contributions, the draw's generator, the orders.

    `decide(step, islands)` is called at the end of every round (sync: merged epoch); when
    `step` is a multiple of `every` it picks the least-credited island, draws its new mix and
    returns the order (also kept in `orders`, the latest per island, which the coordinator
    repeats to the islands). `window`: rounds of credit (default 2 x every).
    """

    def __init__(self, run_seed: int, every: int, window: int | None = None, floor: float = CREDIT_FLOOR) -> None:
        if every < 1:
            raise ValueError(f"adapt_every must be at least 1, got {every}")
        self.every = every
        self.window = window if window is not None else 2 * every
        self.floor = floor
        self._rng = np.random.default_rng(np.random.SeedSequence([int(run_seed), _ADAPTIVE_STREAM]))
        self.contributions = Contributions()
        self.orders: dict[str, MixOrder] = {}
        self.seq = 0
        self.switches: list[dict[str, object]] = []

    def due(self, step: int) -> bool:
        return step > 0 and step % self.every == 0

    def decide(self, step: int, islands: Sequence[tuple[int, str, StrategyMix]], epoch: int = 0) -> MixOrder | None:
        """At the end of round (or epoch) `step`, with the running islands (slot, id, current
        mix): the switch order, or None (not due, no island that has run its mix for a whole
        window, or none of those with less credit than another). `epoch`: a sync run's epoch."""
        if not self.due(step) or not islands:
            return None
        slot_credits, mix_credits = self.contributions.credits(step, self.window)
        switched = self.last_switches()
        candidates = [(s, i) for s, i, _ in islands if step - switched.get(i, -self.window) >= self.window]
        if not candidates:
            return None  # every island's mix is still earning its first window of credit
        slot, island = least_credited(candidates, slot_credits)
        if slot_credits.get(slot, 0) >= max(slot_credits.get(s, 0) for s, _, _ in islands):
            return None  # it holds as much as any island: no evidence against its mix
        current = next(m for s, i, m in islands if (s, i) == (slot, island))
        probabilities = switch_probabilities(mix_credits, self.floor, exclude=current)
        pick = int(self._rng.choice(len(probabilities), p=probabilities))
        mix = fixed_order()[pick]
        self.seq += 1
        order = MixOrder(island, self.seq, epoch, mix)
        self.orders[island] = order
        self.switches.append({
            "step": step, "island": island, "slot": slot, "from": str(current), "to": str(mix),
            "probability": float(probabilities[pick]),
            "credits": {str(s): slot_credits.get(s, 0) for s, _, _ in islands},
        })
        return order

    def last_switches(self) -> dict[str, int]:
        """The step of every island's latest switch."""
        return {str(row["island"]): int(row["step"]) for row in self.switches}  # type: ignore[call-overload]

    def current_mix(self, island: str, assigned: StrategyMix) -> StrategyMix:
        """The mix `island` runs by the coordinator's own orders (not by its reports, which
        arrive when they arrive)."""
        order = self.orders.get(island)
        return order.mix if order is not None else assigned

    def summary(self) -> dict[str, object]:
        """summary.json's `adaptive`."""
        return {"every": self.every, "window": self.window, "floor": self.floor, "switches": list(self.switches)}

    def snapshot(self) -> dict[str, object]:
        return {
            "rng": json.dumps(self._rng.bit_generator.state), "seq": self.seq,
            "orders": [o.to_wire() for o in self.orders.values()], "switches": list(self.switches),
            "contributions": self.contributions.to_plain(),
        }

    def restore(self, data: Mapping[str, object]) -> None:
        self._rng.bit_generator.state = json.loads(str(data["rng"]))
        self.seq = int(data["seq"])  # type: ignore[call-overload]
        self.orders = {}
        for island, seq, epoch, mix in data["orders"]:  # type: ignore[union-attr,misc,attr-defined]
            self.orders[str(island)] = MixOrder(str(island), int(seq), int(epoch), StrategyMix.parse(str(mix)))
        self.switches = [dict(row) for row in data["switches"]]  # type: ignore[union-attr,attr-defined]
        self.contributions.restore(data["contributions"])  # type: ignore[arg-type]
