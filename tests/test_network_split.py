"""Network splits (issue 6, item 5): the coordinator and the islands run as `wrnsga` processes
and every link between them goes through a relay of the test's own (tests/relay.py) that is cut
like a pulled cable and brought back: one island cut off from the coordinator, every island cut
off at once, and two islands cut off from each other while both still reach the coordinator.

Everything is on 127.0.0.1. Gossip is off in every process, so the processes reach each other
only over the links the test gives them (`--connect` to a relay) and never around a cut one.
Every wait is bounded; processes and relays are removed even when the test fails."""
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

from relay import Relay
from samples import archive_of, covered
from waiting import wait_for

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.json"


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
def processes() -> Iterator[list[Process]]:
    """Processes started by the test (append them), killed at teardown if still running."""
    started: list[Process] = []
    yield started
    for process in started:
        process.kill()


@pytest.fixture
def relays() -> Iterator[list[Relay]]:
    """Relays made by the test (append them), closed at teardown."""
    made: list[Relay] = []
    yield made
    for relay in made:
        relay.close()


@pytest.fixture
def no_gossip(tmp_path: Path) -> Path:
    """A Zenoh config for every process: our defaults with gossip off (endpoints come from the CLI)."""
    from common.bus.zenoh_config import ZenohSettings, config_json5

    path = tmp_path / "no-gossip.json5"
    path.write_text(config_json5(ZenohSettings(gossip=False)))
    return path


def islands_in_checkpoint(out: Path) -> dict[str, dict[str, object]]:
    from coordinator.checkpoint import read_checkpoint

    try:
        state = read_checkpoint(out).state
    except Exception:  # not written yet, or being replaced
        return {}
    return {str(row["id"]): row for row in state["islands"]}  # type: ignore[union-attr, index]


PYTHON = [sys.executable, "-u", "-m", "wrnsga", "-v"]


def coordinator_command(config: Path, port: int, out: Path, run_id: str, islands: int, *extra: str) -> list[str]:
    """The coordinator on 127.0.0.1:`port`, stopped by SIGINT or its rule."""
    return [
        *PYTHON, "coordinator", str(TINY), "--out", str(out), "--run-id", run_id, "--zenoh-config", str(config),
        "--listen", f"tcp/127.0.0.1:{port}", "--islands", str(islands), "--grace", "60", "--max-generations", "1000000",
        "--stall-rounds", "1000000", "--time-limit", "120", "--population-size", "12", "--offspring-size", "40",
        "--checkpoint-every", "1", *extra,
    ]


def island_command(config: Path, connect: list[Relay], run_id: str, island_id: str, coordinator_timeout_s: float,
                   listen_port: int = 0) -> list[str]:
    endpoints = [arg for relay in connect for arg in ("--connect", relay.endpoint)]
    return [*PYTHON, "island", *endpoints, "--zenoh-config", str(config), "--listen", f"tcp/127.0.0.1:{listen_port}",
            "--run-id", run_id, "--island-id", island_id, "--coordinator-timeout", str(coordinator_timeout_s),
            "--join-timeout", "30"]


def start_coordinator(command: list[str]) -> Process:
    coordinator = Process(command)
    assert wait_for(lambda: coordinator.count("event=coordinator_ready") > 0 or coordinator.popen.poll() is not None,
                    20.0), coordinator.tail()
    assert coordinator.popen.poll() is None, coordinator.tail()
    return coordinator


def reports(out: Path, island: str) -> int:
    row = islands_in_checkpoint(out).get(island)
    return int(row["reports"]) if row else 0  # type: ignore[call-overload]


