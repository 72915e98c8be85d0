"""An island's side of the reproducible island mode (docs/PROTOCOL.md, "Sync mode"): epochs,
and the migrants held by epoch until their epoch's turn, applied in slot order.

Transport-free: the worker feeds it decoded migrants and asks whether an epoch is complete.
In an asynchronous run migrants join the next generation in arrival order; here generation
k x interval + 1 uses exactly the migrants the in-neighbours sent at epoch k, in the order of
the run's starting topology (slot order), whatever order they arrived in.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from common.bus.wire import SyncBreak, TopologyKind
from common.mission.encoding import Genomes

__all__ = ["epoch_of", "is_epoch_end", "EpochMigrants", "IslandSync"]


def epoch_of(generation: int, interval: int) -> int:
    """The epoch a generation belongs to: epoch k covers generations (k-1) x interval + 1 up to
    k x interval (generation 0, the initial population, is epoch 0)."""
    if interval < 1:
        raise ValueError(f"interval must be at least 1, got {interval}")
    return -(-max(generation, 0) // interval)


def is_epoch_end(generation: int, interval: int, max_generations: int) -> bool:
    """Whether an epoch ends with `generation`: a multiple of `interval` after 0, or the last
    generation (which may end a shorter last epoch)."""
    return generation >= max_generations or (generation > 0 and generation % interval == 0)


class EpochMigrants:
    """Migrants received in a sync run, by epoch and sender, until taken.

    members: the run's islands in slot order (the starting topology); senders outside it are
    held too (they only matter once the run is no longer reproducible) and come after the
    members when taken.
    """

    def __init__(self, members: tuple[str, ...]) -> None:
        self._rank = {island: k for k, island in enumerate(members)}
        self._held: dict[int, dict[str, Genomes]] = {}

    def add(self, epoch: int, sender: str, genomes: Genomes) -> None:
        """Hold `genomes` from `sender` for `epoch`; a second message for the same pair (a
        resend) replaces the first, so nothing is applied twice."""
        self._held.setdefault(epoch, {})[sender] = genomes

    def complete(self, epoch: int, senders: tuple[str, ...]) -> bool:
        """Whether every one of `senders` has been heard from for `epoch`."""
        held = self._held.get(epoch, {})
        return all(s in held for s in senders)

    def missing(self, epoch: int, senders: tuple[str, ...]) -> list[str]:
        held = self._held.get(epoch, {})
        return [s for s in senders if s not in held]

    def _ordered(self, batch: dict[str, Genomes]) -> list[Genomes]:
        order = sorted(batch, key=lambda s: (self._rank.get(s, len(self._rank)), s))
        return [batch[s] for s in order if len(batch[s])]

    def take(self, epoch: int) -> list[Genomes]:
        """The non-empty batches of `epoch` in slot order, removed. Batches of earlier epochs (late
        ones) are removed and come first, by epoch then slot."""
        out: list[Genomes] = []
        for e in sorted(k for k in self._held if k <= epoch):
            out += self._ordered(self._held.pop(e))
        return out

    def take_all(self) -> list[Genomes]:
        """Everything held, by epoch then slot, removed (a run that is no longer reproducible)."""
        return self.take(max(self._held, default=0))

    @property
    def epochs_held(self) -> list[int]:
        return sorted(self._held)


@dataclass(slots=True)
class IslandSync:
    """What one island keeps of a sync run: the starting topology it migrates on, its
    in-neighbours, the migrants held, and its first fault (`broken`), after which it waits no
    more and behaves as an asynchronous island."""

    members: tuple[str, ...]
    topology: TopologyKind
    in_neighbours: tuple[str, ...]
    interval: int
    max_generations: int
    migrants: EpochMigrants = field(init=False)
    broken: SyncBreak | None = None
    wait_s: float = 0.0

    def __post_init__(self) -> None:
        self.migrants = EpochMigrants(self.members)

    @property
    def degraded(self) -> bool:
        return self.broken is not None

    def degrade(self, epoch: int, reason: str) -> bool:
        """Record the first fault; whether this call recorded it."""
        if self.broken is not None:
            return False
        self.broken = SyncBreak(epoch, reason[:256])
        return True

    def epoch_of(self, generation: int) -> int:
        return epoch_of(generation, self.interval)
