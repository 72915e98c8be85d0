"""One island of the island model (issue 4; docs/PROTOCOL.md, "The run"): join a run over Zenoh,
run WRNSGA-II with the strategy mix handed out, migrate elites, stream the front.

The engine never waits on the network: Zenoh callbacks only put bytes into bounded queues
(docs/ZENOH.md pitfalls 3 and 5), and the loop drains them between generations. The loop is bounded
by the generation limit and by a stop Event (set by a signal, the coordinator's word, or the
coordinator's absence past a timeout).

In a sync run (`RunSettings.sync`, docs/PROTOCOL.md "Sync mode") the loop waits instead at
each epoch's end, each wait bounded by `sync_timeout_s`: for the coordinator's word on the
previous epoch, then (after sending its migrants and its report) for the migrants of every
in-neighbour for this epoch, which it applies in slot order (`island.sync`). A wait that times
out, or the coordinator saying the run is no longer reproducible, makes the island go on as an
asynchronous one.

An asynchronous island reports only when its archive changed, and a heartbeat otherwise
(`island.reporting`); in an adaptive run it reports at every report tick.
"""
from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Literal

import numpy as np

from common.fitness.parallel import default_threads
from common.mission.encoding import Genomes, PlanBatch
from common.errors import MissionError, ProtocolError, WrnsgaError
from common.mission.model import Mission
from common.search.pareto import plan_keys
from common.bus.keys import ANY_RUN_COORDINATORS, RunKeys, check_id, new_island_id, run_of_key
from common.search.strategies import StrategyMix
from common.feasibility.seed import SeedResult
from common.bus.wire import (
    SeedingFigures,
    Dims,
    DropCounter,
    DropReason,
    EpochMessage,
    FrontMessage,
    IslandProgress,
    IslandStatus,
    MigrantsMessage,
    MissionMessage,
    MixMode,
    MixOrder,
    RunSettings,
    StopMessage,
    TopologyKind,
    TopologyMessage,
)
from common.bus.session import BLOCK, Publisher, Sample, SampleKind, Session, message_encoding, open_session
from common.bus.zenoh_config import ZenohSettings
from island.engine import Engine, EngineSettings
from island.neighbours import in_neighbours, neighbours, sync_targets
from island.reporting import ReportSchedule
from island.sync import IslandSync, is_epoch_end

__all__ = ["IslandError", "IslandOverrides", "IslandOptions", "IslandResult", "IslandWorker"]

log = logging.getLogger(__name__)



class IslandError(WrnsgaError):
    """The island could not take part in a run: no run found, several runs, or no mission."""


@dataclass(frozen=True, slots=True)
class IslandOverrides:
    """Settings an island may set for itself instead of taking the coordinator's."""

    migration_interval: int | None = None
    migrants: int | None = None
    topology: TopologyKind | None = None
    coordinator_timeout_s: float | None = None
    constraints: str | None = None
    restart_after: int | None = None
    cp_seed_s: float | None = None
    archive_max_plans: int | None = None

    def apply(self, settings: RunSettings) -> RunSettings:
        changes = {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}
        return replace(settings, **changes)


@dataclass(frozen=True, slots=True)
class IslandOptions:
    """How one island joins. `zenoh_config`: the JSON5 text of a whole Zenoh config (deploy/),
    used instead of `zenoh`; the endpoints of `zenoh`, when given, are set on it either way."""

    zenoh: ZenohSettings = ZenohSettings()
    zenoh_config: str | None = None
    run_id: str | None = None
    island_id: str | None = None
    join_timeout_s: float = 60.0
    query_timeout_s: float = 2.0
    migrant_inbox: int = 64
    control_inbox: int = 256
    #: Report ticks (every report_interval generations) between whole fronts, sent only if the
    #: front changed since the last one (island.reporting).
    resend_every: int = 20
    #: New front plans go out at most every this many ticks (computing the delta costs about
    #: 1 ms per 1,000 plans); keep it well under the coordinator's stall_rounds.
    front_every: int = 4
    #: Ticks without a report before a heartbeat (progress only) goes out; adaptive runs report
    #: at every tick. Keep it well under the coordinator's stale_after_s in time.
    heartbeat_every: int = 5
    overrides: IslandOverrides = IslandOverrides()
    #: Plans scored side by side (None: every core this process may use); the front does not depend on it.
    threads: int | None = None