def test_an_island_cut_off_by_a_network_split_is_lost_and_rejoins(
        processes: list[Process], relays: list[Relay], no_gossip: Path, tmp_path: Path, free_port: int,
        run_id: str) -> None:
    """Islands `cut-off` and `stays` reach the coordinator over a relay each. Once both report,
    cut-off's relay is cut: the coordinator marks `cut-off` lost within a few seconds (its 2 s
    lease) and keeps running on `stays`. The link comes back: `cut-off` rejoins by itself
    (token back, same slot, reports again), and the run ends (SIGINT) with a global front and
    both islands stopped cleanly."""
    out = tmp_path / "run"
    link, other = Relay(free_port), Relay(free_port)
    relays += [link, other]
    coordinator = start_coordinator(coordinator_command(no_gossip, free_port, out, run_id, 2))
    processes.append(coordinator)
    cut_off = Process(island_command(no_gossip, [link], run_id, "cut-off", 60))
    stays = Process(island_command(no_gossip, [other], run_id, "stays", 60))
    processes += [cut_off, stays]

    assert wait_for(lambda: reports(out, "cut-off") >= 2 and reports(out, "stays") >= 2, 40.0), \
        f"the islands did not report over the relays\n{coordinator.tail()}\n{cut_off.tail()}"
    slot = islands_in_checkpoint(out)["cut-off"]["slot"]
    ups = coordinator.count(r"event=island_up island=cut-off\b")

    # The split.
    link.cut()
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
    link.restore()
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

    end_the_run(coordinator, [cut_off, stays])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run_id"] == run_id
    by_id = {record["id"]: record for record in summary["islands"]}
    assert by_id["cut-off"]["status"] == "stopped" and by_id["stays"]["status"] == "stopped"
    assert by_id["cut-off"]["slot"] == slot
    front = json.loads((out / "front.json").read_text())
    assert front["plans"] and summary["front_size"] == len(front["plans"]), "no global front"
    print(f"split noticed after {noticed_s:.1f} s, rejoined {rejoin_s:.1f} s after the link came back")


def test_every_island_cut_off_at_once_ends_the_run_with_the_front_it_had(
        processes: list[Process], relays: list[Relay], no_gossip: Path, tmp_path: Path, free_port: int,
        run_id: str) -> None:
    """Both links go down for longer than the islands' coordinator timeout (3 s). The
    coordinator marks both lost, waits its last-report grace and stops by itself with "no
    island left running", writing the global front it had (every plan of its last checkpoint
    is there); each island stops by itself ("coordinator gone") instead of searching alone
    forever. Nothing waits for the links to come back."""
    from coordinator.checkpoint import read_checkpoint

    out = tmp_path / "run"
    links = {name: Relay(free_port) for name in ("i", "j")}
    relays += links.values()
    coordinator = start_coordinator(coordinator_command(no_gossip, free_port, out, run_id, 2))
    processes.append(coordinator)
    islands = {name: Process(island_command(no_gossip, [link], run_id, f"island-{name}", 3))
               for name, link in links.items()}
    processes += islands.values()
    assert wait_for(lambda: all(reports(out, f"island-{n}") >= 2 for n in islands), 40.0), \
        f"the islands did not report over the relays\n{coordinator.tail()}"
    checkpointed = read_checkpoint(out).state["front"]
    assert checkpointed is not None

    for link in links.values():
        link.cut()
    cut_at = time.monotonic()
    assert coordinator.popen.wait(30) == 0, coordinator.tail()
    stopped_s = time.monotonic() - cut_at
    for island in islands.values():
        assert island.popen.wait(30) == 0, island.tail()
        assert island.count(r"event=island_left .*reason='coordinator gone'") == 1, island.tail()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stopped_by"] == "no island left running"
    assert {record["status"] for record in summary["islands"]} == {"lost"}
    front = json.loads((out / "front.json").read_text())
    assert front["plans"] and summary["front_size"] == len(front["plans"])
    from common.files.mission_file import load_mission
    from common.bus.wire import Dims, unpack_plans

    dims = Dims.of_mission(load_mission(TINY))
    before, after = unpack_plans(checkpointed, dims), unpack_plans(read_checkpoint(out).state["front"], dims)
    assert covered(after, before, archive_of(read_checkpoint(out))), "plans of the checkpointed front were lost"
    print(f"the coordinator stopped {stopped_s:.1f} s after the cut")


def migrants_received(out: Path, island: str) -> int:
    """The island's count of migrants received, as of its last report in the checkpoint."""
    from common.bus.wire import unpack_progress

    row = islands_in_checkpoint(out).get(island)
    return unpack_progress(row["progress"]).migrants_received if row else 0


def end_the_run(coordinator: Process, islands: list[Process]) -> None:
    """SIGINT to the coordinator, as Ctrl-C would: it writes its outputs and stops every island."""
    coordinator.popen.send_signal(signal.SIGINT)
    assert coordinator.popen.wait(40) == 0, coordinator.tail()
    for island in islands:
        assert island.popen.wait(30) == 0, island.tail()


def start_two_linked_islands(processes: list[Process], relays: list[Relay], config: Path, out: Path, run_id: str,
                             ports: tuple[int, int], delay_s: float = 0.0, *coordinator_options: str) -> Relay:
    """The coordinator on ports[0] and islands `a` (listening on ports[1]) and `b`, each linked
    to the coordinator by a relay and b to a by a third, which is returned. Migration every
    generation. The processes are appended to `processes`, coordinator first."""
    coordinator_port, a_port = ports
    to_coordinator = {name: Relay(coordinator_port, delay_s) for name in ("a", "b")}
    between = Relay(a_port, delay_s)
    relays += [*to_coordinator.values(), between]
    processes.append(start_coordinator(coordinator_command(config, coordinator_port, out, run_id, 2,
                                                           "--migration-interval", "1", *coordinator_options)))
    processes.append(Process(island_command(config, [to_coordinator["a"]], run_id, "a", 60, listen_port=a_port)))
    processes.append(Process(island_command(config, [to_coordinator["b"], between], run_id, "b", 60)))
    return between


