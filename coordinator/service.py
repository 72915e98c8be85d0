"""The coordinator over Zenoh (issue 4; docs/PROTOCOL.md): serve the mission and assignments,
track islands by liveliness, merge their fronts, apply the stopping rule, broadcast stop.

All Zenoh callbacks only enqueue (docs/ZENOH.md pitfall 5); one loop drains the queue, answers
queries, checks every message, and owns `RunState`. Every wait is bounded.

In a sync run (`RunSettings.sync`) fronts are held by epoch (`coordinator.sync.EpochSync`) and
checked and merged once their epoch is complete, in slot order; after each merged epoch the
coordinator says so on `ctl/epoch` (and whether the run stops there), again every second.
"""
from __future__ import annotations

import json
import logging
import queue
import threading
import time
from dataclasses import dataclass, field, replace
from typing import cast
from pathlib import Path

import numpy as np

from common.mission.encoding import PlanBatch
from common.errors import ProtocolError
from common.fitness.evaluator import OBJECTIVES, Fitness
from common.fitness.scales import archive_spec_for
from common.bus.keys import RunKeys, is_valid_id
from common.files.mission_file import mission_to_dict
from common.mission.model import Mission
from common.search.survival import ConstraintRule
from common.search.plan_archive import ArchiveKind
from common.search.strategies import StrategyMix
from common.bus.wire import (
    JsonValue,
    Dims,
    DropCounter,
    DropReason,
    EpochMessage,
    FrontMessage,
    IslandStatus,
    MissionMessage,
    MixMode,
    RunSettings,
    StopMessage,
    TopologyMessage,
)
from common.bus.session import BLOCK, LivelinessToken, Query, SampleKind, Session, message_encoding, open_session
from common.bus.zenoh_config import ZenohSettings

from coordinator.adaptive import MixAdapter
from coordinator.checkpoint import Checkpoint, CheckpointError, mission_fingerprint, write_checkpoint
from coordinator.settled import SettledPlans
from coordinator.state import IslandState, RunState, StopRule
from coordinator.sync import ASYNC_REPRODUCIBILITY, EpochReport, EpochSync

__all__ = ["COORDINATOR_ID", "CoordinatorOptions", "RunResult", "Coordinator"]

log = logging.getLogger(__name__)

COORDINATOR_ID = "coordinator"


@dataclass(frozen=True, slots=True)
class CoordinatorOptions:
    run_id: str
    zenoh: ZenohSettings = ZenohSettings()
    zenoh_config: str | None = None
    settings: RunSettings = RunSettings()
    seed: int = 1
    mix: StrategyMix | None = None
    rule: StopRule = StopRule()
    final_timeout_s: float = 10.0
    lost_linger_s: float = 1.0
    topology_every_s: float = 1.0
    stop_every_s: float = 0.5
    tick_s: float = 0.05
    verify: bool = True
    #: Memory for the plans the global archive has already judged (`coordinator.settled`), so
    #: that resent plans are not checked again; 0: check every plan every time.
    settled_plans_bytes: int = 64 * 1024 * 1024
    #: Write `checkpoint_dir/checkpoint.msgpack` when the global front changed or every
    #: `checkpoint_every_rounds` rounds, at most every `checkpoint_min_interval_s`, and at the end.
    checkpoint_dir: Path | None = None
    checkpoint_every_rounds: int = 3
    checkpoint_min_interval_s: float = 1.0
    #: Continue this checkpoint's run (same run id and mission) instead of starting afresh.
    resume: Checkpoint | None = None


@dataclass(frozen=True, slots=True)
class RunResult:
    run: str
    reason: str
    front: PlanBatch | None
    islands: list[dict[str, object]]
    dropped: dict[str, int]
    #: Reports sent by islands that never reached the coordinator (gaps in their seq numbers).
    lost_reports: int
    rounds: int
    wall_time_s: float
    messages_received: int
    bytes_received: int
    max_backlog: int = 0
    extra: dict[str, object] = field(default_factory=dict)


