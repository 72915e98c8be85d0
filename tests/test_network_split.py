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
from samples import covered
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


PYTHON = [sys.executable, "-u", "-m", "wrnsga", "-v"]


def coordinator_command(star: NetnsStar, out: Path, run_id: str) -> list[str]:
    """The coordinator in the hub, listening on every spoke's link, stopped by SIGINT or its rule."""
    listen = [arg for spoke in star.spokes.values() for arg in ("--listen", f"tcp/{spoke.hub_addr}:{PORT}")]
    return [
        *star.exec_prefix(star.hub), *PYTHON, "coordinator", str(TINY), "--out", str(out), "--run-id", run_id, *listen,
        "--islands", str(len(star.spokes)), "--grace", "60", "--max-generations", "1000000", "--stall-rounds", "1000000",
        "--time-limit", "120", "--population-size", "12", "--offspring-size", "40", "--checkpoint-every", "1",
    ]


def island_command(star: NetnsStar, name: str, run_id: str, island_id: str, coordinator_timeout_s: float) -> list[str]:
    spoke = star.spokes[name]
    return [*star.exec_prefix(spoke.ns), *PYTHON, "island", "--connect", f"tcp/{spoke.hub_addr}:{PORT}",
            "--listen", f"tcp/{spoke.addr}:0", "--run-id", run_id, "--island-id", island_id,
            "--coordinator-timeout", str(coordinator_timeout_s), "--join-timeout", "30"]


def start_coordinator(star: NetnsStar, out: Path, run_id: str) -> Process:
    coordinator = Process(coordinator_command(star, out, run_id))
    assert wait_for(lambda: coordinator.count("event=coordinator_ready") > 0 or coordinator.popen.poll() is not None,
                    20.0), coordinator.tail()
    assert coordinator.popen.poll() is None, coordinator.tail()
    return coordinator


def reports(out: Path, island: str) -> int:
    row = islands_in_checkpoint(out).get(island)
    return int(row["reports"]) if row else 0  # type: ignore[call-overload]


def test_an_island_cut_off_by_a_network_split_is_lost_and_rejoins(star: NetnsStar, tmp_path: Path, run_id: str) -> None:
    """Coordinator in namespace C, islands `cut-off` in I and `stays` in J. Once both report,
    I's veth goes down: the coordinator marks `cut-off` lost within a few seconds (its 2 s
    lease) and keeps running on `stays`. The link comes back: `cut-off` rejoins by itself
    (token back, same slot, reports again), and the run ends (SIGINT) with a global front and
    both islands stopped cleanly."""
    out = tmp_path / "run"
    processes: list[Process] = []
    try:
        coordinator = start_coordinator(star, out, run_id)
        processes.append(coordinator)
        cut_off = Process(island_command(star, "i", run_id, "cut-off", 60))
        stays = Process(island_command(star, "j", run_id, "stays", 60))
        processes += [cut_off, stays]

        assert wait_for(lambda: reports(out, "cut-off") >= 2 and reports(out, "stays") >= 2, 40.0), \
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
        stays_before = reports(out, "stays")
        assert wait_for(lambda: reports(out, "stays") >= stays_before + 2, 15.0), "the run did not go on without cut-off"
        assert coordinator.popen.poll() is None and cut_off.popen.poll() is None and stays.popen.poll() is None
        assert islands_in_checkpoint(out)["cut-off"]["state"] == "lost"
        cut_reports = reports(out, "cut-off")

        # The link comes back: the island rejoins by itself, in its old slot, and reports again.
        star.set_link("i", up=True)
        back_at = time.monotonic()
        assert wait_for(lambda: coordinator.count(r"event=island_up island=cut-off\b") > ups, 30.0), \
            f"cut-off did not rejoin\n{coordinator.tail()}\n{cut_off.tail()}"
        rejoin_s = time.monotonic() - back_at
        assert wait_for(lambda: reports(out, "cut-off") >= cut_reports + 2, 20.0), \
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


def test_every_island_cut_off_at_once_ends_the_run_with_the_front_it_had(star: NetnsStar, tmp_path: Path,
                                                                         run_id: str) -> None:
    """Both links go down for longer than the islands' coordinator timeout (3 s). The
    coordinator marks both lost, waits its last-report grace and stops by itself with "no
    island left running", writing the global front it had (every plan of its last checkpoint
    is there); each island stops by itself ("coordinator gone") instead of searching alone
    forever. Nothing waits for the links to come back."""
    from coordinator.checkpoint import read_checkpoint

    out = tmp_path / "run"
    processes: list[Process] = []
    try:
        coordinator = start_coordinator(star, out, run_id)
        islands = {name: Process(island_command(star, name, run_id, f"island-{name}", 3)) for name in ("i", "j")}
        processes += [coordinator, *islands.values()]
        assert wait_for(lambda: all(reports(out, f"island-{n}") >= 2 for n in islands), 40.0), \
            f"the islands did not report over the veth links\n{coordinator.tail()}"
        checkpointed = read_checkpoint(out).state["front"]
        assert checkpointed is not None

        for name in islands:
            star.set_link(name, up=False)
        cut_at = time.monotonic()
        assert coordinator.popen.wait(30) == 0, coordinator.tail()
        stopped_s = time.monotonic() - cut_at
        for name, island in islands.items():
            assert island.popen.wait(30) == 0, island.tail()
            assert island.count(r"event=island_left .*reason='coordinator gone'") == 1, island.tail()
    finally:
        for process in processes:
            process.kill()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stopped_by"] == "no island left running"
    assert {record["status"] for record in summary["islands"]} == {"lost"}
    front = json.loads((out / "front.json").read_text())
    assert front["plans"] and summary["front_size"] == len(front["plans"])
    from common.loading import load_mission
    from common.wire import Dims, unpack_plans

    dims = Dims.of_mission(load_mission(TINY))
    before, after = unpack_plans(checkpointed, dims), unpack_plans(read_checkpoint(out).state["front"], dims)
    assert covered(after, before), "plans of the checkpointed front were lost"
    print(f"the coordinator stopped {stopped_s:.1f} s after the cut")
