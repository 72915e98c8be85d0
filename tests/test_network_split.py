"""A real network split (issue 6, item 5): the coordinator and two islands run as `wrnsga`
processes in three network namespaces of the test's own, joined by veth pairs; one island's
link is cut and brought back.

Needs root and a working `ip netns` (skipped otherwise). The namespaces' addresses are a
private range set only inside them (tests/netns.py); nothing leaves the machine. Every wait is
bounded; processes and namespaces are removed even when the test fails."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from netns import NetnsStar, netns_usable
from waiting import wait_for

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.json"
PORT = 7447  # inside the test's own namespace: nothing else listens there


class Process:
    """A subprocess whose stderr (the -v log) is gathered line by line on a thread."""

    def __init__(self, command: list[str]) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.popen = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                      text=True)
        self.lines: list[str] = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.popen.stderr is not None
        for line in self.popen.stderr:
            with self._lock:
                self.lines.append(line.rstrip("\n"))

    def count(self, pattern: str) -> int:
        regex = re.compile(pattern)
        with self._lock:
            return sum(1 for line in self.lines if regex.search(line))

    def tail(self, n: int = 40) -> str:
        with self._lock:
            return "\n".join(self.lines[-n:])

    def kill(self) -> None:
        if self.popen.poll() is None:
            self.popen.kill()
        try:
            self.popen.wait(10)
        except subprocess.TimeoutExpired:
            pass



@pytest.fixture
def star() -> Iterator[NetnsStar]:
    why = netns_usable()
    if why is not None:
        pytest.skip(f"network namespaces unavailable: {why}")
    net = NetnsStar()
    try:
        net.open("i", "j")
        yield net
    finally:
        net.close()


def islands_in_checkpoint(out: Path) -> dict[str, dict[str, object]]:
    from coordinator.checkpoint import read_checkpoint

    try:
        state = read_checkpoint(out).state
    except Exception:  # not written yet, or being replaced
        return {}
    return {str(row["id"]): row for row in state["islands"]}  # type: ignore[union-attr, index]


def test_an_island_cut_off_by_a_network_split_is_lost_and_rejoins(star: NetnsStar, tmp_path: Path, run_id: str) -> None:
    """Coordinator in namespace C, islands `cut-off` in I and `stays` in J. Once both report,
    I's veth goes down: the coordinator marks `cut-off` lost within a few seconds (its 2 s
    lease) and keeps running on `stays`. The link comes back: `cut-off` rejoins by itself
    (token back, same slot, reports again), and the run ends (SIGINT) with a global front and
    both islands stopped cleanly."""
    out = tmp_path / "run"
    spoke_i, spoke_j = star.spokes["i"], star.spokes["j"]
    python = [sys.executable, "-u", "-m", "wrnsga", "-v"]
    coordinator_cmd = [
        *star.exec_prefix(star.hub), *python, "coordinator", str(TINY), "--out", str(out), "--run-id", run_id,
        "--listen", f"tcp/{spoke_i.hub_addr}:{PORT}", "--listen", f"tcp/{spoke_j.hub_addr}:{PORT}",
        "--islands", "2", "--grace", "60", "--max-generations", "1000000", "--stall-rounds", "1000000",
        "--time-limit", "120", "--population-size", "12", "--offspring-size", "40", "--checkpoint-every", "1",
    ]

    def island_cmd(spoke: object, island_id: str) -> list[str]:
        return [*star.exec_prefix(spoke.ns), *python, "island", "--connect", f"tcp/{spoke.hub_addr}:{PORT}",  # type: ignore[attr-defined]
                "--listen", f"tcp/{spoke.addr}:0", "--run-id", run_id, "--island-id", island_id,  # type: ignore[attr-defined]
                "--coordinator-timeout", "60", "--join-timeout", "30"]

    processes: list[Process] = []
    try:
        coordinator = Process(coordinator_cmd)
        processes.append(coordinator)
        assert wait_for(lambda: coordinator.count("event=coordinator_ready") > 0 or coordinator.popen.poll() is not None,
                        20.0), coordinator.tail()
        assert coordinator.popen.poll() is None, coordinator.tail()
        cut_off = Process(island_cmd(spoke_i, "cut-off"))
        stays = Process(island_cmd(spoke_j, "stays"))
        processes += [cut_off, stays]

        def reports(island: str) -> int:
            row = islands_in_checkpoint(out).get(island)
            return int(row["reports"]) if row else 0  # type: ignore[call-overload]

        assert wait_for(lambda: reports("cut-off") >= 2 and reports("stays") >= 2, 40.0), \
            f"the islands did not report over the veth links\n{coordinator.tail()}\n{cut_off.tail()}"
        slot = islands_in_checkpoint(out)["cut-off"]["slot"]
        ups = coordinator.count(r"event=island_up island=cut-off\b")

        # The split.
        star.set_link("i", up=False)
        cut_at = time.monotonic()
        assert wait_for(lambda: coordinator.count(r"event=island_lost island=cut-off\b") > 0, 15.0), \
            f"the coordinator did not notice the split\n{coordinator.tail()}"
        noticed_s = time.monotonic() - cut_at
        assert noticed_s < 10.0
        stays_before = reports("stays")
        assert wait_for(lambda: reports("stays") >= stays_before + 2, 15.0), "the run did not go on without cut-off"
        assert coordinator.popen.poll() is None and cut_off.popen.poll() is None and stays.popen.poll() is None
        assert islands_in_checkpoint(out)["cut-off"]["state"] == "lost"
        cut_reports = reports("cut-off")

        # The link comes back: the island rejoins by itself, in its old slot, and reports again.
        star.set_link("i", up=True)
        back_at = time.monotonic()
        assert wait_for(lambda: coordinator.count(r"event=island_up island=cut-off\b") > ups, 30.0), \
            f"cut-off did not rejoin\n{coordinator.tail()}\n{cut_off.tail()}"
        rejoin_s = time.monotonic() - back_at
        assert wait_for(lambda: reports("cut-off") >= cut_reports + 2, 20.0), \
            f"cut-off did not report again\n{coordinator.tail()}\n{cut_off.tail()}"
        row = islands_in_checkpoint(out)["cut-off"]
        assert row["slot"] == slot and row["state"] == "running"
        assert coordinator.count(r"event=slot_shared") == 0
        # The island saw the coordinator go and come back (so it resends its whole front).
        assert cut_off.count(r"event=coordinator_lost") >= 1 and cut_off.count(r"event=coordinator_back") >= 1, cut_off.tail()

        # End the run (as Ctrl-C would): outputs written, both islands stopped by the coordinator.
        coordinator.popen.send_signal(signal.SIGINT)
        assert coordinator.popen.wait(40) == 0, coordinator.tail()
        for island in (cut_off, stays):
            assert island.popen.wait(30) == 0, island.tail()
    finally:
        for process in processes:
            process.kill()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run_id"] == run_id
    by_id = {record["id"]: record for record in summary["islands"]}
    assert by_id["cut-off"]["status"] == "stopped" and by_id["stays"]["status"] == "stopped"
    assert by_id["cut-off"]["slot"] == slot
    front = json.loads((out / "front.json").read_text())
    assert front["plans"] and summary["front_size"] == len(front["plans"]), "no global front"
    print(f"split noticed after {noticed_s:.1f} s, rejoined {rejoin_s:.1f} s after the link came back")
