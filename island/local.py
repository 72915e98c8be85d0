"""Islands on this machine, started against a coordinator's locators: island processes
(`python -m wrnsga island`, a fresh interpreter each: never a fork of a process with a Zenoh
session open, which hangs the child) or, for tests and debugging, threads of this process.
"""
from __future__ import annotations

import logging
import subprocess
import sys
import threading

from common.bus.zenoh_config import ZenohSettings
from island.worker import IslandOptions, IslandWorker

__all__ = ["LOOPBACK_LISTEN", "LocalIslands"]

log = logging.getLogger(__name__)

LOOPBACK_LISTEN = "tcp/127.0.0.1:0"
"""Where a local island listens for its neighbours: loopback, any free port."""


def _island_command(locators: list[str], run_id: str, island_id: str, threads: int | None) -> list[str]:
    command = [sys.executable, "-m", "wrnsga"]
    if logging.getLogger().isEnabledFor(logging.INFO):
        command.append("--verbose")
    command += ["island", "--run-id", run_id, "--island-id", island_id, "--listen", LOOPBACK_LISTEN]
    for locator in locators:
        command += ["--connect", locator]
    if threads is not None:
        command += ["--threads", str(threads)]
    return command


class LocalIslands:
    """N islands started against the coordinator's locators: processes or threads.

    restart: an island process that dies (a non-zero exit or a signal, e.g. SIGKILL) while the
    run goes on is replaced by a fresh process with a new id (`island-<i>-r<k>`), which the
    coordinator hands the dead island's free slot and mix; at most `max_restarts` in all.
    `all_gone` is set once every island has exited for good. `threads`: each island's
    evaluation threads (None: the island's own default, every core it may use).
    """

    def __init__(self, n: int, run_id: str, in_process: bool, all_gone: threading.Event, *, restart: bool = True,
                 max_restarts: int | None = None, threads: int | None = None) -> None:
        self.n = n
        self.run_id = run_id
        self.in_process = in_process
        self.all_gone = all_gone
        self.restart = restart
        self.max_restarts = 4 * n if max_restarts is None else max_restarts
        self.restarts = 0
        self.island_threads = threads
        self.processes: list[subprocess.Popen[bytes]] = []
        self.process_ids: dict[int, str] = {}
        self.threads: list[threading.Thread] = []
        self.workers: list[IslandWorker] = []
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
        process = subprocess.Popen(_island_command(self._locators, self.run_id, island_id, self.island_threads), stdin=subprocess.DEVNULL,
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
        options = IslandOptions(zenoh=ZenohSettings(listen=(LOOPBACK_LISTEN,), connect=tuple(locators)),
                                run_id=self.run_id, island_id=island_id, threads=self.island_threads)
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