@dataclass(frozen=True, slots=True)
class IslandResult:
    run: str
    island: str
    status: IslandStatus
    reason: str
    mix: StrategyMix
    progress: IslandProgress


class _Inbox:
    """A bounded queue fed by Zenoh callbacks: (key, payload bytes); a full inbox drops the
    newest message and counts it (`overflow`)."""

    def __init__(self, size: int, drops: DropCounter, wake: threading.Event | None = None) -> None:
        self._queue: queue.Queue[tuple[str, str, bytes]] = queue.Queue(maxsize=size)
        self._drops = drops
        self._wake = wake

    def put(self, tag: str, key: str, payload: bytes) -> None:
        try:
            self._queue.put_nowait((tag, key, payload))
        except queue.Full:
            self._drops.record(DropReason.OVERFLOW, key=key)
        if self._wake is not None:  # a sync island waiting at an epoch wakes at once
            self._wake.set()

    def sample_callback(self, tag: str) -> Callable[[Sample], None]:
        def on_sample(sample: Sample) -> None:
            self.put(tag, str(sample.key_expr), sample.payload.to_bytes())

        return on_sample

    def drain(self, limit: int) -> list[tuple[str, str, bytes]]:
        items: list[tuple[str, str, bytes]] = []
        while len(items) < limit:
            try:
                items.append(self._queue.get_nowait())
            except queue.Empty:
                break
        return items

    def get(self, timeout_s: float) -> tuple[str, str, bytes] | None:
        try:
            return self._queue.get(timeout=timeout_s)
        except queue.Empty:
            return None


@dataclass(slots=True)
class _Counters:
    migrants_sent: int = 0
    migrants_received: int = 0
    messages_sent: int = 0
    bytes_sent: int = 0
    busy_s: float = 0.0
    messaging_s: float = 0.0
    busy_cpu_s: float = 0.0
    messaging_cpu_s: float = 0.0
    reports: int = 0


@dataclass(slots=True)
class _View:
    """What the island knows of the run besides its engine."""

    topology: TopologyKind = TopologyKind.RING
    islands: tuple[str, ...] = ()
    epoch: int = -1
    started: bool = False
    coordinator_alive: bool = True
    coordinator_lost_at: float | None = None
    stop_reason: str | None = None
    #: The coordinator came back (restarted, or a link healed): send the whole front next.
    resend_front: bool = False
    #: Sync runs: the coordinator's latest word on epochs (`EpochMessage`).
    closed_epoch: int = 0
    stop_epoch: int | None = None
    stop_epoch_reason: str = ""
    reproducible: bool = True
    #: Adaptive runs: the coordinator's latest mix order per island (the highest seq seen).
    orders: dict[str, MixOrder] = field(default_factory=dict)

    def take_orders(self, orders: tuple[MixOrder, ...]) -> None:
        """Orders only move forward: a late copy of an older message changes nothing."""
        for order in orders:
            known = self.orders.get(order.island)
            if known is None or order.seq > known.seq:
                self.orders[order.island] = order


