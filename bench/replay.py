"""Replay islands for coordinator benchmarks (issue 13, part 4): record once what real islands
send, then join a real coordinator and send it again at the recorded pace.

`record_traces` runs K engines of one mission in lockstep in one process, with ring migration
as the run settings say (every `migration_interval` generations, `migrants` plans to the next
engine), and keeps per engine and generation the CPU time of the step (the pace of an island
that has a core of its own), the progress, and the front (as indices into a pool that holds each
plan once). `report_stream` derives from that what `island.worker.IslandWorker` sends, for any
report interval, by the islands' own `island.reporting.ReportSchedule`: at every report tick
(every `report_interval` generations) the plans new to the front when it changed (at most every
`front_every` ticks), the whole front every `resend_every` ticks if it changed since, a
heartbeat after `heartbeat_every` silent ticks, or nothing.

`ReplayIsland` joins as a real island does (subscribers first, the mission query with its id
until an ok reply, then its liveliness token, then waits for a `started` topology), encodes its
whole report stream before the start, and puts each report at its recorded time; on `stop` it
sends a last complete report. It runs no engine: it costs a put per report, so that many of
them fit on one machine beside the coordinator they measure.
"""
from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import msgpack
import numpy as np
import zenoh

from common.bus.keys import RunKeys
from common.bus.wire import (
    ENCODING,
    Dims,
    DropCounter,
    DropReason,
    FrontMessage,
    IslandProgress,
    IslandStatus,
    MissionMessage,
    RunSettings,
    StopMessage,
    TopologyMessage,
    pack_plans,
    unpack_plans,
    unpack_progress,
)
from common.bus.zenoh_config import peer
from common.errors import ProtocolError
from common.fitness.evaluator import Fitness
from common.fitness.scales import archive_spec_for
from common.mission.encoding import PlanBatch
from common.search.pareto import plan_keys
from common.search.strategies import StrategyMix, all_mixes
from coordinator.mixes import island_seed
from island.engine import Engine, EngineSettings
from island.reporting import ReportSchedule

__all__ = ["TRACE_FORMAT", "Trace", "TraceFile", "record_traces", "Report", "report_stream", "ReplayOptions", "ReplayResult",
           "ReplayIsland", "sent_indices", "run_group", "group_main"]

log = logging.getLogger(__name__)

TRACE_FORMAT = "wrnsga-replay-traces/2"
NONE, NEW, ALL = 0, 1, 2  # which plans a report carries (island.worker: plans="none" | "new" | "all")
_BLOCK = zenoh.CongestionControl.BLOCK


@dataclass(frozen=True)
class Trace:
    """One recorded island, generation by generation. pool: every plan that was ever in its
    front; per generation g: step_cpu_s[g] (s of CPU of `Engine.step`), progress[g],
    front_changed[g], fronts[g] (int32 indices into `pool`: the front after the generation)."""

    mix: StrategyMix
    seed: int
    pool: PlanBatch
    step_cpu_s: np.ndarray
    progress: list[IslandProgress]
    front_changed: np.ndarray
    fronts: list[np.ndarray]

    @property
    def generations(self) -> int:
        return len(self.fronts)

    def plans_of(self, indices: np.ndarray) -> PlanBatch:
        return self.pool.take(np.asarray(indices, dtype=np.int64))


@dataclass(frozen=True)
class TraceFile:
    """The traces of one mission and its run settings (msgpack file, format `TRACE_FORMAT`)."""

    mission: str
    settings: RunSettings
    traces: list[Trace]

    def save(self, path: Path) -> None:
        def ints(a: np.ndarray) -> bytes:
            return np.ascontiguousarray(a, dtype="<i4").tobytes()

        document = {
            "format": TRACE_FORMAT,
            "mission": self.mission,
            "settings": self.settings.to_wire(),
            "traces": [
                {"mix": str(t.mix), "seed": t.seed, "pool": pack_plans(t.pool),
                 "step_cpu_s": np.ascontiguousarray(t.step_cpu_s, dtype="<f8").tobytes(),
                 "progress": [p.to_wire() for p in t.progress], "front_changed": ints(t.front_changed),
                 "fronts": [ints(f) for f in t.fronts]}
                for t in self.traces
            ],
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_bytes(msgpack.packb(document, use_bin_type=True))
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path, dims: Dims) -> "TraceFile":
        document = msgpack.unpackb(path.read_bytes(), raw=False)
        if document.get("format") != TRACE_FORMAT:
            raise ValueError(f"{path}: expected format {TRACE_FORMAT}, got {document.get('format')!r}")

        def ints(b: bytes) -> np.ndarray:
            return np.frombuffer(b, dtype="<i4").astype(np.int32)

        traces = [
            Trace(StrategyMix.parse(t["mix"]), int(t["seed"]), unpack_plans(t["pool"], dims, "trace.pool"),
                  np.frombuffer(t["step_cpu_s"], dtype="<f8").copy(), [unpack_progress(p) for p in t["progress"]],
                  ints(t["front_changed"]).astype(bool), [ints(f) for f in t["fronts"]])
            for t in document["traces"]
        ]
        return cls(str(document["mission"]), RunSettings.from_plain(document["settings"]), traces)


