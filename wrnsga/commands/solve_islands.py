"""`wrnsga solve MISSION --islands N`: the embedded island model, one command, no router.

A coordinator listens on loopback (`tcp/127.0.0.1:0`, the port read back from the admin space)
and N island processes (`python -m wrnsga island`, started with spawn semantics: a fresh
interpreter, never a fork of one with a session open, ZENOH.md pitfall 2) connect to it; with
`in_process`, the islands are threads of this process instead (for tests and debugging).
Also the shared plumbing of `wrnsga coordinator`: signals to a stop Event, run and write.
"""
from __future__ import annotations

import logging
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from common.bus.keys import new_run_id
from common.reports.outputs import OutputPaths, write_history
from common.search.strategies import StrategyMix
from common.bus.wire import RunSettings, TopologyKind
from common.bus.zenoh_config import ZenohSettings
from island.engine import EngineSettings

if TYPE_CHECKING:
    from coordinator.service import CoordinatorOptions, RunResult
    from island.worker import IslandWorker

__all__ = ["LocalRun", "LocalIslands", "stop_on_signals", "coordinate", "solve_islands", "LOOPBACK_LISTEN"]

log = logging.getLogger(__name__)

LOOPBACK_LISTEN = "tcp/127.0.0.1:0"


@contextmanager
def stop_on_signals(event: threading.Event) -> Iterator[None]:
    """SIGINT and SIGTERM set `event` (a clean stop after the current step); a second signal
    raises SystemExit so that `finally` blocks close the sessions (ZENOH.md pitfall 1)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, _frame: object) -> None:
        if event.is_set():
            raise SystemExit(128 + signum)
        log.warning("event=signal signal=%s action=stop", signal.Signals(signum).name)
        event.set()

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@dataclass(frozen=True, slots=True)
class LocalRun:
    """What `coordinate` returns: the run's result and the files written."""

    result: "RunResult"
    paths: OutputPaths
    locators: list[str] = field(default_factory=list)


def coordinate(
    mission_path: Path,
    out_dir: Path,
    options: "CoordinatorOptions",
    stop_event: threading.Event,
    on_ready: Callable[[list[str]], None] | None = None,
    give_up: threading.Event | None = None,
) -> LocalRun:
    """Load MISSION (MissionError if it is bad), coordinate a run until it stops, write the
    outputs (history.json too). `on_ready(locators)` runs once the coordinator listens (e.g. to
    start islands)."""
    from common.fitness.evaluator import Fitness
    from common.files.mission_file import load_mission
    from coordinator.outputs import write_outputs
    from coordinator.service import Coordinator

    mission = load_mission(mission_path)
    fitness = Fitness.of(mission)
    with Coordinator(mission, options, fitness) as coordinator:
        locators = coordinator.locators()
        if on_ready is not None:
            on_ready(locators)
        result = coordinator.run(stop_event, give_up)
        history = coordinator.state.finish_history()
    paths = write_outputs(out_dir, fitness, str(mission_path), options.settings, options.seed, result)
    write_history(out_dir, history)
    return LocalRun(result, paths, locators)


def _island_command(locators: list[str], run_id: str, island_id: str) -> list[str]:
    command = [sys.executable, "-m", "wrnsga"]
    if logging.getLogger().isEnabledFor(logging.INFO):
        command.append("--verbose")
    command += ["island", "--run-id", run_id, "--island-id", island_id, "--listen", LOOPBACK_LISTEN]
    for locator in locators:
        command += ["--connect", locator]
    return command