class IslandWorker:
    """One island's whole life: `run()` opens a session, joins, searches, reports, leaves.

    `stop(reason)` (from any thread, e.g. a signal handler) ends the loop after the current
    generation; `joined` is set once the island has its mission and engine.
    """

    def __init__(self, options: IslandOptions, stop_event: threading.Event | None = None) -> None:
        self.options = options
        self.island_id = check_id(options.island_id or new_island_id(), "island id")
        self.drops = DropCounter()
        self.joined = threading.Event()
        self.run_id: str | None = options.run_id
        self.mix: StrategyMix | None = None
        self._stop = stop_event or threading.Event()
        self._stop_reason = "signal"
        self._counters = _Counters()
        self._view = _View()
        self._wake = threading.Event()
        self._migrants = _Inbox(options.migrant_inbox, self.drops, self._wake)
        self._control = _Inbox(options.control_inbox, self.drops, self._wake)
        self._publishers: dict[str, Publisher] = {}
        self._sent_keys: frozenset[bytes] = frozenset()
        self._last_progress = IslandProgress()
        self._sync: IslandSync | None = None
        #: Adaptive runs: the first generation bred with the current mix, and the last order applied.
        self._mix_since = 0
        self._applied_order = 0

    # -- control from outside ------------------------------------------------------------------
    def stop(self, reason: str = "signal") -> None:
        self._stop_reason = reason
        self._stop.set()

    @property
    def progress(self) -> IslandProgress:
        """The progress of the latest report sent."""
        return self._last_progress

    # -- the whole life ------------------------------------------------------------------------
    def run(self) -> IslandResult:
        options = self.options
        with open_session(options.zenoh, options.zenoh_config) as session:
            deadline = time.monotonic() + options.join_timeout_s
            run = self.run_id or self._discover_run(session, deadline)
            self.run_id = run
            keys = RunKeys(run)
            me = self.island_id
            # Subscribers first, the token last (docs/ZENOH.md): the token means ready.
            session.declare_subscriber(keys.migrants_inbox(me), self._migrants.sample_callback("migrants"))
            session.declare_subscriber(keys.ctl_all, self._control.sample_callback("ctl"))
            session.declare_subscriber(keys.mission, self._control.sample_callback("mission"))
            session.liveliness().declare_subscriber(keys.alive_coordinator, self._on_coordinator, history=True)
            welcome, mission = self._join(session, keys, deadline)
            assert welcome.assignment is not None
            from common.fitness.evaluator import Fitness

            fitness = Fitness.of(mission)
            if welcome.settings.sync:
                _refuse_migration_overrides(options.overrides)
            settings = options.overrides.apply(welcome.settings)
            threads = default_threads() if options.threads is None else options.threads
            engine = Engine(fitness, welcome.assignment.mix, _engine_settings(settings), seed=welcome.assignment.seed,
                            threads=threads)
            self.mix = welcome.assignment.mix
            rng = np.random.default_rng([welcome.assignment.seed, 1])
            log.info(
                "event=island_joined run=%s island=%s slot=%d mix=%s seed=%d precompute_s=%.3f threads=%d",
                run, me, welcome.assignment.slot, self.mix, welcome.assignment.seed, fitness.precompute_s, threads,
            )
            token = session.liveliness().declare_token(keys.alive_island(me))
            self.joined.set()
            try:
                waited = self._wait_for_start(keys, settings)
                if waited is not None:
                    status, reason = waited
                    return IslandResult(run, me, status, reason, self.mix, self._last_progress)
                loop = self._loop_sync if settings.sync else self._loop
                status, reason = loop(session, keys, engine, settings, welcome.dims, rng)
                self._report(session, keys, engine, status, plans="all")
            finally:
                token.undeclare()
            log.info(
                "event=island_left run=%s island=%s status=%s reason=%r generation=%d migrants_sent=%d migrants_received=%d",
                run, me, status.value, reason, engine.generation, self._counters.migrants_sent, self._counters.migrants_received,
            )
            return IslandResult(run, me, status, reason, self.mix, self._last_progress)

    # -- joining -------------------------------------------------------------------------------
    def _discover_run(self, session: Session, deadline: float) -> str:
        """The run id of the one coordinator on the network (retrying until `deadline`). One
        answer counts only when the next query, 0.3 s later, gives the same: peers met through
        gossip take a moment to appear, and a second run must not go unseen."""
        previous: set[str] | None = None
        while not self._stop.is_set() and time.monotonic() < deadline:
            runs: set[str] = set()
            for reply in session.liveliness().get(ANY_RUN_COORDINATORS, timeout=self.options.query_timeout_s):
                if reply.ok is not None:
                    run = run_of_key(str(reply.ok.key_expr))
                    if run is not None:
                        runs.add(run)
            if len(runs) > 1:
                raise IslandError(f"several runs on the network ({', '.join(sorted(runs))}): pass --run-id")
            if len(runs) == 1 and runs == previous:
                return runs.pop()
            previous = runs
            self._stop.wait(0.3)
        raise IslandError(f"no coordinator found within {self.options.join_timeout_s:g} s (is it running, is --connect right?)")

    def _join(self, session: Session, keys: RunKeys, deadline: float) -> tuple[MissionMessage, Mission]:
        """Ask the coordinator for the mission and this island's assignment, until an ok reply."""
        selector = f"{keys.mission}?island={self.island_id}"
        wait_s = 0.1
        while not self._stop.is_set() and time.monotonic() < deadline:
            for reply in session.get(selector, timeout=self.options.query_timeout_s):
                if reply.ok is None:
                    log.warning("event=join_refused run=%s island=%s error=%r", keys.run, self.island_id,
                                reply.err.payload.to_bytes()[:200] if reply.err is not None else b"")
                    continue
                try:
                    message = MissionMessage.decode(reply.ok.payload.to_bytes(), run=keys.run)
                    if message.assignment is None or message.assignment.island != self.island_id:
                        raise ProtocolError(DropReason.FIELD.value, "a join reply without this island's assignment")
                    mission = _mission_of(message)
                except ProtocolError as error:
                    self.drops.record(error, key=keys.mission)
                    continue
                return message, mission
            self._stop.wait(wait_s)
            wait_s = min(1.0, wait_s * 2)
        if self._stop.is_set():
            raise IslandError("stopped before joining")
        raise IslandError(f"no mission from run {keys.run} within {self.options.join_timeout_s:g} s")

    def _on_coordinator(self, sample: Sample) -> None:
        self._control.put("coordinator", str(sample.key_expr), b"1" if sample.kind == SampleKind.PUT else b"0")

    def _wait_for_start(self, keys: RunKeys, settings: RunSettings) -> tuple[IslandStatus, str] | None:
        """Wait until the coordinator says the run has started (its expected islands joined, or
        its grace period passed); None when it has, else why the island gives up waiting."""
        view = self._view
        while not self._stop.is_set():
            self._handle_control(keys)
            if view.started:
                return None
            if view.stop_reason is not None:
                return IslandStatus.STOPPED, view.stop_reason
            if not view.coordinator_alive and view.coordinator_lost_at is not None:
                if time.monotonic() - view.coordinator_lost_at > settings.coordinator_timeout_s:
                    return IslandStatus.STOPPED, "coordinator gone"
            self._stop.wait(0.02)
        return IslandStatus.STOPPED, self._stop_reason

    # -- the loop ------------------------------------------------------------------------------
    def _loop(
        self,
        session: Session,
        keys: RunKeys,
        engine: Engine,
        settings: RunSettings,
        dims: Dims,
        rng: np.random.Generator,
    ) -> tuple[IslandStatus, str]:
        counters = self._counters
        options = self.options
        schedule = ReportSchedule(options.front_every, options.resend_every, options.heartbeat_every,
                                  every_tick=settings.mixes is MixMode.ADAPTIVE)
        changed = False  # since the last report tick
        while not self._stop.is_set():
            began, began_cpu = time.perf_counter(), time.thread_time()
            report = engine.step()
            stepped, stepped_cpu = time.perf_counter(), time.thread_time()
            changed = changed or report.front_changed
            self._handle_control(keys)
            self._handle_migrants(keys, engine, dims)
            generation = report.generation
            if settings.migrants > 0 and generation > 0 and generation % settings.migration_interval == 0:
                self._emigrate(session, keys, engine, settings, rng, generation)
            finished = generation >= settings.max_generations
            if generation % settings.report_interval == 0 and not finished:
                kind = schedule.tick(changed, resend=self._view.resend_front)
                changed = False
                if kind == "all":
                    self._view.resend_front = False
                if kind != "skip":
                    self._report(session, keys, engine, IslandStatus.RUNNING, plans=kind)
            ended, ended_cpu = time.perf_counter(), time.thread_time()
            counters.busy_s += ended - began
            counters.messaging_s += ended - stepped
            counters.busy_cpu_s += ended_cpu - began_cpu
            counters.messaging_cpu_s += ended_cpu - stepped_cpu
            if finished:
                return IslandStatus.FINISHED, "generation limit"
            self._apply_order(engine, generation, self._view.orders.get(self.island_id))
            view = self._view
            if view.stop_reason is not None:
                return IslandStatus.STOPPED, view.stop_reason
            if not view.coordinator_alive and view.coordinator_lost_at is not None:
                if time.monotonic() - view.coordinator_lost_at > settings.coordinator_timeout_s:
                    return IslandStatus.STOPPED, "coordinator gone"
        return IslandStatus.STOPPED, self._stop_reason

    # -- the loop of a sync run ---------------------------------------------------------------
    def _loop_sync(
        self,
        session: Session,
        keys: RunKeys,
        engine: Engine,
        settings: RunSettings,
        dims: Dims,
        rng: np.random.Generator,
    ) -> tuple[IslandStatus, str]:
        """The loop of a sync run (module docstring). Reports go out only at epoch ends, each with
        the whole front: the coordinator merges them per epoch in slot order, and a whole front
        does not depend on which earlier report it saw."""
        view = self._view
        me = self.island_id
        # The starting topology, frozen: a membership change after the start is a fault the
        # coordinator records, and following it here would make migration depend on timing.
        members = view.islands
        senders = in_neighbours(view.topology, members, me) if settings.migrants > 0 else ()
        sync = IslandSync(members, view.topology, senders, settings.migration_interval, settings.max_generations)
        self._sync = sync
        if me not in members:
            self._degrade(0, "this island is not in the run's starting topology")
        counters = self._counters
        while not self._stop.is_set():
            began, began_cpu = time.perf_counter(), time.thread_time()
            report = engine.step()
            stepped, stepped_cpu = time.perf_counter(), time.thread_time()
            waited_s = 0.0
            self._handle_control(keys)
            self._collect_migrants(keys, dims, sync)
            generation = report.generation
            epoch = sync.epoch_of(generation)
            if not view.reproducible:
                self._degrade(epoch, "the coordinator says the run is no longer reproducible")
            finished = generation >= settings.max_generations
            outcome: tuple[IslandStatus, str] | None = None
            if is_epoch_end(generation, settings.migration_interval, settings.max_generations) and not finished:
                outcome, waited_s = self._end_epoch(session, keys, engine, settings, dims, rng, generation)
            elif sync.degraded:
                self._immigrate(engine, sync.migrants.take_all())
                self._apply_order(engine, generation, view.orders.get(me))
            ended, ended_cpu = time.perf_counter(), time.thread_time()
            # Time spent waiting at an epoch is neither search nor messaging: it is `sync_wait_s`.
            counters.busy_s += ended - began - waited_s
            counters.messaging_s += ended - stepped - waited_s
            counters.busy_cpu_s += ended_cpu - began_cpu
            counters.messaging_cpu_s += ended_cpu - stepped_cpu
            if outcome is not None:
                return outcome
            if finished:
                return IslandStatus.FINISHED, "generation limit"
            if view.stop_reason is not None:
                return IslandStatus.STOPPED, view.stop_reason
            if self._coordinator_gone(settings):
                return IslandStatus.STOPPED, "coordinator gone"
        return IslandStatus.STOPPED, self._stop_reason

    def _end_epoch(
        self,
        session: Session,
        keys: RunKeys,
        engine: Engine,
        settings: RunSettings,
        dims: Dims,
        rng: np.random.Generator,
        generation: int,
    ) -> tuple[tuple[IslandStatus, str] | None, float]:
        """The end of an epoch that is not the run's last: hear the coordinator's word on the
        previous epoch (stop here?), send this epoch's migrants and report, then wait for this
        epoch's migrants and apply them in slot order. Returns why the island stops (or None)
        and the seconds it waited."""
        sync = self._sync
        assert sync is not None
        view = self._view
        epoch = sync.epoch_of(generation)
        timeout_s = settings.sync_timeout_s
        waited_s = 0.0
        if not sync.degraded and epoch > 1:
            # One epoch of lookahead: the coordinator had a whole epoch to merge the previous
            # one, so this wait is usually none, and every island stops at the same epoch.
            outcome, spent = self._wait_sync(keys, dims, settings, lambda: view.closed_epoch >= epoch - 1)
            waited_s += spent
            if outcome == "stop":
                return self._why_stopped(settings), waited_s
            if outcome == "timeout":
                self._degrade(epoch, f"no word from the coordinator on epoch {epoch - 1} within {timeout_s:g} s")
            if outcome == "abandoned":
                self._degrade(epoch, "the coordinator says the run is no longer reproducible")
        if view.stop_epoch is not None and (view.stop_epoch < epoch or sync.degraded):
            return (IslandStatus.STOPPED, f"coordinator: {view.stop_epoch_reason}"), waited_s
        # The switch this epoch applies: the order decided at epoch - 1 or before, taken now that
        # the word on epoch - 1 is here and before this island's report lets the coordinator
        # decide again (an order of this epoch would replace it in the view meanwhile).
        order = view.orders.get(self.island_id)
        if order is not None and not sync.degraded and not 0 < order.epoch <= epoch - 1:
            order = None
        if settings.migrants > 0:
            if sync.degraded:
                self._emigrate(session, keys, engine, settings, rng, generation)
            else:
                self._emigrate_sync(session, keys, engine, settings, rng, generation)
        self._report(session, keys, engine, IslandStatus.RUNNING, plans="all")
        if not sync.degraded and sync.in_neighbours:
            outcome, spent = self._wait_sync(
                keys, dims, settings, lambda: sync.migrants.complete(epoch, sync.in_neighbours))
            waited_s += spent
            if outcome == "stop":
                return self._why_stopped(settings), waited_s
            if outcome == "timeout":
                missing = ", ".join(sync.migrants.missing(epoch, sync.in_neighbours))
                self._degrade(epoch, f"no migrants from {missing} for epoch {epoch} within {timeout_s:g} s")
            if outcome == "abandoned":
                self._degrade(epoch, "the coordinator says the run is no longer reproducible")
        self._immigrate(engine, sync.migrants.take_all() if sync.degraded else sync.migrants.take(epoch))
        self._apply_order(engine, generation, view.orders.get(self.island_id) if sync.degraded else order)
        return None, waited_s

    def _apply_order(self, engine: Engine, generation: int, order: MixOrder | None) -> None:
        """Switch the engine's mix as ordered, between generations (population and archive
        stay); an order is applied once."""
        if order is None or order.seq <= self._applied_order:
            return
        self._applied_order = order.seq
        if order.mix == self.mix:
            return
        engine.set_mix(order.mix)
        log.info("event=mix_switched run=%s island=%s generation=%d from=%s to=%s", self.run_id, self.island_id,
                 generation + 1, self.mix, order.mix)
        self.mix = order.mix
        self._mix_since = generation + 1

    def _wait_sync(
        self, keys: RunKeys, dims: Dims, settings: RunSettings, condition: Callable[[], bool]
    ) -> tuple[Literal["ready", "timeout", "abandoned", "stop"], float]:
        """Wait, at most `sync_timeout_s`, until `condition()` holds ("ready"), handling control
        messages and holding migrants meanwhile; "abandoned" when the coordinator says the run
        is no longer reproducible, "stop" when the island must stop. Also the seconds waited."""
        sync = self._sync
        assert sync is not None
        view = self._view
        began = time.perf_counter()
        deadline = time.monotonic() + settings.sync_timeout_s
        outcome: Literal["ready", "timeout", "abandoned", "stop"]
        while True:
            if condition():
                outcome = "ready"
                break
            if self._stop.is_set() or view.stop_reason is not None or self._coordinator_gone(settings):
                outcome = "stop"
                break
            if not view.reproducible:
                outcome = "abandoned"
                break
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                outcome = "timeout"
                break
            self._wake.wait(min(remaining, 0.25))
            self._wake.clear()  # before draining, so a message arriving meanwhile wakes us again
            self._handle_control(keys)
            self._collect_migrants(keys, dims, sync)
        spent = time.perf_counter() - began
        sync.wait_s += spent
        return outcome, spent

    def _degrade(self, epoch: int, reason: str) -> None:
        """The island's first fault: it records it (its reports carry it) and from now on waits no
        more, migrating as an asynchronous island."""
        assert self._sync is not None
        if self._sync.degrade(epoch, reason):
            log.warning("event=sync_broken run=%s island=%s epoch=%d reason=%r", self.run_id, self.island_id, epoch, reason)

    def _why_stopped(self, settings: RunSettings) -> tuple[IslandStatus, str]:
        if self._view.stop_reason is not None:
            return IslandStatus.STOPPED, self._view.stop_reason
        if self._coordinator_gone(settings):
            return IslandStatus.STOPPED, "coordinator gone"
        return IslandStatus.STOPPED, self._stop_reason

    def _coordinator_gone(self, settings: RunSettings) -> bool:
        view = self._view
        return (not view.coordinator_alive and view.coordinator_lost_at is not None
                and time.monotonic() - view.coordinator_lost_at > settings.coordinator_timeout_s)

    def _collect_migrants(self, keys: RunKeys, dims: Dims, sync: IslandSync) -> None:
        """Decode the migrants that arrived and hold them by epoch (sync runs)."""
        for _, key, payload in self._migrants.drain(self.options.migrant_inbox):
            try:
                message = self._decode_migrants(keys, key, payload, dims)
            except ProtocolError as error:
                self.drops.record(error, key=key)
                continue
            sync.migrants.add(sync.epoch_of(message.generation), message.sender, message.plans.genomes)
            self._counters.migrants_received += len(message.plans)

    def _decode_migrants(self, keys: RunKeys, key: str, payload: bytes, dims: Dims) -> MigrantsMessage:
        ends = keys.ends_of_migrants(key)
        message = MigrantsMessage.decode(payload, run=keys.run, dims=dims)
        if ends is None or ends != (self.island_id, message.sender) or message.to != self.island_id:
            raise ProtocolError(DropReason.KEY.value, f"{message.sender} -> {message.to} on {key}")
        return message

    @staticmethod
    def _immigrate(engine: Engine, batches: list[Genomes]) -> None:
        if batches:
            engine.immigrate(Genomes.concat(batches) if len(batches) > 1 else batches[0])

    def _emigrate_sync(
        self,
        session: Session,
        keys: RunKeys,
        engine: Engine,
        settings: RunSettings,
        rng: np.random.Generator,
        generation: int,
    ) -> None:
        """This epoch's migrants to the in-neighbours' mirror (`sync_targets`) of the starting
        topology; an empty batch where the random topology drew someone else."""
        sync = self._sync
        assert sync is not None
        plans = engine.emigrants(settings.migrants)
        empty = plans.take(slice(0, 0))
        for target, carries in sync_targets(sync.topology, sync.members, self.island_id, rng):
            batch = plans if carries else empty
            payload = MigrantsMessage(keys.run, self.island_id, target, generation, batch).encode()
            self._publisher(session, keys.migrants(target, self.island_id)).put(payload)
            self._counters.migrants_sent += len(batch)
            self._counters.messages_sent += 1
            self._counters.bytes_sent += len(payload)

    def _handle_control(self, keys: RunKeys) -> None:
        view = self._view
        for tag, key, payload in self._control.drain(self.options.control_inbox):
            if tag == "coordinator":
                alive = payload == b"1"
                if alive != view.coordinator_alive:
                    log.info("event=coordinator_%s run=%s island=%s", "back" if alive else "lost", keys.run, self.island_id)
                    view.resend_front = view.resend_front or alive
                view.coordinator_alive = alive
                view.coordinator_lost_at = None if alive else time.monotonic()
                continue
            try:
                if tag == "mission":
                    MissionMessage.decode(payload, run=keys.run)  # already joined: only checked
                elif key == keys.ctl_stop:
                    stop = StopMessage.decode(payload, run=keys.run)
                    view.stop_reason = f"coordinator: {stop.reason}"
                elif key == keys.ctl_topology:
                    topology = TopologyMessage.decode(payload, run=keys.run)
                    if topology.epoch >= view.epoch:
                        view.epoch, view.topology, view.islands = topology.epoch, topology.topology, topology.islands
                    view.started = view.started or topology.started
                    view.take_orders(topology.orders)
                elif key == keys.ctl_epoch:
                    word = EpochMessage.decode(payload, run=keys.run)
                    # Words only move forward: a late copy of an older one changes nothing.
                    view.closed_epoch = max(view.closed_epoch, word.closed)
                    if word.stop_epoch is not None and view.stop_epoch is None:
                        view.stop_epoch, view.stop_epoch_reason = word.stop_epoch, word.reason
                    view.reproducible = view.reproducible and word.reproducible
                    view.take_orders(word.orders)
                else:
                    raise ProtocolError(DropReason.KIND.value, f"nothing is expected on {key}")
            except ProtocolError as error:
                self.drops.record(error, key=key)

    def _handle_migrants(self, keys: RunKeys, engine: Engine, dims: Dims) -> None:
        arrived: list[Genomes] = []
        for _, key, payload in self._migrants.drain(self.options.migrant_inbox):
            try:
                message = self._decode_migrants(keys, key, payload, dims)
            except ProtocolError as error:
                self.drops.record(error, key=key)
                continue
            arrived.append(message.plans.genomes)
            self._counters.migrants_received += len(message.plans)
        if arrived:
            engine.immigrate(Genomes.concat(arrived) if len(arrived) > 1 else arrived[0])

    def _publisher(self, session: Session, key: str) -> Publisher:
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = session.declare_publisher(key, congestion_control=BLOCK, encoding=message_encoding())
            self._publishers[key] = publisher
        return publisher

    def _emigrate(
        self,
        session: Session,
        keys: RunKeys,
        engine: Engine,
        settings: RunSettings,
        rng: np.random.Generator,
        generation: int,
    ) -> None:
        view = self._view
        targets = neighbours(view.topology, view.islands, self.island_id, rng)
        if not targets:
            return
        plans = engine.emigrants(settings.migrants)
        for target in targets:
            payload = MigrantsMessage(keys.run, self.island_id, target, generation, plans).encode()
            self._publisher(session, keys.migrants(target, self.island_id)).put(payload)
            self._counters.migrants_sent += len(plans)
            self._counters.messages_sent += 1
            self._counters.bytes_sent += len(payload)

    def _report(
        self, session: Session, keys: RunKeys, engine: Engine, status: IslandStatus, *, plans: Literal["none", "new", "all"]
    ) -> None:
        """Send progress and, per `plans`, no plans, the plans new to the front since the last
        report, or the whole front (`complete`)."""
        report = engine.report()
        counters = self._counters
        counters.reports += 1
        sync = self._sync
        progress = IslandProgress(
            generation=report.generation,
            evaluations=report.evaluations,
            front_size=report.front_size,
            valid_plans=report.valid_plans,
            first_valid_generation=report.first_valid_generation,
            stalled_generations=report.stalled_generations,
            converged=report.converged,
            migrants_sent=counters.migrants_sent,
            migrants_received=counters.migrants_received,
            messages_sent=counters.messages_sent + 1,
            bytes_sent=counters.bytes_sent,
            busy_s=counters.busy_s,
            messaging_s=counters.messaging_s,
            busy_cpu_s=counters.busy_cpu_s,
            messaging_cpu_s=counters.messaging_cpu_s,
            dropped=self.drops.as_dict(),
            sync_wait_s=sync.wait_s if sync is not None else 0.0,
            # As a one-island summary has them: restarts only when the run may restart.
            restarts=report.restarts if engine.settings.restart_after else None,
            seeding=_seeding_figures(engine.seeding),
        )
        assert self.mix is not None
        batch: PlanBatch | None = None
        if plans != "none":
            front = engine.front()
            front_keys = [bytes(k) for k in plan_keys(front.genomes)]
            if plans == "all":
                batch = front
            else:
                new = [i for i, k in enumerate(front_keys) if k not in self._sent_keys]
                batch = front.take(np.asarray(new, dtype=np.int64)) if new else None
            self._sent_keys = frozenset(front_keys)
        message = FrontMessage(keys.run, self.island_id, counters.reports, status, self.mix, progress, batch, plans == "all",
                               epoch=sync.epoch_of(report.generation) if sync is not None else None,
                               broken=sync.broken if sync is not None else None, mix_since=self._mix_since)
        payload = message.encode()
        self._publisher(session, keys.front(self.island_id)).put(payload)
        counters.messages_sent += 1
        counters.bytes_sent += len(payload)
        self._last_progress = progress


