"""The coordinator's run state, transport-free: islands, the global front, rounds, the stopping
rule (docs/PROTOCOL.md, "The run", steps 5 and 6). Plain data, ready to be checkpointed.

A *round* ends when every active island (token present, status running, reported within
`stale_after_s`) has reported since the previous round ended. Asynchronous islands report only
when their archive changed, and a heartbeat otherwise (`island.reporting`), so one report may
cover several report intervals (ticks); a round that stalls adds the ticks it covered (the
fewest any island's reports in it covered, at least 1) to `stalled_rounds`, which so keeps
counting report intervals as when every island reported at every one. A gap in an island's
report `seq` numbers counts its reports as lost (`lost_reports`; drops of bad reports are
counted apart, as drops). The global front is an archive
of the run's kind (`common.search.plan_archive`: epsilon boxes by default, or the paper's full
non-dominated set; an epsilon archive widens past the run's `archive_max_plans` as an island's
does, its widenings counted in rounds); a round without progress (epsilon: no plan entered a new box; full: no plan
entered) is a stalled round, and the run stops when it has stalled for `stall_rounds`
consecutive rounds (counted only once a valid plan exists, as the engine's own rule), when every
island has finished or stopped, or at the time limit.

In a sync run (`sync`, `coordinator.sync.EpochSync`) the service merges fronts per epoch in slot
order instead of on arrival, and the run stops when the epochs say so (the stall counted in
epochs, or every island at its last epoch); the rules above take over once a fault has made
the run asynchronous.
"""
from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from common.mission.encoding import PlanBatch
from common.reports.outputs import RunningHypervolume, history_document
from common.search.bounds import field_problems
from common.search.pareto import merge_fronts, plan_keys
from common.search.survival import ConstraintRule
from common.search.plan_archive import ArchiveKind, ArchiveLog, ArchiveSpec, PlanArchive, Widening
from common.search.stall import StallRule
from common.search.strategies import StrategyMix
from common.search.strategies import StrategyMix as _Mix
from common.bus.wire import Assignment, Dims, FrontMessage, MixOrder, IslandProgress, IslandStatus, pack_plans, unpack_plans, unpack_progress

from coordinator.adaptive import Contribution, MixAdapter
from coordinator.mixes import MixBook
from coordinator.sync import EpochSync