class LocalIslands:
    """N islands started against the coordinator's locators: processes or threads.

    restart: an island process that dies (a non-zero exit or a signal, e.g. SIGKILL) while the
    run goes on is replaced by a fresh process with a new id (`island-<i>-r<k>`), which the
    coordinator hands the dead island's free slot and mix; at most `max_restarts` in all.
    `all_gone` is set once every island has exited for good.
    """

    def __init__(self, n: int, run_id: str, in_process: bool, all_gone: threading.Event, *, restart: bool = True,
                 max_restarts: int | None = None) -> None:
        self.n = n
        self.run_id = run_id
        self.in_process = in_process
        self.all_gone = all_gone
        self.restart = restart
        self.max_restarts = 4 * n if max_restarts is None else max_restarts
        self.restarts = 0
        self.processes: list[subprocess.Popen[bytes]] = []
        self.process_ids: dict[int, str] = {}
        self.threads: list[threading.Thread] = []
        self.workers: list["IslandWorker"] = []
        self.errors: list[BaseException] = []
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._done = 0
        self._locators: list[str] = []

    def _one_done(self) -> None:
        with self._lock:
            self._done += 1
            if self._done >= self.n:
                self.all_gone.set()

    def start(self, locators: list[str]) -> None:
        if not locators:
            raise RuntimeError("the coordinator reports no listening endpoint")
        self._locators = list(locators)
        for i in range(self.n):
            island_id = f"island-{i}"
            if self.in_process:
                self._start_thread(locators, island_id)
            else:
                self._start_process(island_id, i, 0)
            log.info("event=island_started island=%s mode=%s", island_id, "thread" if self.in_process else "process")

    def _start_process(self, island_id: str, index: int, generation: int) -> None:
        process = subprocess.Popen(_island_command(self._locators, self.run_id, island_id), stdin=subprocess.DEVNULL,
                                   stdout=subprocess.DEVNULL)
        with self._lock:
            self.processes.append(process)
            self.process_ids[process.pid] = island_id
        threading.Thread(target=self._watch, args=(process, index, generation), name=f"watch-{island_id}", daemon=True).start()

    def pid_of(self, island_id: str) -> int | None:
        """The process id of a local island process (for tests and tools)."""
        with self._lock:
            return next((pid for pid, name in self.process_ids.items() if name == island_id), None)

    def _start_thread(self, locators: list[str], island_id: str) -> None:
        from island.worker import IslandOptions, IslandWorker

        options = IslandOptions(zenoh=ZenohSettings(listen=(LOOPBACK_LISTEN,), connect=tuple(locators)),
                                run_id=self.run_id, island_id=island_id)
        worker = IslandWorker(options, self._stop)
        self.workers.append(worker)

        def body() -> None:
            try:
                worker.run()
            except BaseException as error:  # reported by the caller after the run
                log.error("event=island_failed island=%s error=%r", island_id, error)
                self.errors.append(error)
            finally:
                self._one_done()

        thread = threading.Thread(target=body, name=island_id)
        thread.start()
        self.threads.append(thread)

    def _watch(self, process: "subprocess.Popen[bytes]", index: int, generation: int) -> None:
        code = process.wait()
        if code != 0:
            log.warning("event=island_exit pid=%d island=%s code=%d", process.pid, self.process_ids.get(process.pid), code)
        with self._lock:
            replace = code != 0 and self.restart and not self._stop.is_set() and self.restarts < self.max_restarts
            if replace:
                self.restarts += 1
        if replace:
            island_id = f"island-{index}-r{generation + 1}"
            log.warning("event=island_restart island=%s replaces=%s code=%d", island_id, self.process_ids.get(process.pid), code)
            try:
                self._start_process(island_id, index, generation + 1)
                return
            except OSError as error:
                log.error("event=island_restart_failed island=%s error=%r", island_id, error)
        self._one_done()

    def finish(self, timeout_s: float) -> None:
        """Wait for the islands to leave; stop (threads) or terminate (processes) laggards."""
        self._stop.set()
        for thread in self.threads:
            thread.join(timeout_s)
        seen: set[int] = set()
        while True:  # a restart decided just before the stop may add one more process
            with self._lock:
                pending = [p for p in self.processes if p.pid not in seen]
            if not pending:
                break
            self._finish_processes(pending, timeout_s)
            seen.update(p.pid for p in pending)

    @staticmethod
    def _finish_processes(processes: "list[subprocess.Popen[bytes]]", timeout_s: float) -> None:
        for process in processes:
            try:
                process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                log.warning("event=island_terminate pid=%d", process.pid)
                process.terminate()
                try:
                    process.wait(5.0)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait(5.0)


def solve_islands(
    mission_path: Path,
    out_dir: Path,
    islands: int,
    mix: StrategyMix | None = None,
    settings: EngineSettings | None = None,
    seed: int = 0,
    *,
    in_process: bool = False,
    migration_interval: int = 5,
    migrants: int = 3,
    topology: TopologyKind = TopologyKind.RING,
    stall_rounds: int | None = None,
    time_limit_s: float | None = None,
    run_id: str | None = None,
    stop_event: threading.Event | None = None,
    echo: bool = True,
    restart: bool = True,
) -> LocalRun:
    """Coordinator plus `islands` local islands over loopback Zenoh; writes the outputs to
    `out_dir` and returns the run.

    mix: None or the paper's best (solve's default) gives every island a distinct mix in
    `all_mixes()` order; any other mix is used by every island. stall_rounds defaults to the
    engine's stall_generations (the paper's 10); the engine's stall_tolerance is the global
    front's too. restart: replace an island process that dies
    while the run goes on (`LocalIslands`), so that N islands keep searching.
    """
    from coordinator.service import CoordinatorOptions
    from coordinator.state import StopRule

    engine = settings or EngineSettings()
    run_settings = RunSettings(
        **engine.as_dict(),
        migration_interval=migration_interval,
        migrants=migrants,
        topology=topology,
    )
    run = run_id or new_run_id()
    options = CoordinatorOptions(
        run_id=run,
        zenoh=ZenohSettings(listen=(LOOPBACK_LISTEN,)),
        settings=run_settings,
        seed=seed,
        mix=None if mix is None or mix == StrategyMix.paper_best() else mix,
        rule=StopRule(
            expected_islands=islands,
            stall_rounds=stall_rounds if stall_rounds is not None else engine.stall_generations,
            stall_tolerance=engine.stall_tolerance,
            time_limit_s=time_limit_s,
            grace_s=60.0,
            join_timeout_s=120.0,
        ),
    )
    stop = stop_event or threading.Event()
    all_gone = threading.Event()
    local = LocalIslands(islands, run, in_process, all_gone, restart=restart)
    try:
        with stop_on_signals(stop):
            outcome = coordinate(mission_path, out_dir, options, stop, on_ready=local.start, give_up=all_gone)
    finally:
        local.finish(timeout_s=15.0)
    if local.errors:
        raise local.errors[0]
    if echo:
        _echo(outcome, out_dir)
    return outcome


def _echo(outcome: LocalRun, out_dir: Path) -> None:
    result = outcome.result
    front = result.front
    valid = int((front.violations == 0).sum()) if front is not None else 0
    generations = max((int(i["generations"]) for i in result.islands), default=0)  # type: ignore[call-overload]
    typer.echo(
        f"{valid} non-dominated valid plans from {len(result.islands)} islands after up to {generations} "
        f"generations ({result.wall_time_s:.1f} s, stopped by {result.reason}); dropped messages "
        f"{result.dropped or 'none'}; written to {out_dir}"
    )