def _refuse_migration_overrides(overrides: IslandOverrides) -> None:
    """A sync run's islands must migrate alike: epochs, migrants and topology are the run's."""
    given = [name for name in ("migration_interval", "migrants", "topology") if getattr(overrides, name) is not None]
    if given:
        raise IslandError(f"this run is in sync mode: its {', '.join(given)} cannot be overridden by an island")


def _engine_settings(settings: RunSettings) -> EngineSettings:
    """The engine's part of the run settings (RunSettings carries every EngineSettings field)."""
    return EngineSettings(**{name: getattr(settings, name) for name in EngineSettings.__dataclass_fields__})


def _mission_of(message: MissionMessage) -> Mission:
    """The Mission of a mission message; ProtocolError(`mission`) if it does not load, or
    `shape` if its sizes are not the ones the message announces."""
    from common.files.mission_file import mission_from_dict

    try:
        mission = mission_from_dict(message.mission, f"mission of run {message.run}")
    except MissionError as error:
        raise ProtocolError(DropReason.MISSION.value, str(error)[:500]) from None
    except (TypeError, ValueError, KeyError, AttributeError, IndexError) as error:
        raise ProtocolError(DropReason.MISSION.value, f"{type(error).__name__}: {error}") from None
    if Dims.of_mission(mission) != message.dims:
        raise ProtocolError(DropReason.SHAPE.value, f"mission sizes {Dims.of_mission(mission)} differ from {message.dims}")
    return mission


def _seeding_figures(seeding: SeedResult | None) -> SeedingFigures | None:
    """The figures of an engine's CP-SAT seeding its reports carry (None: seeding off)."""
    if seeding is None:
        return None
    return SeedingFigures(len(seeding.genomes), seeding.valid, seeding.greedy_valid, seeding.statuses,
                          seeding.wall_s, seeding.deterministic_s)
