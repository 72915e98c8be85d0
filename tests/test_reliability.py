"""Faults over real Zenoh on 127.0.0.1 (issue 6): island loss, coordinator restart.

Each test kills a real process (SIGKILL) and checks that the run notices, goes on, and loses
nothing; every wait is on a condition with a timeout.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from common.mission.encoding import PlanBatch
from common.fitness.evaluator import Fitness
from common.bus.keys import RunKeys
from common.files.mission_file import load_mission
from coordinator.mixes import fixed_order
from common.bus.wire import Dims, FrontMessage, RunSettings
from common.bus.zenoh_config import ZenohSettings
from coordinator.checkpoint import read_checkpoint
from coordinator.service import Coordinator, CoordinatorOptions, RunResult
from coordinator.state import IslandState, StopRule
from island.local import LocalIslands
from samples import archive_of, covered
from waiting import wait_for

zenoh = pytest.importorskip("zenoh")

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.json"
ENDLESS = RunSettings(population_size=12, offspring_size=40, max_generations=1_000_000, migration_interval=2, migrants=2)



@contextmanager
def coordinator_thread(options: CoordinatorOptions) -> Iterator[tuple[Coordinator, threading.Event, dict[str, RunResult]]]:
    mission = load_mission(TINY)
    with Coordinator(mission, options, Fitness.of(mission)) as coordinator:
        stop = threading.Event()
        out: dict[str, RunResult] = {}
        thread = threading.Thread(target=lambda: out.setdefault("result", coordinator.run(stop)), name="coordinator")
        thread.start()
        try:
            yield coordinator, stop, out
        finally:
            stop.set()
            thread.join(60.0)
            assert not thread.is_alive(), "the coordinator did not stop"


def test_a_killed_island_is_noticed_its_front_kept_and_a_replacement_takes_its_slot(free_port: int, run_id: str) -> None:
    """SIGKILL of one of two island processes: the coordinator marks it lost within 3 s, the
    plans it had sent are already covered by the global front, the topology drops it, and the
    local launcher starts a replacement that gets the dead island's slot and mix and searches."""
    endpoint = f"tcp/127.0.0.1:{free_port}"
    options = CoordinatorOptions(run_id=run_id, zenoh=ZenohSettings(listen=(endpoint,)), settings=ENDLESS, seed=1,
                                 rule=StopRule(expected_islands=2, stall_rounds=1_000_000, grace_s=60.0))
    mission = load_mission(TINY)
    dims = Dims.of_mission(mission)
    sent: list[PlanBatch] = []
    lock = threading.Lock()
    all_gone = threading.Event()
    local = LocalIslands(2, run_id, in_process=False, all_gone=all_gone, restart=True)
    observer = zenoh.open(zenoh.Config.from_json5(
        __import__("common.bus.zenoh_config", fromlist=["peer"]).peer(listen=("tcp/127.0.0.1:0",), connect=(endpoint,))))
    try:
        def on_front(sample: object) -> None:
            message = FrontMessage.decode(sample.payload.to_bytes(), run=run_id, dims=dims)  # type: ignore[attr-defined]
            if message.sender == "island-0" and message.front is not None:
                with lock:
                    sent.append(message.front)

        with coordinator_thread(options) as (coordinator, stop, out):
            observer.declare_subscriber(RunKeys(run_id).fronts, on_front)
            local.start(coordinator.locators())
            islands = coordinator.state.islands
            assert wait_for(lambda: all(i in islands and islands[i].fronts >= 2 for i in ("island-0", "island-1")), 90.0)
            dead_slot, dead_mix = islands["island-0"].slot, islands["island-0"].mix
            pid = local.pid_of("island-0")
            assert pid is not None
            killed_at = time.monotonic()
            os.kill(pid, signal.SIGKILL)
            assert wait_for(lambda: islands["island-0"].state is IslandState.LOST, 10.0), "the loss went unnoticed"
            lost_at = islands["island-0"].lost_at
            assert lost_at is not None and lost_at - killed_at < 3.0
            assert "island-0" not in coordinator.state.topology()
            with lock:
                plans = PlanBatch.concat(sent)
            assert len(plans) > 0 and covered(coordinator.state.front, plans, coordinator.archive_spec)
            assert wait_for(lambda: "island-0-r1" in islands and islands["island-0-r1"].reports >= 2, 90.0), \
                "no replacement island searched"
            replacement = islands["island-0-r1"]
            assert (replacement.slot, replacement.mix) == (dead_slot, dead_mix)
            assert dead_mix in fixed_order()[:2]
            assert "island-0-r1" in coordinator.state.topology()
            stop.set()
        result = out["result"]
    finally:
        local.finish(timeout_s=15.0)
        observer.close()
    by_id = {i["id"]: i for i in result.islands}
    assert by_id["island-0"]["status"] == "lost" and by_id["island-0-r1"]["status"] == "stopped"
    assert local.restarts == 1


