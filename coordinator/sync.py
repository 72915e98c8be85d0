"""The coordinator's side of the reproducible island mode (docs/PROTOCOL.md, "Sync mode"),
transport-free: island reports held by epoch and handed out per epoch in slot order, the
stopping rule counted in epochs of the global archive, and the record of the first fault.

Why the order matters: the global archive is an epsilon archive whose winner inside a box
depends on the order plans are offered, so merging reports in arrival order makes the final
front depend on timing. Here epoch k is merged only once every starting island has reported
for it (or a bounded wait ran out), its reports offered in slot order, and the stop decision
is taken on the merged state of an epoch, so the same mission, settings, seed and island
count give the same front.

A fault (a wait that ran out, an island lost or joining after the start, a report too late for
its epoch, an early end) is recorded once with its epoch (`broken`); from then on nothing is
held: what is held is merged at once, in epoch then slot order, and later reports are merged
on arrival, as in an asynchronous run, which the run then is.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import cast

from common.bus.wire import SyncBreak
from common.mission.encoding import PlanBatch
from common.search.stall import StallRule
from common.search.strategies import StrategyMix

__all__ = ["ASYNC_REPRODUCIBILITY", "EpochReport", "EpochSync"]

#: summary.json's `reproducibility` of a run without --sync.
ASYNC_REPRODUCIBILITY: dict[str, object] = {
    "mode": "async",
    "reproducible": False,
    "broken_at_epoch": None,
    "reason": "asynchronous island model: migrants and fronts are used in the order they arrive",
}

Member = tuple[int, str]
"""(slot, island id): who a report is from. The slot orders; the id tells a replacement that
took over a lost island's slot from the island that started in it."""


@dataclass(frozen=True, slots=True)
class EpochReport:
    """One island's report for one epoch. final: the island's last report (status finished or
    stopped); finished: it ended at the generation limit; front: its whole front (or None)."""

    slot: int
    island: str
    epoch: int
    final: bool
    finished: bool
    front: PlanBatch | None
    #: The mix the island ran (its report's), credited with what the front brings (adaptive runs).
    mix: StrategyMix | None = None

    @property
    def member(self) -> Member:
        return (self.slot, self.island)


