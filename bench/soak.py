"""Soak benchmark of the island model (issue 6, item 6): 8 islands on loopback for a long run.

A `wrnsga coordinator` process and N `wrnsga island` processes on 127.0.0.1; this process is an
observer on the same Zenoh network that decodes every `front` message the islands send. Figures:
messages and bytes per second received by the coordinator, dropped messages by reason (must be
none under normal load), the coordinator's resident memory sampled over the run (must stay
flat: the growth from the first sample after warm-up to the last), and whether the global front
equals the offline non-dominated merge of every front the observer saw (objective vectors of
the valid plans, rounded to 9 digits).

    python bench/soak.py [--duration-s 600] [--islands 8] [--mission missions/dataset-01.json]
        [--sample-s 5] [--json PATH]

Loopback only. The coordinator's final checkpoint (`checkpoint.msgpack`) gives its front.
"""
from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import zenoh  # noqa: E402

from common.mission.encoding import PlanBatch  # noqa: E402
from common.errors import ProtocolError  # noqa: E402
from common.bus.keys import RunKeys, new_run_id  # noqa: E402
from common.files.mission_file import load_mission  # noqa: E402
from common.search.pareto import front_of  # noqa: E402
from common.bus.wire import Dims, FrontMessage, unpack_plans  # noqa: E402
from common.bus.zenoh_config import peer  # noqa: E402
from coordinator.checkpoint import read_checkpoint  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def rss_mib(pid: int) -> float | None:
    """Resident memory of `pid` in MiB (Linux /proc), or None once it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def objective_set(batch: PlanBatch | None) -> list[tuple[float, ...]]:
    if batch is None or len(batch) == 0:
        return []
    valid = batch.take(np.flatnonzero(batch.violations == 0))
    return sorted(tuple(float(x) for x in np.round(row, 9)) for row in valid.objectives)


def soak(mission_path: Path, islands: int, duration_s: float, sample_s: float) -> dict[str, object]:
    mission = load_mission(mission_path)
    dims = Dims.of_mission(mission)
    run = new_run_id()
    keys = RunKeys(run)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = Path(tempfile.mkdtemp(prefix="wrnsga-soak-"))
    seen: list[PlanBatch] = []
    observed = {"messages": 0, "bytes": 0, "undecodable": 0}
    lock = threading.Lock()

    def on_front(sample: zenoh.Sample) -> None:
        payload = sample.payload.to_bytes()
        try:
            message = FrontMessage.decode(payload, run=run, dims=dims)
        except ProtocolError:
            with lock:
                observed["undecodable"] += 1
            return
        with lock:
            observed["messages"] += 1
            observed["bytes"] += len(payload)
            if message.front is not None and len(message.front):
                seen.append(message.front)

    coordinator = subprocess.Popen(
        [sys.executable, "-m", "wrnsga", "coordinator", str(mission_path), "--listen", endpoint, "--islands", str(islands),
         "--out", str(out), "--run-id", run, "--time-limit", str(duration_s), "--stall-rounds", "100000000",
         "--max-generations", "100000000", "--checkpoint-every", "50"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    island_processes: list[subprocess.Popen[bytes]] = []
    samples: list[tuple[float, float]] = []
    began = time.monotonic()
    with zenoh.open(zenoh.Config.from_json5(peer(listen=("tcp/127.0.0.1:0",), connect=(endpoint,)))) as observer:
        observer.declare_subscriber(keys.fronts, on_front)
        try:
            for i in range(islands):
                island_processes.append(subprocess.Popen(
                    [sys.executable, "-m", "wrnsga", "island", "--connect", endpoint, "--run-id", run,
                     "--island-id", f"soak-{i}", "--listen", "tcp/127.0.0.1:0"],
                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
            tick = threading.Event()
            while coordinator.poll() is None and time.monotonic() - began < duration_s + 300:
                rss = rss_mib(coordinator.pid)
                if rss is not None:
                    samples.append((time.monotonic() - began, rss))
                tick.wait(sample_s)
            _, err = coordinator.communicate(timeout=120)
            if coordinator.returncode != 0:
                raise RuntimeError(f"coordinator failed: {err.decode()[-2000:]}")
            for process in island_processes:
                process.wait(60)
            tick.wait(0.5)  # the last reports are already in; let the observer's callbacks finish
        finally:
            for process in [coordinator, *island_processes]:
                if process.poll() is None:
                    process.kill()
                    process.wait(10)
    summary = json.loads((out / "summary.json").read_text())
    checkpoint = read_checkpoint(out)
    global_front = unpack_plans(checkpoint.state["front"], dims) if checkpoint.state["front"] is not None else None
    with lock:
        offline = front_of(PlanBatch.concat(seen), one_per_objective_vector=True) if seen else None
        observed_copy = dict(observed)
    wall = float(summary["wall_time_s"])
    warm = [rss for t, rss in samples if t >= min(30.0, duration_s / 4)] or [rss for _, rss in samples]
    return {
        "mission": mission_path.name,
        "islands": islands,
        "duration_s": duration_s,
        "wall_time_s": wall,
        "stopped_by": summary["stopped_by"],
        "messages_received": summary["messages_received"],
        "messages_per_s": summary["messages_received"] / wall if wall > 0 else 0.0,
        "bytes_per_s": summary["bytes_received"] / wall if wall > 0 else 0.0,
        "max_event_backlog": summary.get("max_event_backlog"),
        "observer_messages": observed_copy["messages"],
        "observer_undecodable": observed_copy["undecodable"],
        "dropped_messages": summary["dropped_messages"],
        "generations": summary["generations"],
        "evaluations": summary["evaluations"],
        "island_statuses": sorted({str(i["status"]) for i in summary["islands"]}),
        "global_front_valid_plans": len(objective_set(global_front)),
        "front_equals_offline_merge": objective_set(global_front) == objective_set(offline),
        "rss_mib_first": warm[0] if warm else None,
        "rss_mib_last": warm[-1] if warm else None,
        "rss_mib_max": max(warm) if warm else None,
        "rss_growth_pct": 100.0 * (warm[-1] - warm[0]) / warm[0] if warm else None,
        "rss_samples": samples,
        "out": str(out),
    }


def print_table(result: dict[str, object]) -> None:
    rows = [(k, result[k]) for k in (
        "mission", "islands", "wall_time_s", "stopped_by", "messages_received", "messages_per_s", "bytes_per_s",
        "max_event_backlog",
        "observer_messages", "dropped_messages", "generations", "evaluations", "island_statuses",
        "global_front_valid_plans", "front_equals_offline_merge", "rss_mib_first", "rss_mib_last", "rss_mib_max",
        "rss_growth_pct")]
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        text = f"{value:,.1f}" if isinstance(value, float) else str(value)
        print(f"{key:<{width}}  {text}")
    samples = result["rss_samples"]
    assert isinstance(samples, list)
    step = max(1, len(samples) // 10)
    print("coordinator RSS over time (s: MiB): " + ", ".join(f"{t:.0f}: {m:.1f}" for t, m in samples[::step]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=600.0)
    parser.add_argument("--islands", type=int, default=8)
    parser.add_argument("--mission", type=Path, default=ROOT / "missions" / "dataset-01.json")
    parser.add_argument("--sample-s", type=float, default=5.0)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    result = soak(args.mission, args.islands, args.duration_s, args.sample_s)
    print_table(result)
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