def _coordinator_command(endpoint: str, out: Path, run_id: str, *extra: str) -> list[str]:
    return [sys.executable, "-m", "wrnsga", "coordinator", str(TINY), "--listen", endpoint, "--islands", "1",
            "--max-generations", "1000000", "--stall-rounds", "1000000", "--time-limit", "6",
            "--population-size", "12", "--offspring-size", "40", *extra]


def test_a_killed_coordinator_resumes_from_its_checkpoint_and_loses_nothing(tmp_path: Path, free_port: int,
                                                                           run_id: str) -> None:
    """SIGKILL of the `wrnsga coordinator` process mid-run, then `--resume DIR` on the same
    endpoint: the same run goes on with the island that kept running (it reconnects, resends its
    front and reports on), the run ends by its time limit (kept in the checkpoint, not given
    again), and every plan of the checkpointed global front is in the final front or weakly
    dominated by it."""
    from island.worker import IslandOptions, IslandOverrides, IslandWorker

    endpoint = f"tcp/127.0.0.1:{free_port}"
    out = tmp_path / "run"
    first = subprocess.Popen(_coordinator_command(endpoint, out, run_id, "--out", str(out), "--run-id", run_id,
                                                 "--resume-if-present"),
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    worker = IslandWorker(IslandOptions(zenoh=ZenohSettings(listen=("tcp/127.0.0.1:0",), connect=(endpoint,)),
                                        run_id=run_id, island_id="keeps-going", join_timeout_s=30.0,
                                        overrides=IslandOverrides(coordinator_timeout_s=30.0)))
    results: list[object] = []
    island = threading.Thread(target=lambda: results.append(worker.run()), name="island")
    island.start()
    second: subprocess.Popen[bytes] | None = None
    try:
        def checkpointed() -> bool:
            try:
                state = read_checkpoint(out).state
            except Exception:  # not written yet
                return False
            return state["front"] is not None and int(state["rounds"]) >= 5  # type: ignore[call-overload]

        assert wait_for(checkpointed, 60.0), "no checkpoint with a front"
        first.kill()
        first.wait(10)
        before = read_checkpoint(out)
        generation_at_kill = worker.progress.generation
        mission = load_mission(TINY)
        dims = Dims.of_mission(mission)
        from common.bus.wire import unpack_plans

        saved_front = unpack_plans(before.state["front"], dims)
        assert len(saved_front) > 0
        assert wait_for(lambda: worker.progress.generation > generation_at_kill + 3, 20.0), "the island stopped"
        assert before.stop["time_limit_s"] == 6.0 and before.stop["expected_islands"] == 1
        # What a service manager restarts: mission, endpoint, --out and --resume-if-present (which
        # started the first one afresh); run id and stopping options come from the checkpoint
        # (without them the run would stall-stop after 10 rounds or never, not by the 6 s limit).
        second = subprocess.Popen([sys.executable, "-m", "wrnsga", "coordinator", str(TINY), "--listen", endpoint,
                                   "--out", str(out), "--resume-if-present"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        _, err = second.communicate(timeout=60)
        assert second.returncode == 0, err.decode()[-3000:]
        island.join(30.0)
        assert not island.is_alive()
    finally:
        for process in (first, second):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait(10)
        worker.stop("test over")
        island.join(30.0)
    after = read_checkpoint(out)
    assert after.run == run_id
    final_front = unpack_plans(after.state["front"], dims)
    assert covered(final_front, saved_front, archive_of(after)), "a plan of the checkpointed front was lost"
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["run_id"] == run_id and summary["stopped_by"] == "time limit" and summary["resumed"] is True
    (record,) = summary["islands"]
    assert record["id"] == "keeps-going" and record["status"] == "stopped"
    assert record["generations"] > generation_at_kill
    (result,) = results
    assert result.reason == "coordinator: time limit"  # type: ignore[attr-defined]