class _Recorder:
    """One engine's generations: CPU time, progress, and its front as indices into a pool."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.pool_index: dict[bytes, int] = {}
        self.pool_parts: list[PlanBatch] = []
        self.busy_cpu_s = 0.0
        self.migrants_sent = self.migrants_received = 0
        self.step_cpu_s: list[float] = []
        self.progress: list[IslandProgress] = []
        self.front_changed: list[bool] = []
        self.fronts: list[np.ndarray] = []

    def step(self) -> None:
        began = time.thread_time()
        report = self.engine.step()
        cpu = time.thread_time() - began
        self.busy_cpu_s += cpu
        self.step_cpu_s.append(cpu)
        front = self.engine.front()
        keys = [bytes(k) for k in plan_keys(front.genomes)]
        fresh = [i for i, k in enumerate(keys) if k not in self.pool_index]
        for i in fresh:
            self.pool_index[keys[i]] = len(self.pool_index)
        if fresh:
            self.pool_parts.append(front.take(np.asarray(fresh, dtype=np.int64)))
        self.fronts.append(np.asarray([self.pool_index[k] for k in keys], dtype=np.int32))
        self.front_changed.append(report.front_changed)
        self.progress.append(IslandProgress(
            generation=report.generation, evaluations=report.evaluations, front_size=report.front_size,
            valid_plans=report.valid_plans, first_valid_generation=report.first_valid_generation,
            stalled_generations=report.stalled_generations, converged=report.converged,
            migrants_sent=self.migrants_sent, migrants_received=self.migrants_received,
            busy_s=self.busy_cpu_s, busy_cpu_s=self.busy_cpu_s))

    def trace(self) -> Trace:
        pool = PlanBatch.concat(self.pool_parts) if self.pool_parts else self.engine.front().take(slice(0, 0))
        return Trace(self.engine.mix, self.engine.seed, pool, np.asarray(self.step_cpu_s), self.progress,
                     np.asarray(self.front_changed, dtype=bool), self.fronts)


def record_traces(fitness: Fitness, mission_name: str, settings: RunSettings, traces: int, generations: int,
                  seed: int = 1, progress: Callable[[int], None] | None = None) -> TraceFile:
    """Run `traces` engines (mixes in `all_mixes()` order, seeds as the coordinator derives them
    from `seed` and the slot) for `generations` generations each, in lockstep with ring migration,
    and record them. `settings.epsilon` None: the mission's defaults."""
    spec = archive_spec_for(fitness, settings.archive, settings.epsilon)
    settings = replace(settings, epsilon=spec.epsilon)
    engine_settings = EngineSettings(**{name: getattr(settings, name) for name in EngineSettings.__dataclass_fields__})
    mixes = all_mixes()
    recorders = [_Recorder(Engine(fitness, mixes[k % len(mixes)], engine_settings, island_seed(seed, k)))
                 for k in range(traces)]
    for generation in range(generations):
        for recorder in recorders:
            recorder.step()
        if traces > 1 and settings.migrants > 0 and generation > 0 and generation % settings.migration_interval == 0:
            outgoing = [r.engine.emigrants(settings.migrants) for r in recorders]
            for k, plans in enumerate(outgoing):
                target = recorders[(k + 1) % traces]
                target.engine.immigrate(plans.genomes)
                recorders[k].migrants_sent += len(plans)
                target.migrants_received += len(plans)
        if progress is not None:
            progress(generation)
    return TraceFile(mission_name, settings, [r.trace() for r in recorders])


@dataclass(frozen=True, slots=True)
class Report:
    """One report of a stream: due `at_s` after the start; `kind` NONE, NEW or ALL; `plans` and
    `front` are pool indices (the plans it carries; the front at its generation)."""

    at_s: float
    progress: IslandProgress
    kind: int
    plans: np.ndarray
    front: np.ndarray