class Coordinator:
    """`with Coordinator(mission, options) as c: c.locators(); c.run(stop_event)`."""

    def __init__(self, mission: Mission, options: CoordinatorOptions, fitness: Fitness | None = None) -> None:
        self.mission = mission
        self.options = options
        self.keys = RunKeys(options.run_id)
        self.fitness = fitness or Fitness.of(mission)
        # The archive's resolutions are settled here, once, so that every island and the global
        # archive box plans alike (islands receive them in the run settings).
        spec = archive_spec_for(self.fitness, options.settings.archive, options.settings.epsilon)
        if spec.kind is ArchiveKind.EPSILON and options.settings.epsilon != spec.epsilon:
            options = replace(options, settings=replace(options.settings, epsilon=spec.epsilon))
            self.options = options
        self.archive_spec = spec
        self.dims = Dims.of_mission(mission)
        self.drops = DropCounter()
        settings = options.settings
        sync = EpochSync(options.rule.stall_rounds, settings.sync_timeout_s, options.rule.last_report_grace_s,
                         "epsilon-progress" if spec.kind is ArchiveKind.EPSILON else "change") if settings.sync else None
        adapter = MixAdapter(options.seed, settings.adapt_every) if settings.mixes is MixMode.ADAPTIVE else None
        self.state = RunState(options.rule, options.seed, options.mix, time.monotonic(), spec, sync, adapter,
                              report_interval=settings.report_interval,
                              archive_max_plans=settings.archive_max_plans,
                              constraints=ConstraintRule(settings.constraints))
        self._sync_degraded_seen = False
        self.ready = threading.Event()
        self._mission_dict = mission_to_dict(mission)
        self._events: queue.Queue[tuple[str, object]] = queue.Queue()
        self._session: Session | None = None
        self._token: LivelinessToken | None = None
        self._messages_received = 0
        self._max_backlog = 0  # most events ever waiting: shows whether the coordinator keeps up
        self._bytes_received = 0
        self._settled = SettledPlans(options.settled_plans_bytes)
        self._checkpointed: tuple[int, int] = (-1, -1)  # (rounds, front_version) last written
        self._checkpointed_at = float("-inf")
        self.checkpoints_written = 0
        if options.resume is not None:
            self._resume(options.resume)

    def _resume(self, checkpoint: Checkpoint) -> None:
        if checkpoint.run != self.options.run_id:
            raise CheckpointError(f"the checkpoint is of run {checkpoint.run!r}, not {self.options.run_id!r}")
        if checkpoint.mission_sha256 != mission_fingerprint(self._mission_dict):
            raise CheckpointError("the checkpoint was written for another mission")
        try:
            self.state.restore(checkpoint.state, self.dims, time.monotonic())
        except (ProtocolError, KeyError, TypeError, ValueError) as error:
            raise CheckpointError(f"the checkpoint's run state does not load: {error}") from None
        self.drops.add(checkpoint.dropped)
        self._messages_received = checkpoint.messages_received
        self._bytes_received = checkpoint.bytes_received
        self._checkpointed = (self.state.rounds, self.state.front_version)
        if self.state.sync is not None:
            # What the dead coordinator held and the islands' waits meanwhile are gone.
            self.state.sync.fault(self.state.sync.closed + 1, "the coordinator resumed from a checkpoint")
        log.info("event=run_resumed run=%s rounds=%d front=%d", self.keys.run, self.state.rounds,
                 len(self.state.front) if self.state.front is not None else 0)

    def checkpoint(self, now: float | None = None) -> Path | None:
        """Write the checkpoint now (None without `checkpoint_dir`)."""
        directory = self.options.checkpoint_dir
        if directory is None:
            return None
        now = time.monotonic() if now is None else now
        data = Checkpoint(
            run=self.keys.run, mission_sha256=mission_fingerprint(self._mission_dict), seed=self.options.seed,
            settings=self.options.settings.to_wire(), state=self.state.snapshot(now), dropped=self.drops.as_dict(),
            messages_received=self._messages_received, bytes_received=self._bytes_received,
            stop={**self.options.rule.operator_options(), "mix": str(self.options.mix) if self.options.mix else None},
        )
        path = write_checkpoint(directory, data)
        self._checkpointed = (self.state.rounds, self.state.front_version)
        self._checkpointed_at = now
        self.checkpoints_written += 1
        log.debug("event=checkpoint_written path=%s rounds=%d", path, self.state.rounds)
        return path

    def _maybe_checkpoint(self, now: float) -> None:
        if self.options.checkpoint_dir is None or now - self._checkpointed_at < self.options.checkpoint_min_interval_s:
            return
        rounds, version = self._checkpointed
        if self.state.front_version != version or self.state.rounds - rounds >= self.options.checkpoint_every_rounds:
            self.checkpoint(now)

    # -- session -------------------------------------------------------------------------------
    def __enter__(self) -> "Coordinator":
        options = self.options
        session = open_session(options.zenoh, options.zenoh_config)
        self._session = session
        try:
            keys = self.keys
            events = self._events
            session.declare_queryable(keys.mission, lambda query: events.put(("query", query)))
            session.declare_subscriber(
                keys.fronts, lambda s: events.put(("front", (str(s.key_expr), s.payload.to_bytes())))
            )
            session.liveliness().declare_subscriber(
                keys.alive_islands,
                lambda s: events.put(("alive", (str(s.key_expr), s.kind == SampleKind.PUT))),
                history=True,
            )
            session.put(keys.mission, self._mission_message(None).encode(), encoding=message_encoding(),
                        congestion_control=BLOCK)
            self._token = session.liveliness().declare_token(keys.alive_coordinator)
        except BaseException:
            session.close()
            self._session = None
            raise
        self.ready.set()
        log.info("event=coordinator_ready run=%s islands=%d locators=%s", self.keys.run, options.rule.expected_islands,
                 ",".join(self.locators()))
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        session, self._session = self._session, None
        if session is not None:
            session.close()

    def locators(self) -> list[str]:
        """The endpoints this coordinator really listens on (the port of a `:0` listener
        resolved), read from the admin space."""
        session = self._require_session()
        zid = str(session.zid())
        for reply in session.get(f"@/{zid}/**", timeout=2.0):
            if reply.ok is None:
                continue
            try:
                info = json.loads(reply.ok.payload.to_bytes())
            except ValueError:
                continue
            if isinstance(info, dict) and isinstance(info.get("locators"), list):
                return [str(loc) for loc in info["locators"]]
        return []

    def _require_session(self) -> Session:
        if self._session is None:
            raise RuntimeError("the coordinator's session is not open: use `with Coordinator(...) as c`")
        return self._session

    # -- messages ------------------------------------------------------------------------------
    def _mission_message(self, island: str | None) -> MissionMessage:
        assignment = self.state.assign(island, time.monotonic()) if island is not None else None
        mission = cast("dict[str, JsonValue]", self._mission_dict)  # mission_to_dict's JSON data
        return MissionMessage(self.keys.run, COORDINATOR_ID, mission, self.dims, self.options.settings, assignment)

    def _put(self, key: str, payload: bytes) -> None:
        self._require_session().put(key, payload, encoding=message_encoding(), congestion_control=BLOCK)

    def _publish_topology(self) -> None:
        message = TopologyMessage(self.keys.run, COORDINATOR_ID, self.state.topology_epoch,
                                  self.options.settings.topology, self.state.topology(), self.state.started_at is not None,
                                  self.state.mix_orders())
        self._put(self.keys.ctl_topology, message.encode())

    def _publish_epoch(self) -> None:
        sync = self.state.sync
        if sync is None:
            return
        closed, stop_epoch, reason, reproducible = sync.word()
        # The orders ride on the word: an island applies the one decided at epoch k at the end of
        # epoch k + 1, right after this word let it go on (docs/PROTOCOL.md, "Sync mode").
        self._put(self.keys.ctl_epoch, EpochMessage(self.keys.run, COORDINATOR_ID, closed, stop_epoch, reason,
                                                    reproducible, self.state.mix_orders()).encode())

    def _answer(self, query: Query) -> None:
        with query:
            island = query.parameters.get("island")
            log.debug("event=join_query island=%s", island)
            if island is not None and not is_valid_id(island):
                self.drops.record(ProtocolError(DropReason.FIELD.value, f"join query with island id {island[:80]!r}"),
                                  key=self.keys.mission)
                query.reply_err(b"island: expected 1-64 characters of [A-Za-z0-9_.-]")
                return
            query.reply(self.keys.mission, self._mission_message(island).encode(), encoding=message_encoding())

    def _verify(self, front: PlanBatch) -> PlanBatch:
        """The plans with the coordinator's own objectives and violations; ProtocolError
        (`mismatch`) if the island's figures disagree."""
        if not self.options.verify or len(front) == 0:
            return front
        evaluation = self.fitness.evaluate(front.genomes)
        total = np.asarray(evaluation.total, dtype=np.int32)
        objectives = np.asarray(evaluation.objectives, dtype=np.float64)
        valid = total == 0
        if not np.array_equal(total, front.violations) or not np.allclose(
            objectives[valid], front.objectives[valid], rtol=1e-9, atol=1e-9, equal_nan=True
        ):
            raise ProtocolError(DropReason.MISMATCH.value, "the coordinator's evaluation disagrees with the sender's")
        # The coordinator's own cv too: a peer from before cv sends none, and its count is no cv.
        return PlanBatch(front.genomes, objectives, total, np.asarray(evaluation.cv, dtype=np.float64))

    def _on_front(self, key: str, payload: bytes, now: float) -> None:
        self._messages_received += 1
        self._bytes_received += len(payload)
        try:
            island = self.keys.island_of_front(key)
            message = FrontMessage.decode(payload, run=self.keys.run, dims=self.dims)
            if island is None or island != message.sender:
                raise ProtocolError(DropReason.KEY.value, f"a front from {message.sender} on {key}")
        except ProtocolError as error:
            self.drops.record(error, key=key)
            return
        if self.state.sync is not None and not self.state.sync.degraded:
            self._hold(message, now)
            return
        settled_keys = None
        try:
            batch = message.front
            if batch is not None and len(batch) and self.options.settled_plans_bytes > 0 and self.state.front_is_valid:
                settled_keys = self._settled.keys_of(batch)
                batch = self._settled.unsettled(batch, settled_keys)
            front = self._verify(self.state.entering(batch)) if batch is not None else None
        except ProtocolError as error:
            self.drops.record(error, key=key)
            self.state.skip_report(message)
            return
        if self.state.accept_report(message, front, now):
            front_size = len(self.state.front) if self.state.front is not None else 0
            log.info("event=global_front_changed island=%s generation=%d size=%d round=%d",
                     message.sender, message.progress.generation, front_size, self.state.rounds)
        record = self.state.islands.get(message.sender)
        if settled_keys is not None and record is not None and record.last_seq == message.seq:
            self._settled.settle(settled_keys)  # judged: merged (a stale or dropped report is not)

    # -- sync runs -----------------------------------------------------------------------------
    def _hold(self, message: FrontMessage, now: float) -> None:
        """A sync report: bookkeeping now, its front held for its epoch (checked at the merge,
        against the archive as it is then)."""
        state, sync = self.state, self.state.sync
        assert sync is not None
        if not state.is_new_report(message):
            return
        state.accept_report(message, None, now)
        record = state.islands[message.sender]
        if message.broken is not None:
            sync.fault(message.broken.epoch, f"island {message.sender}: {message.broken.reason}")
        epoch = message.epoch
        if epoch is None:  # an island that does not know sync mode
            sync.fault(sync.closed + 1, f"island {message.sender} reports without epochs")
            epoch = sync.closed + 1
        if sync.started:
            final = message.status is not IslandStatus.RUNNING
            sync.add(EpochReport(record.slot, message.sender, epoch, final, message.status is IslandStatus.FINISHED,
                                 message.front, message.mix), now)
        elif message.front is not None:  # a report before the start cannot belong to an epoch
            sync.fault(0, f"island {message.sender} reported before the start")
            self._merge_held(EpochReport(record.slot, message.sender, epoch, False, False, message.front, message.mix))

    def _merge_held(self, report: EpochReport) -> None:
        """Check a held front against the archive as it is now and merge it."""
        if report.front is None:
            return
        try:
            front = self._verify(self.state.entering(report.front))
        except ProtocolError as error:
            self.drops.record(error, key=self.keys.front(report.island))
            return
        record = self.state.islands.get(report.island)
        if record is not None:
            record.fronts += 1
            record.plans_received += len(front)
        contributor = (report.slot, report.mix) if report.mix is not None else None
        if self.state.merge(front, contributor, step=report.epoch):
            front_size = len(self.state.front) if self.state.front is not None else 0
            log.info("event=global_front_changed island=%s epoch=%d size=%d", report.island, report.epoch, front_size)

    def _sync_tick(self, now: float) -> None:
        """Merge every epoch that is complete, in order, each in slot order; once the run is
        degraded, merge whatever is held and say so to the islands."""
        state, sync = self.state, self.state.sync
        if sync is None:
            return
        while (ready := sync.next_epoch(now)) is not None:
            epoch, reports = ready
            progress = state.progress_version
            for report in reports:
                self._merge_held(report)
            sync.epoch_merged(epoch, state.progress_version != progress, state.front_is_valid, now)
            state.adapt_epoch(epoch)
            log.info("event=epoch_merged epoch=%d reports=%d stalled_epochs=%d front=%d%s", epoch, len(reports),
                     sync.stalled, len(state.front) if state.front is not None else 0,
                     f" stop={sync.stop_reason!r}" if sync.stop_epoch == epoch or sync.done else "")
            self._publish_epoch()
        if sync.degraded:
            for report in sync.take_held():
                self._merge_held(report)
            if not self._sync_degraded_seen:
                self._sync_degraded_seen = True
                state.stalled_rounds = 0  # the asynchronous rule takes over from here
                assert sync.broken is not None
                log.warning("event=sync_broken run=%s epoch=%d reason=%r", self.keys.run, sync.broken.epoch,
                            sync.broken.reason)
                self._publish_epoch()

    def _handle(self, event: tuple[str, object], now: float) -> bool:
        """One event; returns whether membership changed."""
        tag, data = event
        if tag == "query":
            self._answer(data)  # type: ignore[arg-type]
        elif tag == "front":
            key, payload = cast("tuple[str, bytes]", data)
            self._on_front(key, payload, now)
        elif tag == "alive":
            key, present = cast("tuple[str, bool]", data)
            island = self.keys.island_of_alive(key)
            if island is None:
                self.drops.record(ProtocolError(DropReason.KEY.value, f"a token on {key}"), key=key)
                return False
            return self.state.island_up(island, now) if present else self.state.island_down(island, now)
        return False

    def _pump(self, until: float) -> bool:
        """Handle events until `until` (monotonic s) or the queue is empty after the first wait;
        returns whether membership changed."""
        changed = False
        self._max_backlog = max(self._max_backlog, self._events.qsize())
        timeout = max(0.0, until - time.monotonic())
        try:
            event = self._events.get(timeout=timeout)
        except queue.Empty:
            return False
        changed |= self._handle(event, time.monotonic())
        # A backlog is drained only until `until`: the loop must get back to the stopping rule
        # and the stop event on time (a coordinator sharing the GIL with busy in-process
        # islands once took a minute to notice its time limit).
        while time.monotonic() < until:
            try:
                event = self._events.get_nowait()
            except queue.Empty:
                break
            changed |= self._handle(event, time.monotonic())
        return changed

    # -- the run -------------------------------------------------------------------------------
    def run(self, stop_event: threading.Event | None = None, give_up: threading.Event | None = None) -> RunResult:
        """Coordinate until the stopping rule (or `stop_event`, or `give_up`: every local island
        exited) says stop; then stop the islands, collect their last reports and return the
        result (files are the caller's business)."""
        self._require_session()
        stop_event = stop_event or threading.Event()
        options = self.options
        state = self.state
        began = time.monotonic()
        last_topology = 0.0
        last_epoch = -1
        last_orders = 0
        was_started = False
        reason: str | None = None
        while reason is None:
            now = time.monotonic()
            if stop_event.is_set():
                reason = "interrupted"
                break
            if give_up is not None and give_up.is_set():
                self._pump(now + options.tick_s)  # their last reports may still be queued
                self._sync_tick(time.monotonic())
                reason = state.stop_reason(time.monotonic()) or "every local island exited"
                break
            reason = state.stop_reason(now)
            if reason is not None:
                break
            started = state.started_at is not None
            if (state.topology_epoch != last_epoch or started != was_started or state.orders_version != last_orders
                    or now - last_topology >= options.topology_every_s):
                self._publish_topology()
                if started:
                    self._publish_epoch()  # again every second: a lost word costs an island a second at most
                last_topology, last_epoch, was_started = now, state.topology_epoch, started
                last_orders = state.orders_version
            self._pump(now + options.tick_s)
            self._sync_tick(time.monotonic())
            self._maybe_checkpoint(time.monotonic())
        log.info("event=run_stopping run=%s reason=%r rounds=%d stalled_rounds=%d", self.keys.run, reason,
                 state.rounds, state.stalled_rounds)
        if state.sync is not None and not state.sync.done:
            # Stopped before the epochs said so (time limit, interrupt, islands gone): where
            # the islands are now depends on timing.
            state.sync.fault(state.sync.closed + 1, f"the run ended before its last epoch: {reason}")
            self._sync_tick(time.monotonic())
        self._stop_islands(reason)
        self._sync_tick(time.monotonic())
        self.checkpoint()
        front_size = len(state.front) if state.front is not None else 0
        log.info("event=run_stopped run=%s reason=%r front=%d dropped=%s lost_reports=%d", self.keys.run, reason,
                 front_size, state.dropped_totals(self.drops.as_dict()), state.lost_reports)
        if state.lost_reports:
            log.warning("event=reports_lost_total run=%s lost_reports=%d islands=%s", self.keys.run, state.lost_reports,
                        ",".join(f"{r.id}:{r.lost_reports}" for r in state.islands.values() if r.lost_reports))
        return RunResult(
            run=self.keys.run,
            reason=reason,
            front=state.front,
            islands=_with_engine_figures(state.islands_summary(), state),
            dropped=state.dropped_totals(self.drops.as_dict()),
            lost_reports=state.lost_reports,
            rounds=state.rounds,
            wall_time_s=time.monotonic() - began,
            messages_received=self._messages_received,
            bytes_received=self._bytes_received,
            max_backlog=self._max_backlog,
            extra={"archive": state.archive_summary(OBJECTIVES),
                   "reproducibility": state.sync.summary() if state.sync is not None else dict(ASYNC_REPRODUCIBILITY),
                   **({"adaptive": state.adapter.summary()} if state.adapter is not None else {}),
                   **({"resumed": options.resume is not None, "checkpoints_written": self.checkpoints_written}
                      if options.checkpoint_dir is not None else {})},
        )

    def _stop_islands(self, reason: str) -> None:
        """Put `stop` (again every `stop_every_s`) until every island that was running has sent
        its last report, or left `lost_linger_s` ago (a token's DELETE may overtake the last
        report: declarations and data travel at different priorities), or `final_timeout_s`."""
        options = self.options
        message = StopMessage(self.keys.run, COORDINATOR_ID, reason).encode()
        deadline = time.monotonic() + options.final_timeout_s
        waiting = set(self.state.running_islands())
        while True:
            self._put(self.keys.ctl_stop, message)
            resend_at = min(deadline, time.monotonic() + options.stop_every_s)
            while time.monotonic() < resend_at and self._still_waiting(waiting):
                self._pump(min(resend_at, time.monotonic() + options.tick_s))
            if not self._still_waiting(waiting):
                return
            if time.monotonic() >= deadline:
                log.warning("event=islands_unresponsive islands=%s", ",".join(sorted(waiting)))
                return

    def _still_waiting(self, waiting: set[str]) -> bool:
        now = time.monotonic()
        for island in list(waiting):
            record = self.state.islands[island]
            done = record.state in (IslandState.FINISHED, IslandState.STOPPED)
            gone = record.state is IslandState.LOST and record.lost_at is not None and now - record.lost_at > self.options.lost_linger_s
            if done or gone:
                waiting.discard(island)
        return bool(waiting)


def _with_engine_figures(rows: list[dict[str, object]], state: RunState) -> list[dict[str, object]]:
    """summary.json's island rows with what the islands' latest reports said of their engines,
    as a one-island summary has them: `restarts` (runs that may restart) and `seeding` (CP-SAT
    seeding on); an island that did not report them has no key."""
    for row in rows:
        record = state.islands.get(str(row["id"]))
        if record is None:
            continue
        progress = record.progress
        if progress.restarts is not None:
            row["restarts"] = progress.restarts
        if progress.seeding is not None:
            row["seeding"] = progress.seeding.to_wire()
    return rows