class EpochSync:
    """Which epoch can be merged next, and what the run has decided at each merged epoch.

    `start(members)` once the run starts; `add(report)` per accepted report; `next_epoch(now)`
    gives the next epoch to merge with its reports in slot order (or None), after which the
    caller merges them and calls `epoch_merged`; `take_held()` empties the holding area once the
    run is `degraded`. `word()` is what the islands are told (`EpochMessage` fields).

    stall_epochs: stop after this many merged epochs in a row without progress of the global
    archive (counted once a valid plan exists, like the asynchronous rounds); timeout_s: how
    long an epoch waits for its last reports, counted from its first report or the previous
    epoch's merge, whichever is later; lost_grace_s: how long a starting island's lost token
    is taken for a last report still on its way (an island that ends drops its token just after
    its last report, and the two travel apart) before the loss counts as a fault.
    """

    def __init__(self, stall_epochs: int, timeout_s: float, lost_grace_s: float,
                 progress_word: str = "epsilon-progress") -> None:
        self.stall_epochs = stall_epochs
        self.timeout_s = timeout_s
        self.lost_grace_s = lost_grace_s
        self.progress_word = progress_word
        self.members: tuple[Member, ...] = ()
        self.started = False
        self.closed = 0
        self._stall = StallRule(stall_epochs)
        self.stop_epoch: int | None = None
        self.stop_reason: str | None = None
        self.done = False
        self.broken: SyncBreak | None = None
        self._held: dict[int, dict[Member, EpochReport]] = {}
        self._first_seen: dict[int, float] = {}
        self._closed_at = 0.0
        self._final: dict[Member, int] = {}
        self._finished: set[Member] = set()
        self._lost_at: dict[Member, float] = {}

    @property
    def stalled(self) -> int:
        """Merged epochs in a row without progress of the global archive."""
        return self._stall.stalled

    @stalled.setter
    def stalled(self, value: int) -> None:
        self._stall.stalled = value

    # -- faults --------------------------------------------------------------------------------
    @property
    def degraded(self) -> bool:
        return self.broken is not None

    @property
    def reproducible(self) -> bool:
        return self.broken is None

    def fault(self, epoch: int, reason: str) -> bool:
        """Record a fault at `epoch`; the earliest one is kept. Whether it is the first."""
        first = self.broken is None
        if first or epoch < self.broken.epoch:  # type: ignore[union-attr]
            self.broken = SyncBreak(max(0, epoch), reason[:256])
        return first

    # -- membership ----------------------------------------------------------------------------
    def start(self, members: list[Member], expected: int, now: float) -> None:
        """The run started with `members` (slot, island); fewer than `expected` is a fault."""
        self.members = tuple(sorted(members))
        self.started = True
        self._closed_at = now
        if len(self.members) < expected:
            self.fault(0, f"the run started with {len(self.members)} of {expected} islands")

    def is_member(self, member: Member) -> bool:
        return member in self.members

    def member_lost(self, member: Member, now: float) -> None:
        if member in self.members and member not in self._final:
            self._lost_at.setdefault(member, now)

    def member_back(self, member: Member) -> None:
        self._lost_at.pop(member, None)

    def joined_late(self, member: Member) -> None:
        slot, island = member
        self.fault(self.closed + 1, f"island {island} (slot {slot}) joined after the start")

    # -- reports -------------------------------------------------------------------------------
    def add(self, report: EpochReport, now: float) -> None:
        """Hold a report for its epoch (a newer one from the same island for the same epoch
        replaces it). A report of an epoch already merged, or from an island that did not start
        the run, is a fault (it is still held, and merged with the rest once degraded)."""
        member = report.member
        if member not in self.members:
            self.fault(self.closed + 1, f"a report from {report.island} (slot {report.slot}), not a starting island")
        elif report.epoch <= self.closed:
            self.fault(report.epoch, f"the report of {report.island} for epoch {report.epoch} came after that epoch was merged")
        self._held.setdefault(report.epoch, {})[member] = report
        self._first_seen.setdefault(report.epoch, now)
        if report.final:
            self._final[member] = report.epoch
            self._lost_at.pop(member, None)
            if report.finished:
                self._finished.add(member)

    def running_after(self, epoch: int) -> list[Member]:
        """Starting islands, in slot order, that go on after merged `epoch`: all but those whose
        last report was of `epoch` or an earlier one (known once `epoch` is merged, whatever the
        timing of later reports)."""
        return [m for m in self.members if self._final.get(m, epoch + 1) > epoch]

    def _expected(self, epoch: int) -> list[Member]:
        """Starting islands that report for `epoch`: all but those whose last report came earlier."""
        return [m for m in self.members if self._final.get(m, epoch) >= epoch]

    def _check_losses(self, now: float) -> None:
        for (slot, island), lost_at in sorted(self._lost_at.items()):
            if now - lost_at > self.lost_grace_s:
                self.fault(self.closed + 1, f"island {island} (slot {slot}) lost")

    def next_epoch(self, now: float) -> tuple[int, list[EpochReport]] | None:
        """The next epoch to merge and its reports in slot order, once every starting island
        expected has reported for it; None while it waits (or once degraded or done). A wait past
        `timeout_s`, or a starting island lost past `lost_grace_s`, is a fault."""
        if not self.started or self.degraded or self.done:
            return None
        self._check_losses(now)
        if self.degraded:
            return None
        epoch = self.closed + 1
        held = self._held.get(epoch, {})
        missing = [m for m in self._expected(epoch) if m not in held]
        if not missing:
            if not held:
                return None
            del self._held[epoch]
            self._first_seen.pop(epoch, None)
            return epoch, [held[m] for m in sorted(held)]
        first = self._first_seen.get(epoch)
        if first is not None and now - max(first, self._closed_at) >= self.timeout_s:
            names = ", ".join(f"{island} (slot {slot})" for slot, island in missing)
            self.fault(epoch, f"epoch {epoch} waited {self.timeout_s:g} s for the report of {names}")
        return None

    def epoch_merged(self, epoch: int, progressed: bool, has_valid: bool, now: float) -> None:
        """The caller merged `epoch`'s reports: count the stall and decide whether to stop."""
        self.closed = epoch
        self._closed_at = now
        self._stall.update(epoch, has_valid, progressed)
        if self.members and all(self._final.get(m, epoch + 1) <= epoch for m in self.members):
            self.done = True
            if all(m in self._finished for m in self.members):
                self.stop_reason = "every island reached the generation limit"
            elif self.stop_reason is None:
                self.stop_reason = "every island stopped"
        elif self.stop_epoch is None and self._stall.exhausted:
            self.stop_epoch = epoch
            self.stop_reason = f"global archive without {self.progress_word} for {self.stalled} epochs"

    def take_held(self) -> list[EpochReport]:
        """Every held report, by epoch then slot, removed (a degraded run merges them at once)."""
        out = [self._held[e][m] for e in sorted(self._held) for m in sorted(self._held[e])]
        self._held.clear()
        self._first_seen.clear()
        return out

    @property
    def held(self) -> int:
        return sum(len(v) for v in self._held.values())

    # -- what is said and written --------------------------------------------------------------
    def word(self) -> tuple[int, int | None, str, bool]:
        """(closed, stop_epoch, reason, reproducible): the fields of the `EpochMessage`."""
        return self.closed, self.stop_epoch, self.stop_reason or "", self.reproducible

    def summary(self) -> dict[str, object]:
        """summary.json's `reproducibility` of a sync run."""
        return {
            "mode": "sync",
            "reproducible": self.reproducible,
            "broken_at_epoch": self.broken.epoch if self.broken is not None else None,
            "reason": self.broken.reason if self.broken is not None else None,
            "epochs_merged": self.closed,
        }

    def snapshot(self) -> dict[str, object]:
        """Plain data for a checkpoint (held reports are not kept: a resumed run is degraded)."""
        return {
            "closed": self.closed, "stalled": self.stalled, "stop_epoch": self.stop_epoch,
            "stop_reason": self.stop_reason,
            "broken": None if self.broken is None else [self.broken.epoch, self.broken.reason],
        }

    def restore(self, data: dict[str, object]) -> None:
        self.closed = int(data["closed"])  # type: ignore[call-overload]
        self.stalled = int(data["stalled"])  # type: ignore[call-overload]
        stop_epoch = data.get("stop_epoch")
        self.stop_epoch = None if stop_epoch is None else int(stop_epoch)  # type: ignore[call-overload]
        reason = data.get("stop_reason")
        self.stop_reason = None if reason is None else str(reason)
        broken = data.get("broken")
        if broken is not None:
            epoch, text = cast("tuple[int, str]", broken)  # the checkpoint's own [epoch, reason]
            self.broken = SyncBreak(int(epoch), str(text))