def report_stream(trace: Trace, duration_s: float, speed: float = 1.0, report_interval: int = 1,
                  schedule: ReportSchedule | None = None) -> list[Report]:
    """The reports an island of this trace sends in its first `duration_s` (island/worker.py
    `_loop` and `_report`, with `schedule`, default the islands' own). Past the recording the
    island is converged: its front stays, its generations take the mean time of the last 50
    recorded ones."""
    schedule = schedule or ReportSchedule()
    empty = np.zeros(0, dtype=np.int32)
    tail_pace_s = float(np.mean(trace.step_cpu_s[-50:]))
    last = trace.progress[-1]
    offspring = (last.evaluations - trace.progress[0].evaluations) / max(1, trace.generations - 1)
    reports: list[Report] = []
    elapsed = 0.0
    changed = False
    sent: set[int] = set()
    generation = 0
    while True:
        if generation < trace.generations:
            elapsed += float(trace.step_cpu_s[generation]) / speed
            progress, front = trace.progress[generation], trace.fronts[generation]
            changed = changed or bool(trace.front_changed[generation])
        else:
            elapsed += tail_pace_s / speed
            extra = generation - trace.generations + 1
            progress = replace(last, generation=last.generation + extra,
                               evaluations=last.evaluations + int(offspring * extra),
                               stalled_generations=last.stalled_generations + extra)
            front = trace.fronts[-1]
        if elapsed > duration_s:
            return reports
        if generation % report_interval == 0:
            choice = schedule.tick(changed)
            changed = False
            kind, plans = NONE, empty
            if choice == "all":
                kind, plans = ALL, front
            elif choice == "new":
                kind = NEW
                plans = np.asarray([i for i in front if int(i) not in sent], dtype=np.int32)
            if kind != NONE:
                sent = {int(i) for i in front}
            if choice != "skip":
                reports.append(Report(elapsed, replace(progress, messages_sent=len(reports) + 1), kind, plans, front))
        generation += 1


# ---------------------------------------------------------------------------------------------
# Replaying


@dataclass(frozen=True, slots=True)
class ReplayOptions:
    """endpoint: the coordinator's; duration_s: how much of the stream to prepare (the reports due
    in that many seconds after the start, plus `margin_s`); speed: 2 sends twice as fast as
    recorded; report_interval: generations between reports (RunSettings.report_interval);
    start_jitter_s: the first report comes after a random delay up to this (real islands drift
    apart); mesh: listen on 127.0.0.1 too, so that islands form a full mesh through gossip as
    real ones do (else they reach only the coordinator)."""

    endpoint: str
    run: str
    island: str
    duration_s: float
    speed: float = 1.0
    report_interval: int = 1
    margin_s: float = 15.0
    start_jitter_s: float = 0.05
    mesh: bool = False
    join_timeout_s: float = 120.0
    query_timeout_s: float = 5.0
    stop_timeout_s: float = 120.0
    coordinator_timeout_s: float = 10.0
    seed: int = 0

    def stream(self, trace: Trace) -> list[Report]:
        return report_stream(trace, self.duration_s + self.margin_s, self.speed, self.report_interval)


@dataclass(slots=True)
class ReplayResult:
    """What one replay island did: its slot and `trace` index, `steps` reports of its stream put
    (plus the last report when `final_sent`), bytes, how late the puts were (s)."""

    island: str
    slot: int = -1
    trace: int = -1
    steps: int = 0
    messages_sent: int = 0
    bytes_sent: int = 0
    final_sent: bool = False
    max_lag_s: float = 0.0
    mean_lag_s: float = 0.0
    stream_exhausted: bool = False
    stop_reason: str | None = None
    control_dropped: dict[str, int] = field(default_factory=dict)
    join_s: float = 0.0
    encode_s: float = 0.0

    def as_dict(self) -> dict[str, object]:
        return {name: getattr(self, name) for name in self.__slots__}  # type: ignore[attr-defined]


