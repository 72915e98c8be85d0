"""The island model over real Zenoh sessions on 127.0.0.1 (random free ports, fresh run ids).

Every wait is on an event or a queue with a timeout; no fixed sleeps.
"""
from __future__ import annotations

import json
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from common.bus.keys import RunKeys, new_run_id
from common.bus.wire import ENCODING, Dims, FrontMessage, MigrantsMessage, RunSettings, StopMessage
from common.bus.zenoh_config import ZenohSettings
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from common.mission.encoding import PlanBatch
from common.mission.model import Mission
from common.search.plan_archive import ArchiveKind, ArchiveSpec, PlanArchive
from coordinator.mixes import fixed_order
from coordinator.service import Coordinator, CoordinatorOptions, RunResult
from coordinator.state import StopRule
from island.worker import IslandError, IslandOptions, IslandWorker
from samples import DIMS, assert_same_plans, random_plans
from waiting import wait_for

zenoh = pytest.importorskip("zenoh")

pytestmark = pytest.mark.slow


def _wait_matching(publisher: object, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    done = queue.Queue()  # type: queue.Queue[bool]
    while time.monotonic() < deadline:
        if publisher.matching_status.matching:  # type: ignore[attr-defined]
            return True
        try:
            done.get(timeout=0.02)
        except queue.Empty:
            pass
    return False


def test_two_sessions_move_a_migrants_message(zenoh_session: Callable[..., object], free_port: int, run_id: str) -> None:
    """A MigrantsMessage put by one session arrives intact at a subscriber of another, over
    tcp/127.0.0.1 on a free port."""
    endpoint = f"tcp/127.0.0.1:{free_port}"
    keys = RunKeys(run_id)
    receiver = zenoh_session(listen=(endpoint,))
    sender = zenoh_session(connect=(endpoint,))
    inbox: queue.Queue[bytes] = queue.Queue()
    receiver.declare_subscriber(keys.migrants_inbox("b"), lambda sample: inbox.put(sample.payload.to_bytes()))  # type: ignore[attr-defined]
    publisher = sender.declare_publisher(  # type: ignore[attr-defined]
        keys.migrants("b", "a"), congestion_control=zenoh.CongestionControl.BLOCK, encoding=zenoh.Encoding(ENCODING)
    )
    assert _wait_matching(publisher, 10.0), "the subscriber never became visible to the publisher"
    plans = random_plans(5)
    publisher.put(MigrantsMessage(run_id, "a", "b", 3, plans).encode())
    got = MigrantsMessage.decode(inbox.get(timeout=10.0), run=run_id, dims=DIMS)
    assert (got.sender, got.to, got.generation) == ("a", "b", 3)
    assert_same_plans(plans, got.plans)


# --- the island model end to end ---------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.json"
DATASET_1 = ROOT / "missions" / "dataset-01.json"
SMALL = RunSettings(population_size=12, offspring_size=40, max_generations=25, migration_interval=2, migrants=2)
LOOPBACK_ANY = "tcp/127.0.0.1:0"


@pytest.fixture(scope="module")
def tiny() -> tuple[Mission, Fitness]:
    mission = load_mission(TINY)
    return mission, Fitness.of(mission)



@dataclass
class Running:
    coordinator: Coordinator
    stop: threading.Event
    thread: threading.Thread
    result: dict[str, RunResult] = field(default_factory=dict)

    def join(self, timeout_s: float = 60.0) -> RunResult:
        self.thread.join(timeout_s)
        assert not self.thread.is_alive(), "the coordinator did not stop"
        return self.result["result"]


@contextmanager
def coordinator_running(mission: Mission, fitness: Fitness, run_id: str, endpoint: str, *, islands: int = 2,
                        settings: RunSettings = SMALL, rule: StopRule | None = None,
                        connect: tuple[str, ...] = ()) -> Iterator[Running]:
    options = CoordinatorOptions(
        run_id=run_id,
        zenoh=ZenohSettings(listen=(endpoint,), connect=connect),
        settings=settings,
        seed=1,
        rule=rule or StopRule(expected_islands=islands, stall_rounds=1000, grace_s=60.0),
        final_timeout_s=10.0,
    )
    with Coordinator(mission, options, fitness) as coordinator:
        stop = threading.Event()
        running = Running(coordinator, stop, threading.Thread(target=lambda: None))
        running.thread = threading.Thread(target=lambda: running.result.setdefault("result", coordinator.run(stop)))
        running.thread.start()
        try:
            yield running
        finally:
            stop.set()
            running.thread.join(60.0)


@contextmanager
def islands_running(endpoint: str, run_id: str | None, ids: list[str]) -> Iterator[list[tuple[IslandWorker, threading.Thread]]]:
    started: list[tuple[IslandWorker, threading.Thread]] = []
    errors: list[BaseException] = []

    def start(island_id: str) -> tuple[IslandWorker, threading.Thread]:
        options = IslandOptions(zenoh=ZenohSettings(listen=(LOOPBACK_ANY,), connect=(endpoint,)), run_id=run_id,
                                island_id=island_id, join_timeout_s=20.0)
        worker = IslandWorker(options)

        def body() -> None:
            try:
                worker.run()
            except BaseException as error:  # surfaced by the test below
                errors.append(error)

        thread = threading.Thread(target=body, name=island_id)
        thread.start()
        started.append((worker, thread))
        return worker, thread

    for island_id in ids:
        start(island_id)
    try:
        yield started
    finally:
        for worker, _ in started:
            worker.stop("test over")
        for _, thread in started:
            thread.join(30.0)
    assert not errors, errors


def objective_set(batch: PlanBatch | None) -> list[tuple[float, ...]]:
    if batch is None:
        return []
    valid = batch.take(np.flatnonzero(batch.violations == 0))
    return sorted(tuple(np.round(row, 9)) for row in valid.objectives)


def test_two_islands_solve_dataset_1_migrate_and_the_global_front_is_the_merge(
    zenoh_session: Callable[..., object], free_port: int, run_id: str
) -> None:
    """Two in-process islands and a coordinator solve dataset 1 over loopback Zenoh: both
    islands send and receive migrants (received never exceeds what the other sent), mixes are
    distinct (the paper's best first), and the global epsilon archive holds the boxes of the
    epsilon merge of every front an observer saw the islands send (which plan wins inside a box
    may depend on arrival order, the boxes do not), each with a plan that was sent."""
    mission = load_mission(DATASET_1)
    fitness = Fitness.of(mission)
    endpoint = f"tcp/127.0.0.1:{free_port}"
    keys = RunKeys(run_id)
    dims = Dims.of_mission(mission)
    seen: list[FrontMessage] = []
    lock = threading.Lock()
    with coordinator_running(mission, fitness, run_id, endpoint) as running:
        observer = zenoh_session(listen=(LOOPBACK_ANY,), connect=(endpoint,))

        def on_front(sample: object) -> None:
            message = FrontMessage.decode(sample.payload.to_bytes(), run=run_id, dims=dims)  # type: ignore[attr-defined]
            with lock:
                seen.append(message)

        observer.declare_subscriber(keys.fronts, on_front)  # type: ignore[attr-defined]
        with islands_running(endpoint, run_id, ["isl-a", "isl-b"]) as islands:
            result = running.join(90.0)
            workers = {w.island_id: w for w, _ in islands}
    assert result.reason == "every island reached the generation limit"
    by_id = {i["id"]: i for i in result.islands}
    assert set(by_id) == {"isl-a", "isl-b"}
    assert {i["mix"] for i in result.islands} == {str(m) for m in fixed_order()[:2]}
    a, b = by_id["isl-a"], by_id["isl-b"]
    for me, other in ((a, b), (b, a)):
        assert me["migrants_sent"] > 0 and me["migrants_received"] > 0
        assert me["migrants_received"] <= other["migrants_sent"]
        assert me["generations"] == SMALL.max_generations + 1
    assert workers["isl-a"].progress.migrants_received == a["migrants_received"]
    with lock:
        sent = [m.front for m in seen if m.front is not None]
        finals = {m.sender for m in seen if m.status.value != "running" and m.complete}
    assert finals == {"isl-a", "isl-b"}, "the observer missed a final report"
    spec = running.coordinator.archive_spec
    assert spec.kind is ArchiveKind.EPSILON
    everything = PlanBatch.concat(sent)
    offline = PlanArchive(spec)
    offline.offer(everything.take(np.flatnonzero(everything.violations == 0)))
    assert box_set(result.front, spec) == box_set(offline.front(), spec)
    assert set(objective_set(result.front)) <= set(objective_set(everything))
    assert result.dropped == {}


def box_set(batch: PlanBatch | None, spec: ArchiveSpec) -> set[tuple[int, ...]]:
    if batch is None:
        return set()
    boxes = np.floor((batch.objectives - np.asarray(spec.anchors)) / np.asarray(spec.epsilon)).astype(np.int64)
    return {tuple(row) for row in boxes}


def test_a_late_island_gets_the_mission(tiny: tuple[Mission, Fitness], free_port: int, run_id: str) -> None:
    """An island that joins while another has been searching for a while gets the mission, the
    next slot and mix, and takes part until the end."""
    mission, fitness = tiny
    endpoint = f"tcp/127.0.0.1:{free_port}"
    settings = RunSettings(population_size=12, offspring_size=40, max_generations=100_000, migration_interval=2, migrants=2)
    rule = StopRule(expected_islands=1, stall_rounds=1000)  # the run starts with the first island
    with coordinator_running(mission, fitness, run_id, endpoint, settings=settings, rule=rule) as running:
        with islands_running(endpoint, run_id, ["early"]) as islands:
            early = islands[0][0]
            assert wait_for(lambda: early.progress.generation >= 5, 30.0), "the first island never got going"
            with islands_running(endpoint, None, ["late"]) as late_islands:
                late = late_islands[0][0]
                assert wait_for(late.joined.is_set, 30.0), "the late island never joined"
                assert late.run_id == run_id  # found the one run on the network by itself
                assert wait_for(lambda: late.progress.generation >= 3 and late.progress.migrants_received > 0, 30.0)
                running.stop.set()
                result = running.join(60.0)
    by_id = {i["id"]: i for i in result.islands}
    assert by_id["early"]["slot"] == 0 and by_id["late"]["slot"] == 1
    assert by_id["late"]["mix"] == str(fixed_order()[1])
    assert by_id["late"]["generations"] > 0 and by_id["late"]["status"] == "stopped"


def test_garbage_on_every_topic_is_dropped_and_counted(
    tiny: tuple[Mission, Fitness], zenoh_session: Callable[..., object], free_port: int, run_id: str
) -> None:
    """Garbage, another run's stop, and plans of the wrong sizes put on the mission, migrants,
    front and control keys (and a join query with a bad id) are dropped and counted by whoever
    receives them; the run goes on and summary counts include them."""
    mission, fitness = tiny
    endpoint = f"tcp/127.0.0.1:{free_port}"
    keys = RunKeys(run_id)
    settings = RunSettings(population_size=12, offspring_size=40, max_generations=100_000)
    with coordinator_running(mission, fitness, run_id, endpoint, settings=settings) as running:
        with islands_running(endpoint, run_id, ["g0", "g1"]) as islands:
            workers = [w for w, _ in islands]
            assert wait_for(lambda: all(w.joined.is_set() for w in workers), 30.0)
            rogue = zenoh_session(listen=(LOOPBACK_ANY,), connect=(endpoint,))
            wrong_dims = MigrantsMessage(run_id, "g1", "g0", 1, random_plans(2)).encode()
            other_run = StopMessage("other-run", "coordinator", "go away").encode()
            puts = [
                (keys.mission, b"\x00garbage"),
                (keys.migrants("g0", "g1"), b"\xc1"),
                (keys.migrants("g0", "g1"), wrong_dims),
                (keys.front("g0"), b"not msgpack at all"),
                (keys.ctl_stop, other_run),
                (keys.ctl_topology, b"\x93\x01\x02"),
            ]
            publishers = [rogue.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)  # type: ignore[attr-defined]
                          for key, _ in puts]
            for (key, _), publisher in zip(puts, publishers):
                assert _wait_matching(publisher, 10.0), key
            # Matching means SOME subscriber is known; the second island's declarations of the
            # keys both islands subscribe to may reach the rogue a moment later.
            time.sleep(1.0)
            for (_, payload), publisher in zip(puts, publishers):
                publisher.put(payload)
            replies = list(rogue.get(f"{keys.mission}?island=bad*id", timeout=5.0))  # type: ignore[attr-defined]
            assert replies and replies[0].err is not None
            g0, g1 = workers
            assert wait_for(lambda: g0.drops.total >= 5 and g1.drops.total >= 3 and running.coordinator.drops.total >= 2, 20.0), (
                g0.drops.as_dict(), g1.drops.as_dict(), running.coordinator.drops.as_dict())
            assert g0.drops.as_dict().get("shape") == 1 and g0.drops.as_dict().get("run") == 1
            assert running.coordinator.drops.as_dict() == {"field": 1, "garbage": 1}
            generation = g0.progress.generation
            assert wait_for(lambda: g0.progress.generation > generation + 2, 20.0), "the island stopped searching"
            running.stop.set()
            result = running.join(30.0)
    assert result.dropped.get("garbage", 0) >= 2 + 3 + 1  # mission x2, migrants, topology x2, front
    assert result.dropped.get("run") == 2 and result.dropped.get("shape") == 1 and result.dropped.get("field") == 1
    assert {i["status"] for i in result.islands} == {"stopped"}