def test_two_islands_cut_off_from_each_other_keep_running_and_migrate_again(
        processes: list[Process], relays: list[Relay], no_gossip: Path, tmp_path: Path, free_port_factory,
        run_id: str) -> None:
    """Islands `a` and `b` reach the coordinator over a relay each and each other over a third
    (b connects to a's listener), migrating every generation in a ring. The island link is cut:
    neither island nor the coordinator counts anyone lost, both keep searching and reporting,
    and no migrant arrives on either side while the link is down (migration is fire and forget:
    nothing blocks or piles up). The link comes back: b reconnects by itself and migrants flow
    both ways again; the run ends (SIGINT) with both islands stopped cleanly."""
    out = tmp_path / "run"
    between = start_two_linked_islands(processes, relays, no_gossip, out, run_id,
                                       (free_port_factory(), free_port_factory()), 0.0, "--topology", "ring")
    coordinator, a, b = processes
    assert wait_for(lambda: migrants_received(out, "a") > 0 and migrants_received(out, "b") > 0, 40.0), \
        f"no migration over the island link\n{coordinator.tail()}\n{a.tail()}\n{b.tail()}"

    between.cut()
    # Migrants already on their way when the link went down may still land: wait out the
    # lease (2 s), then no more may arrive however long the islands go on.
    time.sleep(3.0)
    during = {name: migrants_received(out, name) for name in ("a", "b")}
    reported = {name: reports(out, name) for name in ("a", "b")}
    assert wait_for(lambda: all(reports(out, n) >= reported[n] + 4 for n in reported), 30.0), \
        f"the islands stopped reporting when their own link was cut\n{coordinator.tail()}"
    assert {name: migrants_received(out, name) for name in ("a", "b")} == during
    assert coordinator.count(r"event=island_lost") == 0, coordinator.tail()
    assert {row["state"] for row in islands_in_checkpoint(out).values()} == {"running"}
    assert a.count(r"event=coordinator_lost") == 0 and b.count(r"event=coordinator_lost") == 0

    between.restore()
    back_at = time.monotonic()
    assert wait_for(lambda: all(migrants_received(out, n) > during[n] for n in during), 40.0), \
        f"migration did not resume\n{a.tail()}\n{b.tail()}"
    resumed_s = time.monotonic() - back_at

    end_the_run(coordinator, [a, b])
    summary = json.loads((out / "summary.json").read_text())
    assert {record["id"]: record["status"] for record in summary["islands"]} == {"a": "stopped", "b": "stopped"}
    print(f"migration resumed {resumed_s:.1f} s after the island link came back")


def test_islands_on_slow_links_join_report_migrate_and_stop_cleanly(
        processes: list[Process], relays: list[Relay], no_gossip: Path, tmp_path: Path, free_port_factory,
        run_id: str) -> None:
    """Every link holds each message 300 ms each way (islands at another site): the islands
    still join, report, migrate to each other, are never taken for lost, and stop when the
    coordinator ends the run."""
    out = tmp_path / "run"
    start_two_linked_islands(processes, relays, no_gossip, out, run_id, (free_port_factory(), free_port_factory()),
                             0.3)
    coordinator, a, b = processes
    began = time.monotonic()
    assert wait_for(lambda: all(reports(out, n) >= 5 and migrants_received(out, n) > 0 for n in ("a", "b")), 60.0), \
        f"the islands did not report and migrate over slow links\n{coordinator.tail()}\n{a.tail()}\n{b.tail()}"
    working_s = time.monotonic() - began
    assert coordinator.count(r"event=island_lost") == 0, coordinator.tail()
    assert a.count(r"event=coordinator_lost") == 0 and b.count(r"event=coordinator_lost") == 0

    end_the_run(coordinator, [a, b])
    summary = json.loads((out / "summary.json").read_text())
    assert {record["id"]: record["status"] for record in summary["islands"]} == {"a": "stopped", "b": "stopped"}
    assert json.loads((out / "front.json").read_text())["plans"]
    print(f"both islands reported 5 times and migrated {working_s:.1f} s after they started")