class ReplayIsland:
    """`ReplayIsland(options, traces).run(on_event)`: join, replay, send the last report, leave.
    `on_event(name, data)` hears "joined" and "started" (from the island's thread). Unlike a
    real island it does not resend its whole front when the coordinator's token comes back."""

    def __init__(self, options: ReplayOptions, traces: TraceFile) -> None:
        self.options = options
        self.traces = traces
        self.drops = DropCounter()
        self.result = ReplayResult(options.island)
        self._control: queue.Queue[tuple[str, str, bytes]] = queue.Queue(maxsize=256)
        self._started = False
        self._stop_reason: str | None = None
        self._coordinator_lost_at: float | None = None

    def _enqueue(self, tag: str, key: str, payload: bytes) -> None:  # callbacks only enqueue
        try:
            self._control.put_nowait((tag, key, payload))
        except queue.Full:
            self.drops.record(DropReason.OVERFLOW, key=key)

    def _handle(self, keys: RunKeys, tag: str, key: str, payload: bytes) -> None:
        if tag == "coordinator":
            self._coordinator_lost_at = None if payload == b"1" else time.monotonic()
            return
        try:
            if key == keys.ctl_stop:
                self._stop_reason = "coordinator: " + StopMessage.decode(payload, run=keys.run).reason
            elif key == keys.ctl_topology and not self._started:
                self._started = TopologyMessage.decode(payload, run=keys.run).started
        except ProtocolError as error:
            self.drops.record(error, key=key)

    def _drain(self, keys: RunKeys) -> None:
        for _ in range(self._control.maxsize):
            try:
                self._handle(keys, *self._control.get_nowait())
            except queue.Empty:
                break

    def _wait(self, keys: RunKeys, until: float) -> None:
        """Handle control messages until `until` (monotonic s), a stop, or the coordinator's
        absence past its timeout; those already queued at least once, even when `until` has
        passed (a late island still hears `stop`, as a real one does every generation)."""
        self._drain(keys)
        while self._stop_reason is None:
            now = time.monotonic()
            lost = self._coordinator_lost_at
            if lost is not None and now - lost > self.options.coordinator_timeout_s:
                self._stop_reason = "coordinator gone"
                return
            if now >= until:
                return
            try:
                item = self._control.get(timeout=min(until - now, 0.5))
            except queue.Empty:
                continue
            self._handle(keys, *item)
            self._drain(keys)

    def _join(self, session: zenoh.Session, keys: RunKeys) -> MissionMessage:
        """island/worker.py `_join`: ask for the mission and this island's assignment until an
        ok reply."""
        selector = f"{keys.mission}?island={self.options.island}"
        deadline = time.monotonic() + self.options.join_timeout_s
        wait_s = 0.1
        while time.monotonic() < deadline:
            for reply in session.get(selector, timeout=self.options.query_timeout_s):
                if reply.ok is None:
                    continue
                try:
                    message = MissionMessage.decode(reply.ok.payload.to_bytes(), run=keys.run)
                except ProtocolError as error:
                    self.drops.record(error, key=keys.mission)
                    continue
                if message.assignment is not None and message.assignment.island == self.options.island:
                    return message
            time.sleep(wait_s)
            wait_s = min(1.0, wait_s * 2)
        raise TimeoutError(f"island {self.options.island}: no mission from run {keys.run} within "
                           f"{self.options.join_timeout_s:g} s")

    def _encode(self, keys: RunKeys, trace: Trace, mix: StrategyMix, stream: Sequence[Report]) -> list[bytes]:
        me = self.options.island
        return [
            FrontMessage(keys.run, me, i + 1, IslandStatus.RUNNING, mix, report.progress,
                         trace.plans_of(report.plans) if report.kind != NONE and len(report.plans) else None,
                         report.kind == ALL).encode()
            for i, report in enumerate(stream)
        ]

    def run(self, on_event: Callable[[str, dict[str, object]], None] | None = None) -> ReplayResult:
        options, result = self.options, self.result
        keys = RunKeys(options.run)
        listen = ("tcp/127.0.0.1:0",) if options.mesh else ()
        began = time.monotonic()
        with zenoh.open(zenoh.Config.from_json5(peer(listen=listen, connect=(options.endpoint,)))) as session:
            # Subscribers first, the token last (docs/ZENOH.md), as island/worker.py does.
            session.declare_subscriber(keys.ctl_all, lambda s: self._enqueue("ctl", str(s.key_expr), s.payload.to_bytes()))
            session.declare_subscriber(keys.mission, lambda s: None)  # published once at the start
            session.liveliness().declare_subscriber(
                keys.alive_coordinator,
                lambda s: self._enqueue("coordinator", str(s.key_expr), b"1" if s.kind == zenoh.SampleKind.PUT else b"0"),
                history=True)
            welcome = self._join(session, keys)
            assert welcome.assignment is not None
            slot = welcome.assignment.slot
            trace_index = slot % len(self.traces.traces)
            trace = self.traces.traces[trace_index]
            result.slot, result.trace = slot, trace_index
            result.join_s = time.monotonic() - began
            encode_began = time.monotonic()
            stream = options.stream(trace)
            payloads = self._encode(keys, trace, welcome.assignment.mix, stream)
            result.encode_s = time.monotonic() - encode_began
            publisher = session.declare_publisher(keys.front(options.island), congestion_control=_BLOCK,
                                                  encoding=zenoh.Encoding(ENCODING))
            token = session.liveliness().declare_token(keys.alive_island(options.island))
            if on_event is not None:
                on_event("joined", {"island": options.island, "slot": slot})
            try:
                while not self._started and self._stop_reason is None:
                    self._wait(keys, time.monotonic() + 0.5)
                if self._stop_reason is None:
                    self._replay(keys, publisher, payloads, stream, on_event)
                    if self._stop_reason is None:
                        result.stream_exhausted = True
                        self._wait(keys, time.monotonic() + options.stop_timeout_s)
                    self._final(keys, publisher, trace, welcome.assignment.mix, stream)
            finally:
                token.undeclare()
        result.stop_reason = self._stop_reason
        result.control_dropped = self.drops.as_dict()
        return result

    def _replay(self, keys: RunKeys, publisher: zenoh.Publisher, payloads: Sequence[bytes], stream: Sequence[Report],
                on_event: Callable[[str, dict[str, object]], None] | None) -> None:
        result = self.result
        rng = np.random.default_rng([self.options.seed, result.slot])
        start = time.monotonic() + float(rng.uniform(0.0, self.options.start_jitter_s))
        if on_event is not None:
            on_event("started", {"island": self.options.island})
        lag_total = 0.0
        for payload, report in zip(payloads, stream):
            due = start + report.at_s
            self._wait(keys, due)
            if self._stop_reason is not None:
                break
            lag = time.monotonic() - due
            lag_total += lag
            result.max_lag_s = max(result.max_lag_s, lag)
            publisher.put(payload)
            result.steps += 1
            result.messages_sent += 1
            result.bytes_sent += len(payload)
        result.mean_lag_s = lag_total / max(1, result.steps)

    def _final(self, keys: RunKeys, publisher: zenoh.Publisher, trace: Trace, mix: StrategyMix,
               stream: Sequence[Report]) -> None:
        """The last report, as a real island sends it: status stopped and the whole front."""
        result = self.result
        if result.steps == 0:
            return
        last = stream[result.steps - 1]
        message = FrontMessage(keys.run, self.options.island, result.steps + 1, IslandStatus.STOPPED, mix,
                               last.progress, trace.plans_of(last.front), True)
        payload = message.encode()
        publisher.put(payload)
        result.messages_sent += 1
        result.bytes_sent += len(payload)
        result.final_sent = True