def test_two_runs_on_one_network_do_not_see_each_other(tiny: tuple[Mission, Fitness], free_port_factory: Callable[[], int]) -> None:
    """Two coordinators on one Zenoh network (the second connects to the first) with one island
    each: each run sees only its own island and drops nothing; an island without a run id is
    told there are several runs."""
    mission, fitness = tiny
    port_a, port_b = free_port_factory(), free_port_factory()
    endpoint_a, endpoint_b = f"tcp/127.0.0.1:{port_a}", f"tcp/127.0.0.1:{port_b}"
    run_a, run_b = new_run_id(), new_run_id()
    one = StopRule(expected_islands=1, stall_rounds=1000)
    with coordinator_running(mission, fitness, run_a, endpoint_a, islands=1, rule=one) as a:
        with coordinator_running(mission, fitness, run_b, endpoint_b, islands=1, rule=one, connect=(endpoint_a,)) as b:
            confused = IslandWorker(IslandOptions(zenoh=ZenohSettings(listen=(LOOPBACK_ANY,), connect=(endpoint_a,)),
                                                  join_timeout_s=10.0))
            with pytest.raises(IslandError, match="several runs"):
                confused.run()
            with islands_running(endpoint_a, run_a, ["only-a"]), islands_running(endpoint_b, run_b, ["only-b"]):
                result_a, result_b = a.join(60.0), b.join(60.0)
    assert [i["id"] for i in result_a.islands] == ["only-a"]
    assert [i["id"] for i in result_b.islands] == ["only-b"]
    assert result_a.dropped == {} and result_b.dropped == {}