__all__ = ["StopRule", "IslandState", "IslandRecord", "RunHistory", "RunState"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class StopRule:
    """expected_islands: start the rule once this many have joined, or after `grace_s` with at
    least one; join_timeout_s: give up when no island joined at all by then; time_limit_s:
    seconds of search, counted from that start (island start-up is not counted);
    stall_rounds: stop after this many consecutive rounds without progress of the global archive."""

    expected_islands: int = 2
    stall_rounds: int = 10
    time_limit_s: float | None = None
    grace_s: float = 30.0
    join_timeout_s: float = 120.0
    stale_after_s: float = 30.0
    #: After a resume, islands have this long to show their tokens again before "no island
    #: left running" may stop the run.
    resume_grace_s: float = 10.0
    #: An island that ends drops its token right after its last report, and the two travel
    #: apart (liveliness and data), so the token's loss may be seen first: for this long after
    #: a loss, "no island left running" waits for the last report (it makes the island finished).
    last_report_grace_s: float = 2.0

    #: What the operator sets on the command line (the rest is derived or internal).
    OPERATOR_OPTIONS = ("expected_islands", "stall_rounds", "time_limit_s", "grace_s")

    def __post_init__(self) -> None:
        problems = field_problems(self)  # common/search/bounds.py, as the command line checks
        if problems:
            raise ValueError("; ".join(problems))

    def operator_options(self) -> dict[str, object]:
        return {name: getattr(self, name) for name in self.OPERATOR_OPTIONS}


class IslandState(str, Enum):
    JOINING = "joining"  # assigned, token not seen yet
    RUNNING = "running"
    FINISHED = "finished"
    STOPPED = "stopped"
    LOST = "lost"  # token gone while running

    @property
    def terminal(self) -> bool:
        return self in (IslandState.FINISHED, IslandState.STOPPED, IslandState.LOST)


@dataclass(slots=True)
class IslandRecord:
    id: str
    slot: int
    mix: StrategyMix
    state: IslandState = IslandState.JOINING
    alive: bool = False
    progress: IslandProgress = field(default_factory=IslandProgress)
    last_seq: int = 0
    last_report_at: float | None = None
    reports: int = 0
    fronts: int = 0
    plans_received: int = 0
    joined_at: float | None = None
    lost_at: float | None = None
    #: Reports that never arrived: gaps in `seq`.
    lost_reports: int = 0
    #: Report ticks this island's reports covered since the round in progress began.
    round_ticks: int = 0
    #: (first generation bred with the mix, mix), as the island's reports say; the start first.
    mix_history: list[tuple[int, StrategyMix]] = field(default_factory=list)

    def note_mix(self, mix: StrategyMix, since: int) -> None:
        """The mix a report says the island runs, and since which generation."""
        self.mix = mix
        last = self.mix_history[-1] if self.mix_history else None
        if last is None or since > last[0]:
            if last is None or last[1] != mix:
                self.mix_history.append((since, mix))
        elif since == last[0] and last[1] != mix:  # the island knows better (a coordinator restarted)
            self.mix_history[-1] = (since, mix)

    def as_summary(self) -> dict[str, object]:
        """The island's entry in summary.json `islands`."""
        p = self.progress
        return {
            "id": self.id,
            "slot": self.slot,
            "mix": str(self.mix),
            "generations": p.generation + 1 if self.reports else 0,
            "evaluations": p.evaluations,
            "migrants_sent": p.migrants_sent,
            "migrants_received": p.migrants_received,
            "front_size": p.front_size,
            "status": self.state.value,
            "first_valid_generation": p.first_valid_generation,
            "reports": self.reports,
            "lost_reports": self.lost_reports,
            "fronts_received": self.fronts,
            "messages_sent": p.messages_sent,
            "bytes_sent": p.bytes_sent,
            "busy_s": p.busy_s,
            "messaging_s": p.messaging_s,
            "messaging_share": p.messaging_s / p.busy_s if p.busy_s > 0 else 0.0,
            "busy_cpu_s": p.busy_cpu_s,
            "messaging_cpu_s": p.messaging_cpu_s,
            "messaging_cpu_share": p.messaging_cpu_s / p.busy_cpu_s if p.busy_cpu_s > 0 else 0.0,
            "dropped_messages": dict(p.dropped),
            "sync_wait_s": p.sync_wait_s,
        }

    def history_summary(self) -> list[dict[str, object]]:
        """summary.json's `mix_history` of an adaptive run: [{generation, mix}, ...]."""
        return [{"generation": g, "mix": str(m)} for g, m in self.mix_history]


MAX_HISTORY_ROWS = 5000


class RunHistory:
    """history.json's rows of a coordinated run (`common.reports.outputs.history_document`): one per
    island report (its generation, front size, valid plans, evaluations) and one `"global"` row
    per round (the global front's size at the most generations any island has reported), with
    an APPROXIMATE hypervolume of the global front every `hv_every_rounds` rounds and at the
    end. Island rows carry no hypervolume: the coordinator sees only their fronts' deltas."""

    def __init__(self, hv_every_rounds: int = 5, max_rows: int = MAX_HISTORY_ROWS) -> None:
        self.hv_every_rounds = hv_every_rounds
        self.max_rows = max_rows
        self.rows: list[dict[str, object]] = []
        self._global_hv = RunningHypervolume()
        self.archive_log = ArchiveLog()

    def _append(self, row: dict[str, object]) -> None:
        """Keep memory bounded on long runs: past `max_rows`, every other row is dropped (the
        curves keep their shape at half the resolution); the latest row always stays."""
        self.rows.append(row)
        if len(self.rows) > self.max_rows:
            last = len(self.rows) - 1
            self.rows = [r for i, r in enumerate(self.rows) if i % 2 == 0 or i == last]

    def island_report(self, island: str, progress: IslandProgress) -> None:
        self._append({"generation": progress.generation, "island": island, "front_size": progress.front_size,
                      "valid_plans": progress.valid_plans, "evaluations": progress.evaluations,
                      "hypervolume": None})

    def round_ended(self, rounds: int, front: PlanBatch | None, generation: int, final: bool = False,
                    evaluations: int = 0, changed: bool = False) -> None:
        if changed and front is not None and bool((front.violations == 0).all()):
            self.archive_log.record(rounds, evaluations, front.objectives, [bytes(k) for k in plan_keys(front.genomes)])
        measure = final or rounds % self.hv_every_rounds == 0
        size = len(front) if front is not None else 0
        hv = None
        if measure:
            hv = self._global_hv.measure(front.objectives[front.violations == 0]) if front is not None else 0.0
        row: dict[str, object] = {"generation": generation, "island": "global", "round": rounds, "front_size": size,
                                  "valid_plans": int((front.violations == 0).sum()) if front is not None else 0,
                                  "hypervolume": hv}
        if final:
            row["final"] = True
        self._append(row)

    def document(self) -> dict[str, object]:
        return history_document(self.rows, self.hv_every_rounds, "rounds (global rows only)",
                                archive_log=self.archive_log.document())


def _key_set(batch: PlanBatch | None) -> frozenset[bytes]:
    if batch is None or len(batch) == 0:
        return frozenset()
    return frozenset(bytes(k) for k in plan_keys(batch.genomes))


class RunState:
    """Everything the coordinator knows about a run; every method takes `now` (monotonic s)."""

    def __init__(self, rule: StopRule, run_seed: int, mix: StrategyMix | None, began_at: float,
                 archive: ArchiveSpec | None = None, sync: EpochSync | None = None,
                 adapter: MixAdapter | None = None, report_interval: int = 1,
                 archive_max_plans: int = 0, constraints: ConstraintRule = ConstraintRule.COUNT) -> None:
        self.rule = rule
        #: How invalid plans rank (RunSettings.constraints): the global front of a run without a
        #: valid plan holds the least-violating plans by this rule, as each island's does.
        self.constraints = ConstraintRule(constraints)
        #: Generations between an island's report ticks (RunSettings.report_interval).
        self.report_interval = report_interval
        self.archive_spec = archive or ArchiveSpec.full()
        #: The global archive's cap: it widens its boxes past it, as every island's does.
        self.archive_max_plans = archive_max_plans
        #: The global archive once it holds valid plans (`front` is its front then; before,
        #: `front` holds the least-violating plans received).
        self._archive = PlanArchive(self.archive_spec, archive_max_plans)
        self.book = MixBook(run_seed, mix)
        self.islands: dict[str, IslandRecord] = {}
        self.front: PlanBatch | None = None
        self.began_at = began_at
        self.started_at: float | None = None
        self.rounds = 0
        self._stall = StallRule(rule.stall_rounds)
        self.topology_epoch = 0
        self._front_keys: frozenset[bytes] = frozenset()
        self._pending: set[str] = set()
        self._round_reports = 0
        self._round_changed = False
        self._round_archive_changed = False
        self.resumed_at: float | None = None
        #: Counts the changes of the global front (a checkpoint is due when it moved).
        self.front_version = 0
        #: Counts the merges that were progress (epsilon: a new box; full: a plan entered).
        self.progress_version = 0
        self.history = RunHistory()
        #: The epochs of a sync run (None: asynchronous).
        self.sync = sync
        #: Adaptive strategy allocation (None: fixed mixes).
        self.adapter = adapter
        #: Counts the mix orders given (the coordinator tells the islands at once when it moved).
        self.orders_version = 0
        #: Islands whose token went without a last report yet: lost only once the report is
        #: `last_report_grace_s` late (a finishing island's token often goes first).
        self._unconfirmed_losses: set[str] = set()

    @property
    def stalled_rounds(self) -> int:
        """Consecutive rounds (in report intervals) without progress of the global archive."""
        return self._stall.stalled

    @stalled_rounds.setter
    def stalled_rounds(self, value: int) -> None:
        self._stall.stalled = value

    @property
    def _epsilon(self) -> bool:
        return self.archive_spec.kind is ArchiveKind.EPSILON

    # -- checkpoints ---------------------------------------------------------------------------
    def snapshot(self, now: float) -> dict[str, object]:
        """Plain, msgpack-able data: islands, the global front, rounds, slots. Times are kept
        as ages (seconds before `now`), since monotonic clocks differ between processes."""
        islands = [
            {
                "id": r.id, "slot": r.slot, "mix": str(r.mix), "state": r.state.value, "progress": r.progress.to_wire(),
                "last_seq": r.last_seq, "reports": r.reports, "fronts": r.fronts, "plans_received": r.plans_received,
                "lost_reports": r.lost_reports,
                "mix_history": [[g, str(m)] for g, m in r.mix_history],
            }
            for r in sorted(self.islands.values(), key=lambda r: r.slot)
        ]
        return {
            "islands": islands,
            "front": pack_plans(self.front) if self.front is not None else None,
            "rounds": self.rounds,
            "stalled_rounds": self.stalled_rounds,
            "topology_epoch": self.topology_epoch,
            "age_s": now - self.began_at,
            "search_s": None if self.started_at is None else now - self.started_at,
            "book": self.book.snapshot(),
            "history": self.history.rows,
            "archive_log": self.history.archive_log.to_plain(),
            "archive_widenings": [w.as_summary() for w in self._archive.widenings],
            **({"sync": self.sync.snapshot()} if self.sync is not None else {}),
            **({"adaptive": self.adapter.snapshot()} if self.adapter is not None else {}),
        }

    def restore(self, data: dict[str, object], dims: Dims, now: float) -> None:
        """Undo `snapshot` into a fresh state (same rule, seed and mix). Islands that were
        running are `lost` until their tokens show again (they kept running, or they did not);
        the stopping rule gives them `resume_grace_s`. The front is checked as a received one."""
        self.islands = {}
        for row in data["islands"]:  # type: ignore[union-attr,attr-defined]
            state = IslandState(row["state"])
            record = IslandRecord(
                str(row["id"]), int(row["slot"]), _Mix.parse(str(row["mix"])),
                IslandState.LOST if not state.terminal else state,
                progress=unpack_progress(row["progress"]), last_seq=int(row["last_seq"]), reports=int(row["reports"]),
                fronts=int(row["fronts"]), plans_received=int(row["plans_received"]),
                lost_reports=int(row.get("lost_reports", 0)),  # absent from checkpoints of earlier versions
                last_report_at=now, lost_at=now if not state.terminal else None,
                mix_history=[(int(g), _Mix.parse(str(m))) for g, m in row.get("mix_history") or ()],
            )
            self.islands[record.id] = record
        front = data["front"]
        self.front = unpack_plans(front, dims, "checkpoint.front") if front is not None else None
        self._archive = PlanArchive(self.archive_spec, self.archive_max_plans)
        widenings = [Widening.from_summary(w) for w in data.get("archive_widenings") or ()]  # type: ignore[attr-defined]
        if self.front_is_valid:
            assert self.front is not None
            self._archive.restore(self.front, widenings)  # full: re-entered in their order
            self.front = self._archive.front()
        self._front_keys = _key_set(self.front)
        self.rounds = int(data["rounds"])  # type: ignore[call-overload]
        self.stalled_rounds = int(data["stalled_rounds"])  # type: ignore[call-overload]
        self.topology_epoch = int(data["topology_epoch"]) + 1  # type: ignore[call-overload]
        self.began_at = now - float(data["age_s"])  # type: ignore[arg-type]
        search_s = data["search_s"]
        self.started_at = None if search_s is None else now - float(search_s)  # type: ignore[arg-type]
        self.book.restore(data["book"])  # type: ignore[arg-type]
        self.history.rows = [dict(row) for row in data.get("history") or ()]  # type: ignore[union-attr,attr-defined]
        if data.get("archive_log") is not None:  # absent from checkpoints of earlier versions
            self.history.archive_log = ArchiveLog.from_plain(data["archive_log"])  # type: ignore[arg-type]
        if self.sync is not None and isinstance(data.get("sync"), dict):
            self.sync.restore(data["sync"])  # type: ignore[arg-type]
        if self.adapter is not None and isinstance(data.get("adaptive"), dict):
            self.adapter.restore(data["adaptive"])  # type: ignore[arg-type]
            self.adapter.contributions.keep_only(self._front_keys)
        self._pending = set()
        self._round_reports = 0
        self._round_changed = False
        self._round_archive_changed = False
        self.resumed_at = now
        log.info("event=state_restored islands=%d front=%d rounds=%d", len(self.islands),
                 len(self.front) if self.front is not None else 0, self.rounds)

    # -- membership ----------------------------------------------------------------------------
    def assign(self, island: str, now: float) -> Assignment:
        """The island's assignment (the same one again for a known id)."""
        assignment = self.book.assign(island)
        record = self.islands.get(island)
        if record is None:
            self.islands[island] = IslandRecord(island, assignment.slot, assignment.mix,
                                                mix_history=[(0, assignment.mix)])
            log.info("event=island_assigned island=%s slot=%d mix=%s", island, assignment.slot, assignment.mix)
        elif record.slot != assignment.slot:  # lost, back under its id (an adaptive island's mix may differ)
            record.slot, record.mix = assignment.slot, assignment.mix
            log.info("event=island_reassigned island=%s slot=%d mix=%s", island, assignment.slot, assignment.mix)
        return assignment

    def island_up(self, island: str, now: float) -> bool:
        """A token appeared; returns whether membership changed (a known island only)."""
        record = self.islands.get(island)
        if record is None or record.alive:
            return False
        record.alive = True
        if self.sync is not None and self.sync.started:
            member = (record.slot, record.id)
            if self.sync.is_member(member):
                self.sync.member_back(member)
            else:
                self.sync.joined_late(member)
        if record.state is IslandState.LOST:
            self._reclaim(record)
        if record.state in (IslandState.JOINING, IslandState.LOST):
            record.state = IslandState.RUNNING
            record.joined_at = record.joined_at or now
        self.topology_epoch += 1
        log.info("event=island_up island=%s slot=%d", island, record.slot)
        self._update_start(now)
        return True

    def island_down(self, island: str, now: float) -> bool:
        record = self.islands.get(island)
        if record is None or not record.alive:
            return False
        record.alive = False
        record.lost_at = now
        if self.sync is not None and self.sync.started:
            self.sync.member_lost((record.slot, record.id), now)
        if not record.state.terminal:
            record.state = IslandState.LOST
            self.book.release(island)  # a late island takes over its slot and mix
            self._unconfirmed_losses.add(island)
            log.info("event=island_token_gone island=%s slot=%d generation=%d", island, record.slot,
                     record.progress.generation)
        self.topology_epoch += 1
        self._pending.discard(island)
        self._check_round(now)
        return True

    def _confirm_losses(self, now: float) -> None:
        """Warn of the islands whose token went and whose last report is now overdue."""
        for island in sorted(self._unconfirmed_losses):
            record = self.islands[island]
            if record.state is not IslandState.LOST:  # its last report came, or it is back
                self._unconfirmed_losses.discard(island)
            elif record.lost_at is not None and now - record.lost_at >= self.rule.last_report_grace_s:
                self._unconfirmed_losses.discard(island)
                log.warning("event=island_lost island=%s slot=%d generation=%d fronts=%d", island, record.slot,
                            record.progress.generation, record.fronts)

    def _reclaim(self, record: IslandRecord) -> None:
        """A lost island is back (a network blip, a token that came back by itself): it keeps
        searching with its mix; it gets its slot back unless a newcomer took it meanwhile."""
        holder = self.book.holder(record.slot)
        if holder is None or holder == record.id:
            self.book.assign(record.id)
        else:
            log.warning("event=slot_shared island=%s slot=%d holder=%s", record.id, record.slot, holder)

    def topology(self) -> tuple[str, ...]:
        """Islands to migrate between, in slot order: token present and not done."""
        members = [r for r in self.islands.values() if r.alive and not r.state.terminal]
        return tuple(r.id for r in sorted(members, key=lambda r: r.slot))

    def _active(self, now: float) -> set[str]:
        return {
            r.id
            for r in self.islands.values()
            if r.alive
            and r.state is IslandState.RUNNING
            and (r.last_report_at is None or now - r.last_report_at <= self.rule.stale_after_s)
        }

    # -- reports -------------------------------------------------------------------------------
    def is_new_report(self, message: FrontMessage) -> bool:
        """Whether `accept_report` would take this report (its `seq` is above the last one seen)."""
        record = self.islands.get(message.sender)
        return record is None or message.seq > record.last_seq

    def accept_report(self, message: FrontMessage, front: PlanBatch | None, now: float) -> bool:
        """Record an island's report; `front` (already checked) is merged into the global front.
        Returns whether the global front changed. A report of an unknown island registers it
        with the mix it reports (a coordinator that restarted, islands that kept running)."""
        record = self.islands.get(message.sender)
        known = record is not None  # reports before this coordinator knew the island are not its losses
        if record is None:
            self.assign(message.sender, now)
            record = self.islands[message.sender]
            record.mix = message.mix
        if message.seq <= record.last_seq:
            return False
        if known:
            self._count_lost(record, message.seq)
        record.round_ticks += self._ticks_covered(record, message.progress.generation)
        record.note_mix(message.mix, message.mix_since)
        record.last_seq = message.seq
        record.progress = message.progress
        record.last_report_at = now
        record.reports += 1
        self.history.island_report(record.id, message.progress)
        if message.status is IslandStatus.FINISHED:
            record.state = IslandState.FINISHED
        elif message.status is IslandStatus.STOPPED:
            record.state = IslandState.STOPPED
        elif record.state in (IslandState.JOINING, IslandState.LOST):
            record.state = IslandState.RUNNING
        changed = False
        if front is not None:
            record.fronts += 1
            record.plans_received += len(front)
            changed = self.merge(front, (record.slot, message.mix))
        self._pending.discard(message.sender)
        self._round_reports += 1
        self._update_start(now)
        self._check_round(now)
        return changed

    def skip_report(self, message: FrontMessage) -> None:
        """A report that arrived but was dropped (bad plans, a mismatch): counted as a drop by
        the caller, so its `seq` must not count as lost when the next report comes."""
        record = self.islands.get(message.sender)
        if record is not None and message.seq > record.last_seq:
            self._count_lost(record, message.seq)
            record.last_seq = message.seq

    def _count_lost(self, record: IslandRecord, seq: int) -> None:
        lost = seq - record.last_seq - 1
        if lost <= 0:
            return
        if record.lost_reports == 0:
            log.warning("event=reports_lost island=%s after_seq=%d lost=%d", record.id, record.last_seq, lost)
        else:
            log.info("event=reports_lost island=%s after_seq=%d lost=%d", record.id, record.last_seq, lost)
        record.lost_reports += lost

    @property
    def lost_reports(self) -> int:
        """Reports the islands sent that never arrived (gaps in their `seq`), all islands."""
        return sum(r.lost_reports for r in self.islands.values())

    def _ticks_covered(self, record: IslandRecord, generation: int) -> int:
        """Report ticks from the island's previous report to this one (1 for its first, and in
        sync runs, whose rounds are epochs)."""
        if not record.reports or self.sync is not None:
            return 1
        interval = self.report_interval
        return max(1, generation // interval - record.progress.generation // interval)

    def entering(self, batch: PlanBatch) -> PlanBatch:
        """The plans of `batch` that would enter the global front by their (claimed) figures:
        keys not in it, and not weakly dominated by it (an equal objective vector counts once)."""
        current = self.front
        if current is None or len(current) == 0 or len(batch) == 0:
            return batch
        fresh = np.asarray([i for i, k in enumerate(plan_keys(batch.genomes)) if bytes(k) not in self._front_keys], dtype=np.int64)
        candidates = batch.take(fresh)
        if len(candidates) == 0:
            return candidates
        if self.front_is_valid:
            candidates = candidates.take(np.flatnonzero(candidates.violations == 0))
            return candidates.take(np.flatnonzero(self._archive.would_enter(candidates)))
        if self.constraints is ConstraintRule.CV:
            return candidates.take(np.flatnonzero(candidates.cv <= current.cv.min()))
        return candidates.take(np.flatnonzero(candidates.violations <= current.violations.min()))

    def merge(self, batch: PlanBatch, contributor: tuple[int, StrategyMix] | None = None, step: int | None = None) -> bool:
        """Merge plans into the global non-dominated set; whether any plan entered it. An adaptive
        run credits the plans that entered to `contributor` (slot, mix it ran) at round (sync:
        epoch) `step` (default: the round in progress)."""
        if len(batch) == 0:
            return False
        before = self._front_keys
        changed = self._merge(batch)
        if self.adapter is not None and contributor is not None and self._front_keys != before:
            slot, mix = contributor
            self.adapter.contributions.update(before, self._front_keys,
                                              Contribution(slot, mix, self.rounds + 1 if step is None else step))
        return changed

    def _merge(self, batch: PlanBatch) -> bool:
        if self._epsilon:
            valid = batch.take(np.flatnonzero(batch.violations == 0))
            if len(valid) or self.front_is_valid:
                return self._merge_epsilon(valid)
        elif self.front_is_valid and bool((batch.violations == 0).all()):
            return self._merge_valid(batch)
        base = self.front if self.front is not None else batch.take(slice(0, 0))
        merged = merge_fronts(base, batch, one_per_objective_vector=True, rule=self.constraints)
        keys = _key_set(merged)
        changed = keys != self._front_keys
        self.front, self._front_keys = merged, keys
        if not self._epsilon and self.front_is_valid:
            # The full archive takes over from this front, in its order (no widening: full).
            self._archive = PlanArchive(self.archive_spec, self.archive_max_plans)
            self._archive.restore(merged)
        if changed:
            self._round_changed = True
            self.front_version += 1
            self.progress_version += 1
        return changed

    def _merge_epsilon(self, valid: PlanBatch) -> bool:
        """Valid plans into the global epsilon archive; a round counts as progress when a
        plan entered a new box (docs/MODEL.md). Returns whether the front changed."""
        change = self._archive.offer(valid, self.rounds + 1)
        if not change.entered and self.front_is_valid:
            return False
        self.front = self._archive.front()
        self._front_keys = _key_set(self.front)
        self._round_archive_changed = True
        self.front_version += 1
        if change.progress:
            self._round_changed = True
            self.progress_version += 1
        return True

    def _merge_valid(self, batch: PlanBatch) -> bool:
        """The common case, incrementally: valid plans into a valid front. Only the newcomers
        are compared with the front (O(front x newcomers)), and only the keys of plans that
        enter or leave are computed; the result equals `merge_fronts` with one plan per
        objective vector (an equal vector never displaces the incumbent)."""
        change = self._archive.offer(batch, self.rounds + 1)
        if not change.entered:
            return False
        self.front = self._archive.front()
        self._front_keys = (self._front_keys - _key_set(change.leaving)) | _key_set(change.entering)
        self._round_changed = True
        self.front_version += 1
        self.progress_version += 1
        return True

    def archive_summary(self, names: Sequence[str]) -> dict[str, object]:
        """summary.json's `archive` for the global archive (its widenings by round)."""
        return self._archive.as_summary(names)

    @property
    def front_is_valid(self) -> bool:
        return self.front is not None and len(self.front) > 0 and bool((self.front.violations == 0).all())

    # -- rounds and the stopping rule ----------------------------------------------------------
    def _update_start(self, now: float) -> None:
        if self.started_at is not None:
            return
        joined = sum(1 for r in self.islands.values() if r.state is not IslandState.JOINING)
        if joined >= self.rule.expected_islands or (joined >= 1 and now - self.began_at >= self.rule.grace_s):
            self.started_at = now
            if self.sync is not None:
                # The islands of the first `started` topology: the ones the epochs wait for.
                members = [(r.slot, r.id) for r in self.islands.values() if r.alive and not r.state.terminal]
                self.sync.start(members, self.rule.expected_islands, now)
            self._pending = self._active(now)
            self._round_reports = 0
            self._round_changed = False
            self._round_archive_changed = False
            log.info("event=run_started islands=%d", joined)

    def _check_round(self, now: float) -> None:
        if self.started_at is None:
            return
        self._pending &= self._active(now)
        if self._pending or self._round_reports == 0:
            return
        self.rounds += 1
        self.history.round_ended(self.rounds, self.front, self.latest_generation, evaluations=self.total_evaluations,
                                 changed=self._round_changed or self._round_archive_changed)
        covered = [r.round_ticks for r in self.islands.values() if r.round_ticks > 0]
        for record in self.islands.values():
            record.round_ticks = 0
        self._stall.update(self.rounds, self.front_is_valid, self._round_changed, max(1, min(covered, default=1)))
        self._round_changed = False
        self._round_archive_changed = False
        self._round_reports = 0
        self._pending = self._active(now)
        if self.adapter is not None and (self.sync is None or self.sync.degraded):
            # A sync run decides on epochs (`adapt_epoch`) until a fault makes it asynchronous.
            running = [r for r in self.islands.values() if r.alive and not r.state.terminal]
            self._adapt(self.rounds, [(r.slot, r.id) for r in sorted(running, key=lambda r: r.slot)], 0)

    def adapt_epoch(self, epoch: int) -> None:
        """A sync run's decision after merging `epoch`, from what that merge settled only: the
        starting islands whose last report is not of an earlier epoch (reports of later epochs
        may or may not have arrived, so they do not count), with the mixes the coordinator
        ordered (not the ones reported)."""
        sync = self.sync
        if self.adapter is None or sync is None or sync.done or sync.stop_epoch is not None:
            return
        self._adapt(epoch, sync.running_after(epoch), epoch)

    def _adapt(self, step: int, members: list[tuple[int, str]], epoch: int) -> None:
        assert self.adapter is not None
        islands = [(slot, island, self.adapter.current_mix(island, self.book.mix_of_slot(slot))) for slot, island in members]
        order = self.adapter.decide(step, islands, epoch)
        if order is not None:
            self.orders_version += 1
            log.info("event=mix_switch_ordered island=%s step=%d mix=%s seq=%d", order.island, step, order.mix, order.seq)

    def mix_orders(self) -> tuple[MixOrder, ...]:
        """The latest mix order of every island that has one, oldest order first."""
        if self.adapter is None:
            return ()
        return tuple(sorted(self.adapter.orders.values(), key=lambda o: o.seq))

    def stop_reason(self, now: float) -> str | None:
        """Why the run should stop now, or None to go on."""
        rule = self.rule
        self._update_start(now)
        self._check_round(now)
        self._confirm_losses(now)
        if rule.time_limit_s is not None and self.started_at is not None and now - self.started_at >= rule.time_limit_s:
            return "time limit"
        if self.started_at is None:
            if not self.islands and now - self.began_at >= rule.join_timeout_s:
                return "no island joined"
            return None
        sync = self.sync
        if sync is not None:
            if sync.done or (sync.degraded and sync.stop_epoch is not None):
                return sync.stop_reason
            if not sync.degraded:
                return None  # the epochs decide (`EpochSync.epoch_merged`)
        if self._stall.exhausted:
            what = "epsilon-progress" if self._epsilon else "change"
            return f"global archive without {what} for {self.stalled_rounds} rounds"
        records = list(self.islands.values())
        if self.resumed_at is not None and now - self.resumed_at < rule.resume_grace_s:
            return None
        if records and all(r.state.terminal for r in records):
            if any(r.state is IslandState.LOST and r.lost_at is not None and now - r.lost_at < rule.last_report_grace_s
                   for r in records):
                return None
            if all(r.state is IslandState.FINISHED for r in records):
                return "every island reached the generation limit"
            return "no island left running"
        return None

    # -- results -------------------------------------------------------------------------------
    @property
    def total_evaluations(self) -> int:
        """The evaluations every island has reported so far, summed."""
        return sum(int(r.progress.evaluations) for r in self.islands.values() if r.reports)

    @property
    def latest_generation(self) -> int:
        """The most generations any island has reported (0 before any report)."""
        return max((r.progress.generation for r in self.islands.values() if r.reports), default=0)

    def finish_history(self) -> dict[str, object]:
        """history.json of the run, once it has stopped: the rows so far and a last `"global"`
        row (`"final": true`) with the hypervolume of the final global front."""
        self.history.round_ended(self.rounds, self.front, self.latest_generation, final=True)
        return self.history.document()

    def running_islands(self) -> list[str]:
        return [r.id for r in self.islands.values() if r.alive and not r.state.terminal]

    def islands_summary(self) -> list[dict[str, object]]:
        rows = []
        for record in sorted(self.islands.values(), key=lambda r: r.slot):
            row = record.as_summary()
            if self.adapter is not None:
                row["mix_history"] = record.history_summary()
            rows.append(row)
        return rows

    def dropped_totals(self, own: dict[str, int]) -> dict[str, int]:
        """The coordinator's own drops plus the latest counts every island reported, by reason."""
        totals: dict[str, int] = dict(own)
        for record in self.islands.values():
            for reason, count in record.progress.dropped.items():
                totals[reason] = totals.get(reason, 0) + count
        return dict(sorted(totals.items()))