def sent_indices(stream: Sequence[Report], result: ReplayResult) -> np.ndarray:
    """Pool indices of every plan a replay island sent: its first `result.steps` reports and
    its last report."""
    parts = [r.plans for r in stream[:result.steps]]
    if result.final_sent and result.steps:
        parts.append(stream[result.steps - 1].front)
    return np.unique(np.concatenate(parts)) if parts else np.zeros(0, dtype=np.int32)


def run_group(options: Sequence[ReplayOptions], trace_path: str, dims: Dims,
              report: Callable[[str, dict[str, object]], None]) -> list[ReplayResult]:
    """Run several replay islands as threads of this process (traces loaded once)."""
    traces = TraceFile.load(Path(trace_path), dims)
    results: list[ReplayResult] = []
    lock = threading.Lock()

    def body(option: ReplayOptions) -> None:
        island = ReplayIsland(option, traces)
        try:
            outcome = island.run(report)
        except Exception as error:  # reported to the bench, which fails the run
            log.exception("event=replay_island_failed island=%s", option.island)
            report("failed", {"island": option.island, "error": f"{type(error).__name__}: {error}"})
            outcome = island.result
        with lock:
            results.append(outcome)
        report("done", outcome.as_dict())

    threads = [threading.Thread(target=body, args=(o,), name=o.island) for o in options]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return results


def group_main(options: Sequence[ReplayOptions], trace_path: str, dims: Dims, events: "queue.Queue[object]") -> None:
    """Entry point of a replay process (multiprocessing, spawn): its islands' events go to
    `events` as (name, data) tuples; ends with ("exit", {"islands": n})."""
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(levelname)s %(name)s %(message)s")
    run_group(options, trace_path, dims, lambda name, data: events.put((name, data)))
    events.put(("exit", {"islands": len(options)}))