# --- the commands, as real processes -------------------------------------------------------------


def test_coordinator_and_island_commands_in_separate_processes(tmp_path: Path, free_port: int, run_id: str) -> None:
    """`wrnsga coordinator` and `wrnsga island` started as two processes (as in two terminals)
    solve the tiny mission and write front.json, front.csv and summary.json with islands."""
    endpoint = f"tcp/127.0.0.1:{free_port}"
    out = tmp_path / "out"
    coordinator = subprocess.Popen(
        [sys.executable, "-m", "wrnsga", "coordinator", str(TINY), "--listen", endpoint, "--islands", "1",
         "--out", str(out), "--max-generations", "15", "--run-id", run_id, "--offspring-size", "40",
         "--population-size", "12"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    island = subprocess.Popen([sys.executable, "-m", "wrnsga", "island", "--connect", endpoint],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        island_out, island_err = island.communicate(timeout=60)
        coordinator_out, coordinator_err = coordinator.communicate(timeout=60)
    finally:
        for process in (island, coordinator):
            if process.poll() is None:
                process.kill()
                process.wait(10)
    assert coordinator.returncode == 0, coordinator_err.decode()[-2000:]
    assert island.returncode == 0, island_err.decode()[-2000:]
    assert f"of run {run_id}" in island_out.decode()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run_id"] == run_id and len(summary["islands"]) == 1
    assert summary["islands"][0]["status"] == "finished" and summary["dropped_messages"] == {}
    assert (out / "front.json").exists() and (out / "front.csv").exists()


def test_island_rows_of_the_summary_carry_restarts_and_seeding_as_a_one_island_run_does() -> None:
    """Each island's summary row has `restarts` when the run may restart and `seeding` when
    CP-SAT seeded generation 0 (dataset 16: random plans are never valid), with the keys of a
    one-island summary's; neither key otherwise."""
    import wrnsga

    dataset_16 = Path(__file__).resolve().parents[1] / "missions" / "dataset-16.json"
    small = {"max_generations": 2, "population_size": 8, "offspring_size": 16, "migration_interval": 2, "seed": 3}
    seeded = wrnsga.solve(dataset_16, islands=2, in_process=True, restart_after=4, cp_seed_s=0.5, **small).summary
    rows = seeded["islands"]
    assert isinstance(rows, list) and len(rows) == 2
    for row in rows:
        assert isinstance(row["restarts"], int) and row["restarts"] >= 0
        assert set(row["seeding"]) == {"plans", "valid", "greedy_valid", "cp_statuses", "wall_s", "deterministic_s"}
        assert row["seeding"]["plans"] >= 1 and row["seeding"]["cp_statuses"]
    plain = wrnsga.solve(dataset_16, islands=2, in_process=True, cp_seed_s=0.0, **small).summary
    assert all("restarts" not in row and "seeding" not in row for row in plain["islands"])  # type: ignore[union-attr]
