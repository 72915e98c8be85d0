"""Sync mode end to end over real Zenoh sessions on 127.0.0.1 (free ports, fresh run ids): the same
front byte for byte from process islands, thread islands and separate commands, and a frozen
island that lets the run go on and marks it not reproducible.

With these settings two asynchronous runs of the same seed gave different fronts (checked by
hand: 92 and 93 plans of different md5), so a sync mode that leaked timing would fail here.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import wrnsga
from common.bus.keys import new_run_id
from common.bus.wire import RunSettings
from common.bus.zenoh_config import ZenohSettings
from common.fitness.evaluator import Fitness
from common.files.mission_file import load_mission
from coordinator.service import Coordinator, CoordinatorOptions, RunResult
from coordinator.state import StopRule
from waiting import wait_for

pytest.importorskip("zenoh")

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
DATASET_1 = ROOT / "missions" / "dataset-01.json"
SEED = 5
SMALL = {"max_generations": 24, "population_size": 12, "offspring_size": 40, "migration_interval": 3, "migrants": 2}


def solve_sync(in_process: bool, out: Path, run_id: str) -> dict[str, object]:
    result = wrnsga.solve(DATASET_1, islands=2, seed=SEED, sync=True, in_process=in_process, run_id=run_id, **SMALL)
    result.save(out)
    return result.summary


@pytest.fixture(scope="module")
def thread_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[bytes, dict[str, object]]:
    """The reference: front.csv and summary of a sync run with in-process (thread) islands."""
    out = tmp_path_factory.mktemp("threads")
    summary = solve_sync(True, out, new_run_id())
    return (out / "front.csv").read_bytes(), summary


def per_slot(summary: dict[str, object]) -> list[tuple[object, ...]]:
    """What must not depend on timing, island by island in slot order (ids may differ)."""
    islands = sorted(summary["islands"], key=lambda i: i["slot"])  # type: ignore[arg-type, index]
    return [(i["slot"], i["mix"], i["generations"], i["evaluations"], i["migrants_sent"], i["migrants_received"],
             i["status"]) for i in islands]


def test_sync_runs_with_process_and_thread_islands_write_the_same_front_byte_for_byte(
    tmp_path: Path, thread_run: tuple[bytes, dict[str, object]]
) -> None:
    """Twice with island processes (once through `wrnsga.solve`, once through `wrnsga solve
    --islands 2 --sync` as a process) and once with island threads, same mission, settings, seed
    and island count: front.csv is byte-identical, each run says it is reproducible, and every
    slot ran the same generations and evaluations and moved the same migrants."""
    reference, thread_summary = thread_run
    assert thread_summary["reproducibility"] == {"mode": "sync", "reproducible": True, "broken_at_epoch": None,
                                                 "reason": None, "epochs_merged": 8}
    assert int(thread_summary["valid_plans"]) > 20  # type: ignore[call-overload]
    solve_sync(False, tmp_path / "api", new_run_id())
    options = [f"--{name.replace('_', '-')}={value}" for name, value in SMALL.items()]
    command = subprocess.run(
        [sys.executable, "-m", "wrnsga", "solve", str(DATASET_1), "--islands", "2", "--sync", "--seed", str(SEED),
         "--out", str(tmp_path / "command"), *options],
        capture_output=True, timeout=120,
    )
    assert command.returncode == 0, command.stderr.decode()[-2000:]
    assert "reproducible (sync)" in command.stdout.decode()
    for name in ("api", "command"):
        assert (tmp_path / name / "front.csv").read_bytes() == reference, f"the {name} run differs"
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        assert summary["reproducibility"] == thread_summary["reproducibility"]
        assert per_slot(summary) == per_slot(thread_summary)
        assert summary["stopped_by"] == "every island reached the generation limit"


def test_coordinator_and_island_commands_in_sync_mode_write_the_same_front(
    tmp_path: Path, free_port: int, run_id: str, thread_run: tuple[bytes, dict[str, object]]
) -> None:
    """`wrnsga coordinator --sync` and two `wrnsga island` processes (which learn sync from the
    run settings) write the front.csv of `wrnsga.solve(..., sync=True)` with the same settings."""
    reference, thread_summary = thread_run
    endpoint = f"tcp/127.0.0.1:{free_port}"
    out = tmp_path / "out"
    options = [f"--{name.replace('_', '-')}={value}" for name, value in SMALL.items()]
    coordinator = subprocess.Popen(
        [sys.executable, "-m", "wrnsga", "coordinator", str(DATASET_1), "--listen", endpoint, "--islands", "2",
         "--out", str(out), "--run-id", run_id, "--seed", str(SEED), "--sync", *options],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    islands = [subprocess.Popen([sys.executable, "-m", "wrnsga", "island", "--connect", endpoint, "--run-id", run_id],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    try:
        outputs = [p.communicate(timeout=90) for p in islands]
        coordinator_out, coordinator_err = coordinator.communicate(timeout=90)
    finally:
        for process in (*islands, coordinator):
            if process.poll() is None:
                process.kill()
                process.wait(10)
    assert coordinator.returncode == 0, coordinator_err.decode()[-2000:]
    for process, (_, err) in zip(islands, outputs):
        assert process.returncode == 0, err.decode()[-2000:]
    assert (out / "front.csv").read_bytes() == reference
    summary = json.loads((out / "summary.json").read_text())
    # Both write the settings they ran with, the archive's resolutions settled from the mission.
    assert summary["settings"] == thread_summary["settings"] and summary["settings"]["sync"] is True
    assert summary["archive"] == thread_summary["archive"]
    assert summary["settings"]["epsilon"] == list(summary["archive"]["epsilon"].values())
    assert summary["reproducibility"]["reproducible"] is True
    assert per_slot(summary) == per_slot(thread_summary)


def test_a_frozen_island_lets_the_run_go_on_and_marks_it_not_reproducible_at_its_epoch(
    free_port: int, run_id: str
) -> None:
    """Two island processes in a sync run with a 2 s timeout; one is frozen (SIGSTOP) once epoch 3
    is merged. The other waits at most the timeout, then searches on to its generation limit;
    the run ends, and its reproducibility says false, at an epoch after the last one merged
    before the freeze, with a reason naming the frozen island or its lost report."""
    mission = load_mission(DATASET_1)
    fitness = Fitness.of(mission)
    endpoint = f"tcp/127.0.0.1:{free_port}"
    settings = RunSettings(population_size=12, offspring_size=40, max_generations=90, migration_interval=3, migrants=2,
                           sync=True, sync_timeout_s=2.0)
    options = CoordinatorOptions(run_id=run_id, zenoh=ZenohSettings(listen=(endpoint,)), settings=settings, seed=SEED,
                                 rule=StopRule(expected_islands=2, stall_rounds=1000, grace_s=60.0), final_timeout_s=10.0)
    islands: list[subprocess.Popen[bytes]] = []
    frozen: subprocess.Popen[bytes] | None = None
    with Coordinator(mission, options, fitness) as coordinator:
        outcome: dict[str, RunResult] = {}
        stop = threading.Event()
        thread = threading.Thread(target=lambda: outcome.setdefault("result", coordinator.run(stop)))
        thread.start()
        try:
            islands = [subprocess.Popen([sys.executable, "-m", "wrnsga", "island", "--connect", endpoint, "--run-id", run_id,
                                         "--island-id", f"frozen-test-{k}"],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for k in range(2)]
            sync = coordinator.state.sync
            assert sync is not None
            assert wait_for(lambda: sync.closed >= 3, 60.0), "the run never reached epoch 3"
            frozen = islands[1]
            os.kill(frozen.pid, signal.SIGSTOP)
            merged_before = sync.closed
            thread.join(90.0)
            assert not thread.is_alive(), "the run did not go on to its end"
        finally:
            stop.set()
            thread.join(30.0)
            for process in islands:
                if process.poll() is None:
                    process.kill()  # a stopped process dies of SIGKILL too
                    process.wait(10)
    result = outcome["result"]
    record = result.extra["reproducibility"]
    assert isinstance(record, dict) and record["mode"] == "sync" and record["reproducible"] is False, record
    assert merged_before < record["broken_at_epoch"] <= merged_before + 3, (merged_before, record)
    # Under load the coordinator may see the run end (the other island done, the frozen one's
    # token gone) before its own epoch timeout fires: both name why the epochs stopped.
    assert "frozen-test-1" in str(record["reason"]) or "no island left running" in str(record["reason"]), record
    by_id = {i["id"]: i for i in result.islands}
    assert by_id["frozen-test-0"]["status"] == "finished" and by_id["frozen-test-0"]["generations"] == 91
    assert by_id["frozen-test-1"]["status"] == "lost"
    assert result.front is not None and len(result.front) > 0
