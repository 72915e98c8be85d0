"""What the reproducible island mode (`--sync`) costs against the asynchronous one (issue 13):
the same run both ways at equal generations, island processes over loopback Zenoh
(`wrnsga.solve(..., islands=N, sync=...)`), a few repeats taken in turns (async then sync, then
sync then async, ...) after an untimed warm-up run, so that a background load and warm caches
fall on both alike.

Per run: wall time of the whole `solve` call (island start-up included) and the coordinator's
own run time; evaluations (equal generations give equal evaluations in both modes); the
islands' time spent waiting at epochs (sync_wait_s, summed over islands, and as a share of
their loop time); the global front's size; and whether the run says it is reproducible. The
summary row per dataset gives the median wall time of each mode and the ratio.

    python bench/sync_cost.py [--datasets 4 8] [--islands 2] [--generations 100] [--repeats 3]
        [--migration-interval 5] [--seed 3] [--in-process] [--json PATH]

Loopback only. Fronts differ between async repeats (that is the point of --sync); the sync
repeats' front.csv are compared byte for byte and the table says whether they matched.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import logging
import statistics
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import wrnsga  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Row:
    dataset: int
    mode: str
    repeat: int
    islands: int
    generations: int
    evaluations: int
    solve_wall_s: float
    run_wall_s: float
    sync_wait_s: float
    sync_wait_share: float
    front_size: int
    front_md5: str
    reproducible: bool


def run_one(dataset: int, sync: bool, repeat: int, args: argparse.Namespace) -> Row:
    mission = ROOT / "missions" / f"dataset-{dataset:02d}.json"
    began = time.perf_counter()
    result = wrnsga.solve(mission, islands=args.islands, seed=args.seed, sync=sync, in_process=args.in_process,
                          max_generations=args.generations, migration_interval=args.migration_interval,
                          stall_generations=10**6, stall_rounds=10**6)
    wall = time.perf_counter() - began
    with tempfile.TemporaryDirectory() as out:
        result.save(out)
        md5 = hashlib.md5((Path(out) / "front.csv").read_bytes()).hexdigest()
    summary = result.summary
    islands = summary["islands"]
    waited = sum(float(i.get("sync_wait_s", 0.0)) for i in islands)
    busy = sum(float(i.get("busy_s", 0.0)) for i in islands)
    record = summary["reproducibility"]
    return Row(
        dataset=dataset, mode="sync" if sync else "async", repeat=repeat, islands=args.islands,
        generations=int(summary["generations"]), evaluations=int(summary["evaluations"]),
        solve_wall_s=wall, run_wall_s=float(summary["wall_time_s"]), sync_wait_s=waited,
        sync_wait_share=waited / (busy + waited) if busy + waited > 0 else 0.0,
        front_size=len(result.batch), front_md5=md5, reproducible=bool(record["reproducible"]),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--datasets", type=int, nargs="+", default=[4, 8])
    parser.add_argument("--islands", type=int, default=2)
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--migration-interval", type=int, default=5)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--in-process", action="store_true", help="islands as threads (default: processes)")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(levelname)s %(name)s %(message)s")
    rows: list[Row] = []
    summaries: list[dict[str, object]] = []
    for dataset in args.datasets:
        mine: list[Row] = []
        run_one(dataset, False, -1, argparse.Namespace(**{**vars(args), "generations": 1}))  # warm caches, untimed
        for repeat in range(args.repeats):
            # Alternate which mode goes first, so that neither always follows the other.
            for sync in ((False, True) if repeat % 2 == 0 else (True, False)):
                row = run_one(dataset, sync, repeat, args)
                mine.append(row)
                print(f"  dataset {dataset} {row.mode} #{repeat}: {row.solve_wall_s:.1f} s", file=sys.stderr)
        rows += mine
        walls = {m: [r.solve_wall_s for r in mine if r.mode == m] for m in ("async", "sync")}
        runs = {m: [r.run_wall_s for r in mine if r.mode == m] for m in ("async", "sync")}
        sync_rows = [r for r in mine if r.mode == "sync"]
        summaries.append({
            "dataset": dataset,
            "islands": args.islands,
            "generations": args.generations,
            "repeats": args.repeats,
            "async_median_s": statistics.median(walls["async"]),
            "sync_median_s": statistics.median(walls["sync"]),
            "ratio": statistics.median(walls["sync"]) / statistics.median(walls["async"]),
            "async_run_median_s": statistics.median(runs["async"]),
            "sync_run_median_s": statistics.median(runs["sync"]),
            "sync_wait_share_median": statistics.median(r.sync_wait_share for r in sync_rows),
            "sync_fronts_identical": len({r.front_md5 for r in sync_rows}) == 1,
            "async_fronts_distinct": len({r.front_md5 for r in mine if r.mode == "async"}),
        })
    header = (f"{'data':>4} {'mode':>5} {'#':>2} {'gens':>5} {'evals':>7} {'solve s':>8} {'run s':>7} "
              f"{'wait s':>7} {'wait %':>6} {'front':>5}  md5       reproducible")
    print(header)
    for r in rows:
        print(f"{r.dataset:>4} {r.mode:>5} {r.repeat:>2} {r.generations:>5} {r.evaluations:>7} {r.solve_wall_s:>8.2f} "
              f"{r.run_wall_s:>7.2f} {r.sync_wait_s:>7.2f} {100 * r.sync_wait_share:>6.1f} {r.front_size:>5}  "
              f"{r.front_md5[:8]}  {r.reproducible}")
    print()
    print(f"{'data':>4} {'async s':>8} {'sync s':>7} {'ratio':>6} {'async run s':>11} {'sync run s':>10} "
          f"{'wait %':>6}  sync fronts identical / async fronts distinct")
    for s in summaries:
        print(f"{s['dataset']:>4} {s['async_median_s']:>8.2f} {s['sync_median_s']:>7.2f} {s['ratio']:>6.2f} "
              f"{s['async_run_median_s']:>11.2f} {s['sync_run_median_s']:>10.2f} "
              f"{100 * float(s['sync_wait_share_median']):>6.1f}  {s['sync_fronts_identical']} / "  # type: ignore[arg-type]
              f"{s['async_fronts_distinct']} of {s['repeats']}")
    if args.json:
        args.json.write_text(json.dumps({"runs": [asdict(r) for r in rows], "summary": summaries}, indent=2))


if __name__ == "__main__":
    main()
