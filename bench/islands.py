"""The island model against one island (issue 4, "Benchmark"): on datasets 8 and 12, 1, 2 and 4
islands (coordinator + island processes over loopback Zenoh, `wrnsga.solve`; 1 island is the
plain engine in one process), at equal total
evaluations and at equal wall time.

Per run: hypervolume of the global front on bounds shared by every run of the dataset
(exact up to --exact-hv-max-points valid plans, else the quasi-Monte-Carlo estimate, marked
`~`), generations to the first valid plan (earliest island), wall time, messages and bytes per
second (all islands' sends over the run's wall time), and the share of an island's loop time
spent on messaging (worst island; CPU time of the loop thread, and wall time). Bar: under 2 %.

    python bench/islands.py [--datasets 8 12] [--islands 1 2 4] [--seeds 1]
        [--evaluations 60000] [--wall-s 20] [--modes evaluations wall] [--quick] [--json PATH]

`--quick`: dataset 8 only, 1 and 2 islands, 9,000 evaluations and 5 s. Loopback only.
"""
from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common.search.hypervolume import hv_approx, hypervolume, shared_bounds  # noqa: E402
import wrnsga  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Row:
    dataset: int
    mode: str
    islands: int
    seed: int
    wall_time_s: float
    evaluations: int
    generations: int
    first_valid_generation: int | None
    valid_plans: int
    messages_per_s: float
    bytes_per_s: float
    messaging_cpu_share: float
    messaging_wall_share: float
    stopped_by: str
    hypervolume: float = 0.0
    hv_exact: bool = True


def run_one(dataset: int, mode: str, islands: int, seed: int, evaluations: int, wall_s: float,
            offspring: int) -> tuple[Row, np.ndarray]:
    mission = ROOT / "missions" / f"dataset-{dataset:02d}.json"
    if mode == "evaluations":
        generations = max(1, evaluations // (islands * offspring) - 1)
        limits = {"max_generations": generations, "time_limit_s": None}
    else:
        limits = {"max_generations": 10**7, "time_limit_s": wall_s}
    began = time.perf_counter()
    result = wrnsga.solve(mission, islands=islands, seed=seed, offspring_size=offspring, stall_generations=10**6,
                          stall_rounds=10**6, **limits)
    wall = time.perf_counter() - began
    front = result.front
    valid = front.objectives[front.valid]
    summary = result.summary
    entries = summary["islands"]
    first = [int(i["first_valid_generation"]) for i in entries if i.get("first_valid_generation") is not None]
    if summary.get("first_valid_generation") is not None and not first:
        first = [int(summary["first_valid_generation"])]
    cpu_share = max((float(i.get("messaging_cpu_share", 0.0)) for i in entries), default=0.0)
    wall_share = max((float(i.get("messaging_share", 0.0)) for i in entries), default=0.0)
    run_wall = max(float(summary["wall_time_s"]), 1e-9)
    row = Row(
        dataset=dataset, mode=mode, islands=islands, seed=seed, wall_time_s=wall,
        evaluations=sum(int(i["evaluations"]) for i in entries),
        generations=max((int(i["generations"]) for i in entries), default=0),
        first_valid_generation=min(first) if first else None,
        valid_plans=len(valid),
        messages_per_s=sum(int(i.get("messages_sent", 0)) for i in entries) / run_wall,
        bytes_per_s=sum(int(i.get("bytes_sent", 0)) for i in entries) / run_wall,
        messaging_cpu_share=cpu_share, messaging_wall_share=wall_share, stopped_by=str(summary["stopped_by"]),
    )
    return row, valid


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--datasets", type=int, nargs="+", default=[8, 12])
    parser.add_argument("--islands", type=int, nargs="+", default=[1, 2, 4])
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--evaluations", type=int, default=60_000, help="total evaluations per run (equal-evaluations mode)")
    parser.add_argument("--wall-s", type=float, default=20.0, help="seconds per run (equal-wall-time mode)")
    parser.add_argument("--modes", nargs="+", default=["evaluations", "wall"], choices=["evaluations", "wall"])
    parser.add_argument("--offspring", type=int, default=300)
    parser.add_argument("--exact-hv-max-points", type=int, default=400)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    if args.quick:
        args.datasets, args.islands, args.evaluations, args.wall_s = [8], [1, 2], 9_000, 5.0
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(levelname)s %(name)s %(message)s")
    rows: list[Row] = []
    for dataset in args.datasets:
        fronts: list[np.ndarray] = []
        mine: list[Row] = []
        for mode in args.modes:
            for islands in args.islands:
                for seed in range(1, args.seeds + 1):
                    row, valid = run_one(dataset, mode, islands, seed, args.evaluations, args.wall_s, args.offspring)
                    mine.append(row)
                    fronts.append(valid)
                    print(f"  dataset {dataset} {mode} islands={islands} seed={seed}: {row.wall_time_s:.1f} s, "
                          f"{row.evaluations} evaluations, {row.valid_plans} valid", file=sys.stderr)
        bounds = shared_bounds(fronts)
        for row, valid in zip(mine, fronts):
            if len(valid) <= args.exact_hv_max_points:
                row.hypervolume = hypervolume(valid, bounds)
            else:
                row.hypervolume, row.hv_exact = hv_approx(valid, bounds, n_samples=1 << 15), False
        rows += mine
    header = (f"{'data':>4} {'mode':>11} {'isl':>3} {'seed':>4} {'HV':>8} {'1st valid':>9} {'gens':>5} {'evals':>7} "
              f"{'wall s':>7} {'msg/s':>7} {'KB/s':>8} {'msg cpu%':>8} {'msg wall%':>9}  stopped by")
    print(header)
    for r in rows:
        hv = f"{'' if r.hv_exact else '~'}{r.hypervolume:.4f}"
        print(f"{r.dataset:>4} {r.mode:>11} {r.islands:>3} {r.seed:>4} {hv:>8} {str(r.first_valid_generation):>9} "
              f"{r.generations:>5} {r.evaluations:>7} {r.wall_time_s:>7.1f} {r.messages_per_s:>7.1f} "
              f"{r.bytes_per_s / 1024:>8.1f} {100 * r.messaging_cpu_share:>8.2f} {100 * r.messaging_wall_share:>9.2f}  {r.stopped_by}")
    if args.json:
        args.json.write_text(json.dumps([asdict(r) for r in rows], indent=2))


if __name__ == "__main__":
    main()
