"""One coordinator, many islands (issue 13, part 4): a real `wrnsga coordinator` process and 16,
32 and 64 replay islands (bench/replay.py) that join it as real islands do and send the reports
that real islands of the dataset sent, at their pace.

The reports are recorded once per (dataset, traces, generations, seed) by running `--traces`
engines in lockstep with ring migration (cached in the temp directory); island in slot s replays
trace s mod `--traces` with its own id, assigned mix and sequence numbers, pre-encoded before
the start, and each put waits for its recorded time (the engine's CPU time per generation: the
pace of an island that has a core to itself). Islands report as real ones do
(`island.reporting`: only when their front changed, a heartbeat otherwise); past the recording
an island reports as a converged one (heartbeats only). `--report-interval N` replays what
islands send with RunSettings.report_interval N (`--report-interval` of `coordinator` and
`solve --islands`; default 1, a report tick per generation). Migrants are not replayed: the coordinator does
not receive them (islands send them to each other).

Figures per island count, over `--duration-s` of search after a 2 s warm-up: the coordinator
process's CPU time over wall time (all its threads, from /proc; split into its main Python
thread and the rest: Zenoh's threads, which also run the subscription callbacks), the most
events that waited in its queue (`max_event_backlog`), dropped messages (summary.json's, and
whether the coordinator counted every report the islands put: reports lost with a link reset
never reach its decoder, so summary.json does not count them), whether the global archive
holds the boxes of the offline epsilon merge of every plan sent and only plans that were sent,
and the machine's load (1-minute load average, CPU busy over the window, the replay processes'
share) since on 2 cores the replaying islands compete with the coordinator.

    python bench/coordinator_scale.py [--islands 16 32 64] [--duration-s 30] [--dataset 8]
        [--traces 16] [--trace-generations 800] [--report-interval 1 [5 ...]] [--processes 4] [--speed 1] [--mesh]
        [--profile DIR] [--py-spy DIR] [--quick] [--json PATH]

`--quick`: 16 islands, 10 s, a small trace (4 x 150 generations). `--profile DIR`: the
coordinator runs under cProfile (its CPU figures are then inflated) and the top functions are
printed; `--py-spy DIR`: py-spy samples it over the window instead (no slowdown), and the main
thread's time per step is printed. Goal: 64 islands at under 10 % of one core, none dropped.
Loopback only.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import pstats
import queue
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.replay import ReplayOptions, ReplayResult, TraceFile, group_main, record_traces, sent_indices  # noqa: E402
from common.bus.keys import new_run_id  # noqa: E402
from common.bus.wire import Dims, RunSettings, unpack_plans  # noqa: E402
from common.files.mission_file import load_mission  # noqa: E402
from common.fitness.evaluator import Fitness  # noqa: E402
from common.fitness.scales import archive_spec_for  # noqa: E402
from common.mission.encoding import PlanBatch  # noqa: E402
from common.search.pareto import plan_keys  # noqa: E402
from common.search.plan_archive import ArchiveSpec, PlanArchive  # noqa: E402
from coordinator.checkpoint import read_checkpoint  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CLOCK_TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")
WARMUP_S = 2.0
GOAL_CPU_SHARE = 0.10


# -- /proc ------------------------------------------------------------------------------------
def _stat_fields(path: Path) -> list[str] | None:
    try:
        text = path.read_text()
    except OSError:
        return None
    return text[text.rfind(")") + 2:].split()  # after "pid (comm) "


def process_cpu_s(pid: int) -> float:
    """User + system CPU time of every thread of `pid` (s), 0.0 once it is gone."""
    fields = _stat_fields(Path(f"/proc/{pid}/stat"))
    return (int(fields[11]) + int(fields[12])) * CLOCK_TICK_S if fields else 0.0


def thread_cpu_s(pid: int) -> dict[str, float]:
    """CPU time (s) of `pid`'s threads grouped by name (digits dropped: `rx-0`, `rx-1` -> `rx-`);
    the main thread is `main`."""
    groups: dict[str, float] = {}
    for task in Path(f"/proc/{pid}/task").glob("*"):
        fields = _stat_fields(task / "stat")
        if fields is None:
            continue
        try:
            name = "main" if int(task.name) == pid else (task / "comm").read_text().strip().rstrip("0123456789")
        except OSError:
            continue
        groups[name] = groups.get(name, 0.0) + (int(fields[11]) + int(fields[12])) * CLOCK_TICK_S
    return groups


def system_cpu() -> tuple[float, float]:
    """(busy, total) jiffies of every core since boot (/proc/stat)."""
    values = [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    idle = values[3] + values[4]
    return float(sum(values) - idle), float(sum(values))


def load_average() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


# -- traces -----------------------------------------------------------------------------------
def traces_for(mission_path: Path, fitness: Fitness, dims: Dims, settings: RunSettings, traces: int, generations: int,
               seed: int, path: Path | None) -> tuple[Path, TraceFile]:
    """The cached traces, recorded first if missing."""
    if path is None:
        name = f"traces-v2-{mission_path.stem}-k{traces}-g{generations}-s{seed}-o{settings.offspring_size}.msgpack"
        path = Path(tempfile.gettempdir()) / "wrnsga-bench" / name
    if not path.exists():
        print(f"recording {traces} traces x {generations} generations of {mission_path.name} -> {path}", file=sys.stderr)
        began = time.monotonic()

        def tick(generation: int) -> None:
            if (generation + 1) % 50 == 0:
                print(f"  generation {generation + 1}/{generations} ({time.monotonic() - began:.0f} s)", file=sys.stderr)

        record_traces(fitness, mission_path.name, settings, traces, generations, seed, progress=tick).save(path)
    return path, TraceFile.load(path, dims)


def describe_traces(traces: TraceFile) -> dict[str, object]:
    cpu = np.concatenate([t.step_cpu_s for t in traces.traces])
    return {"traces": len(traces.traces), "generations": traces.traces[0].generations,
            "generation_cpu_ms_mean": 1000.0 * float(cpu.mean()), "recorded_s": float(cpu.sum()) / len(traces.traces),
            "pool_plans": [len(t.pool) for t in traces.traces], "final_front_sizes": [len(t.fronts[-1]) for t in traces.traces]}


# -- one measurement --------------------------------------------------------------------------
def box_set(batch: PlanBatch | None, spec: ArchiveSpec) -> set[tuple[int, ...]]:
    if batch is None or len(batch) == 0:
        return set()
    boxes = np.floor((batch.objectives - np.asarray(spec.anchors)) / np.asarray(spec.epsilon)).astype(np.int64)
    return {tuple(int(x) for x in row) for row in boxes}


def merge_check(traces: TraceFile, results: list[ReplayResult], front: PlanBatch | None, spec: ArchiveSpec,
                options: ReplayOptions) -> dict[str, object]:
    """The global archive against the offline epsilon merge of everything the islands sent."""
    streams = {k: options.stream(trace) for k, trace in enumerate(traces.traces)}
    chosen: dict[int, set[int]] = {}
    for result in results:
        if result.trace >= 0:
            chosen.setdefault(result.trace, set()).update(int(i) for i in sent_indices(streams[result.trace], result))
    parts = [traces.traces[k].plans_of(np.asarray(sorted(ix), dtype=np.int64)) for k, ix in chosen.items() if ix]
    sent = PlanBatch.concat(parts) if parts else None
    offline = PlanArchive(spec)
    if sent is not None:
        offline.offer(sent.take(np.flatnonzero(sent.violations == 0)))
    sent_keys = {bytes(k) for k in plan_keys(sent.genomes)} if sent is not None else set()
    front_keys = {bytes(k) for k in plan_keys(front.genomes)} if front is not None and len(front) else set()
    boxes, offline_boxes = box_set(front, spec), box_set(offline.front(), spec)
    return {"plans_sent_distinct": len(sent_keys), "global_front": len(front_keys), "offline_front": len(offline_boxes),
            "boxes_equal": boxes == offline_boxes, "archived_plans_were_sent": front_keys <= sent_keys,
            "boxes_missing": len(offline_boxes - boxes), "boxes_extra": len(boxes - offline_boxes)}


def measure(islands: int, report_interval: int, args: argparse.Namespace, mission_path: Path, trace_path: Path, traces: TraceFile,
            dims: Dims, spec: ArchiveSpec) -> dict[str, object]:
    settings = traces.settings
    run = new_run_id()
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = Path(tempfile.mkdtemp(prefix=f"wrnsga-scale-{islands}-"))
    time_limit = WARMUP_S + args.duration_s + 1.0
    command = [sys.executable]
    profile_path = None
    if args.profile is not None:
        args.profile.mkdir(parents=True, exist_ok=True)
        profile_path = args.profile / f"coordinator-{islands}.prof"
        command += ["-m", "cProfile", "-o", str(profile_path)]
    command += ["-m", "wrnsga", *(["--verbose"] if args.verbose else []), "coordinator", str(mission_path), "--listen", endpoint, "--islands", str(islands),
                "--out", str(out), "--run-id", run, "--time-limit", str(time_limit), "--stall-rounds", "100000000",
                "--max-generations", "100000000", "--grace", "600", "--seed", str(args.seed),
                "--population-size", str(settings.population_size), "--offspring-size", str(settings.offspring_size),
                "--mutation-rate", str(settings.mutation_rate), "--migration-interval", str(settings.migration_interval),
                "--migrants", str(settings.migrants)]
    stderr = (out / "coordinator.log").open("wb")
    coordinator = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=stderr, cwd=ROOT)
    context = multiprocessing.get_context("spawn")  # docs/ZENOH.md pitfall 2: never fork
    events: multiprocessing.Queue = context.Queue()
    ids = [f"replay-{i:03d}" for i in range(islands)]
    groups = [ids[p::args.processes] for p in range(min(args.processes, islands))]
    template = ReplayOptions(endpoint, run, "", args.duration_s + WARMUP_S, speed=args.speed,
                             report_interval=report_interval, mesh=args.mesh, seed=args.seed)
    replayers = []
    for p, group in enumerate(groups):
        options = [replace(template, island=island) for island in group]
        process = context.Process(target=group_main, args=(options, str(trace_path), dims, events), name=f"replay-{p}")
        process.start()
        replayers.append(process)
    joined: set[str] = set()
    started: set[str] = set()
    failures: list[dict[str, object]] = []
    results: list[ReplayResult] = []

    def take(timeout_s: float) -> bool:
        try:
            name, data = events.get(timeout=timeout_s)
        except queue.Empty:
            return False
        if name == "joined":
            joined.add(str(data["island"]))
        elif name == "started":
            started.add(str(data["island"]))
        elif name == "failed":
            failures.append(data)
        elif name == "done":
            results.append(ReplayResult(**data))  # type: ignore[arg-type]
        return True

    try:
        deadline = time.monotonic() + 180.0
        while len(started) < islands and not failures and coordinator.poll() is None and time.monotonic() < deadline:
            take(0.5)
        if len(started) < islands:
            raise RuntimeError(f"{len(started)} of {islands} islands started (joined {len(joined)}), failures {failures[:3]}, "
                               f"coordinator {'exited' if coordinator.poll() is not None else 'running'}; log {out}")
        began = time.monotonic()
        while time.monotonic() - began < WARMUP_S:
            take(0.1)
        spy = None
        if args.py_spy is not None:
            args.py_spy.mkdir(parents=True, exist_ok=True)
            spy_path = args.py_spy / f"coordinator-{islands}-r{report_interval}.txt"
            spy = subprocess.Popen([py_spy_command(), "record", "--pid", str(coordinator.pid), "--duration",
                                    str(max(1, int(args.duration_s))), "--rate", "100", "--nonblocking", "--threads",
                                    "--format", "raw", "--output", str(spy_path)],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        samples = []  # (t, coordinator cpu, system busy, system total, replay cpu)
        first_threads = thread_cpu_s(coordinator.pid)
        window_end = time.monotonic() + args.duration_s
        while True:
            now = time.monotonic()
            busy, total = system_cpu()
            samples.append((now, process_cpu_s(coordinator.pid), busy, total,
                            sum(process_cpu_s(p.pid) for p in replayers if p.pid is not None)))
            if now >= window_end:
                break
            next_at = min(window_end, now + 1.0)
            while time.monotonic() < next_at:
                take(max(0.0, next_at - time.monotonic()))
        last_threads = thread_cpu_s(coordinator.pid)
        load1 = load_average()
        if spy is not None:
            spy.wait(timeout=60)
        deadline = time.monotonic() + 120.0
        while (len(results) < islands and not failures) and time.monotonic() < deadline:
            take(0.5)
        coordinator.wait(timeout=120)
    finally:
        if coordinator.poll() is None:  # only on a failure: replay islands then leave on its absence
            coordinator.kill()
            coordinator.wait(10)
        for process in replayers:
            process.join(60)
            if process.is_alive():
                process.kill()
                process.join(10)
        stderr.close()
    if coordinator.returncode != 0:
        raise RuntimeError(f"coordinator exited {coordinator.returncode}: see {out / 'coordinator.log'}")
    summary = json.loads((out / "summary.json").read_text())
    state = read_checkpoint(out).state
    front = unpack_plans(state["front"], dims) if state["front"] is not None else None
    t0, c0, b0, n0, r0 = samples[0]
    t1, c1, b1, n1, r1 = samples[-1]
    wall = t1 - t0
    shares = [(samples[i + 5][1] - samples[i][1]) / (samples[i + 5][0] - samples[i][0]) for i in range(len(samples) - 5)]
    threads = {name: (last_threads.get(name, 0.0) - first_threads.get(name, 0.0)) / wall for name in last_threads}
    sent = sum(r.messages_sent for r in results)
    cores = os.cpu_count() or 1
    row: dict[str, object] = {
        "islands": islands,
        "report_interval": report_interval,
        "window_s": wall,
        "messages_per_s": sum(r.steps for r in results) / time_limit,  # the reports put during the search
        "coordinator_cpu_share": (c1 - c0) / wall,
        "coordinator_cpu_share_peak_5s": max(shares) if shares else None,
        "coordinator_main_thread_share": threads.get("main", 0.0),
        "coordinator_other_threads_share": sum(v for k, v in threads.items() if k != "main"),
        "coordinator_threads": dict(sorted(threads.items(), key=lambda kv: -kv[1])),
        "max_event_backlog": summary.get("max_event_backlog"),
        "dropped_messages": summary["dropped_messages"],
        "messages_sent": sent,
        "messages_received": summary["messages_received"],
        "bytes_received": summary["bytes_received"],
        "sent_equals_received": sent == summary["messages_received"],
        "lost_reports": summary.get("lost_reports"),  # gaps in the islands' seq, as the coordinator counted them
        "island_control_dropped": sum(sum(r.control_dropped.values()) for r in results),
        "rounds": summary.get("rounds"),
        "stopped_by": summary["stopped_by"],
        "island_statuses": sorted({str(i["status"]) for i in summary["islands"]}),
        "final_reports": sum(r.final_sent for r in results),
        "stream_exhausted": sum(r.stream_exhausted for r in results),
        "replay_max_lag_s": max((r.max_lag_s for r in results), default=0.0),
        "replay_mean_lag_s": float(np.mean([r.mean_lag_s for r in results])) if results else 0.0,
        "load_average_1min": load1,
        "machine_busy_share": (b1 - b0) / (n1 - n0) if n1 > n0 else None,
        "replay_cpu_share": (r1 - r0) / wall,
        "cores": cores,
        "failures": failures,
        "per_island": {r.island: {"slot": r.slot, "put": r.messages_sent, "max_lag_s": r.max_lag_s,
                                  "received": next((int(i["reports"]) for i in summary["islands"] if i["id"] == r.island), 0)}
                       for r in results},
        "out": str(out),
        **merge_check(traces, results, front, spec, template),
    }
    if profile_path is not None and profile_path.exists():
        row["profile"] = str(profile_path)
    if args.py_spy is not None and spy_path.exists():
        row["py_spy"] = str(spy_path)
        row["py_spy_main_thread"] = main_thread_profile(spy_path)
    return row


def py_spy_command() -> str:
    """py-spy next to this interpreter (pip install py-spy), else on PATH."""
    beside = Path(sys.executable).with_name("py-spy")
    return str(beside) if beside.exists() else "py-spy"


def main_thread_profile(path: Path, top: int = 12) -> dict[str, object]:
    """From py-spy's raw output (`thread (id): name;frame;frame ... count`, outermost first; idle
    samples left out): the share of the main thread's samples spent in each coordinator step
    and, by own time, in each function."""
    inclusive: dict[str, int] = {}
    own: dict[str, int] = {}
    total = 0
    for line in path.read_text().splitlines():
        stack, _, count_text = line.rpartition(" ")
        frames = stack.split(";")
        if not frames or "MainThread" not in frames[0] or not count_text.isdigit():
            continue
        count = int(count_text)
        total += count
        names = [f.split(" (")[0] for f in frames[1:]]
        for name in {n.rsplit(".", 1)[-1] for n in names}:
            inclusive[name] = inclusive.get(name, 0) + count
        if names:
            own[names[-1]] = own.get(names[-1], 0) + count
    steps = ("_on_front", "decode", "keys_of", "entering", "_verify", "accept_report", "_check_round", "round_ended",
             "checkpoint", "_publish_topology", "_answer", "stop_reason", "wait")
    return {"samples": total,
            "inclusive": {name: inclusive.get(name, 0) / total for name in steps} if total else {},
            "own": {name: count / total for name, count in sorted(own.items(), key=lambda kv: -kv[1])[:top]} if total else {}}


def print_table(rows: list[dict[str, object]]) -> None:
    header = (f"{'isl':>3} {'rep':>3} {'msg/s':>6} {'cpu%':>6} {'peak5s':>6} {'main%':>6} {'zenoh%':>6} {'backlog':>7} {'drops':>5} "
              f"{'lost':>5} {'sent=rcvd':>9} {'boxes=':>6} {'sent⊇':>5} {'front':>5} {'load1':>5} {'busy%':>5} {'replay%':>7} {'lag ms':>6}")
    print(header)
    for r in rows:
        drops = sum(r["dropped_messages"].values()) + int(r["island_control_dropped"])  # type: ignore[union-attr]
        peak = r["coordinator_cpu_share_peak_5s"]
        print(f"{r['islands']:>3} {r['report_interval']:>3} {r['messages_per_s']:>6.0f} {100 * r['coordinator_cpu_share']:>6.1f} "
              f"{100 * peak if peak is not None else float('nan'):>6.1f} {100 * r['coordinator_main_thread_share']:>6.1f} "
              f"{100 * r['coordinator_other_threads_share']:>6.1f} {r['max_event_backlog']:>7} {drops:>5} "
              f"{r['lost_reports']!s:>5} {str(r['sent_equals_received']):>9} {str(r['boxes_equal']):>6} {str(r['archived_plans_were_sent']):>5} "
              f"{r['global_front']:>5} {r['load_average_1min']:>5.1f} {100 * (r['machine_busy_share'] or 0):>5.0f} "
              f"{100 * r['replay_cpu_share']:>7.1f} {1000 * r['replay_max_lag_s']:>6.0f}")
    print("cpu%: coordinator process CPU time / wall time (100 = one core); main%: its Python loop thread; "
          "zenoh%: its other threads (Zenoh I/O and the subscription callbacks); busy%: both cores, everything running; "
          "lost: reports the coordinator counted lost (seq gaps)")


def print_profile(path: Path, top: int = 18) -> None:
    print(f"-- {path.name}: top functions by own time (main thread)")
    stats = pstats.Stats(str(path))
    stats.sort_stats("tottime").print_stats(top)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--islands", type=int, nargs="+", default=[16, 32, 64])
    parser.add_argument("--duration-s", type=float, default=30.0, help="measured seconds of search per island count")
    parser.add_argument("--dataset", type=int, default=8)
    parser.add_argument("--traces", type=int, default=16, help="distinct recorded islands (slot s replays trace s mod this)")
    parser.add_argument("--trace-generations", type=int, default=800)
    parser.add_argument("--trace", type=Path, default=None, help="trace file (default: cached in the temp directory)")
    parser.add_argument("--processes", type=int, default=4, help="replay processes (islands run as threads in them)")
    parser.add_argument("--report-interval", type=int, nargs="+", default=[1],
                        help="generations between an island's reports (RunSettings.report_interval; islands default to 1)")
    parser.add_argument("--speed", type=float, default=1.0, help="report pace relative to the recorded one")
    parser.add_argument("--mesh", action="store_true", help="islands also listen, forming a full mesh as real ones do")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--profile", type=Path, default=None, help="run the coordinator under cProfile, files here")
    parser.add_argument("--py-spy", type=Path, default=None,
                        help="sample the coordinator with py-spy (pip install py-spy) over the window, files here")
    parser.add_argument("--verbose", action="store_true", help="the coordinator logs every notable event (OUT/coordinator.log)")
    parser.add_argument("--quick", action="store_true", help="16 islands, 10 s, a 4 x 150 generation trace")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    if args.quick:
        args.islands, args.duration_s, args.traces, args.trace_generations = [16], 10.0, 4, 150
    mission_path = ROOT / "missions" / f"dataset-{args.dataset:02d}.json"
    fitness = Fitness.of(load_mission(mission_path))
    dims = Dims.of_mission(fitness.mission)
    spec = archive_spec_for(fitness, "epsilon", None)
    settings = replace(RunSettings(), epsilon=spec.epsilon)
    trace_path, traces = traces_for(mission_path, fitness, dims, settings, args.traces, args.trace_generations, args.seed,
                                    args.trace)
    about = describe_traces(traces)
    print(f"{mission_path.name}: {about['traces']} traces x {about['generations']} generations, "
          f"{about['generation_cpu_ms_mean']:.1f} ms CPU per generation (the replay pace x{args.speed:g}), "
          f"{about['recorded_s']:.1f} s recorded per island, final fronts {about['final_front_sizes']}", file=sys.stderr)
    rows = []
    for report_interval in args.report_interval:
        for islands in args.islands:
            print(f"measuring {islands} islands, a report every {report_interval} generations, for {args.duration_s:g} s",
                  file=sys.stderr)
            rows.append(measure(islands, report_interval, args, mission_path, trace_path, traces, dims, spec))
    print_table(rows)
    for row in rows:
        if "profile" in row:
            print_profile(Path(str(row["profile"])))
        if "py_spy_main_thread" in row:
            spied = row["py_spy_main_thread"]
            print(f"-- py-spy, {row['islands']} islands, main thread ({spied['samples']} samples), share of samples in:")
            print("   " + ", ".join(f"{k} {100 * v:.0f}%" for k, v in spied["inclusive"].items()))
            print("   own time: " + ", ".join(f"{k} {100 * v:.0f}%" for k, v in spied["own"].items()))
    if args.json is not None:
        document = {"mission": mission_path.name, "duration_s": args.duration_s, "speed": args.speed, "mesh": args.mesh,
                    "goal_cpu_share": GOAL_CPU_SHARE, "trace": {**about, "path": str(trace_path)}, "rows": rows}
        args.json.write_text(json.dumps(document, indent=2))


if __name__ == "__main__":
    main()
