"""Fitness throughput on 1 thread and on N in the same run: evaluations per second of uniformly
random plans and of the bundled valid plan on every dataset, the ratio N threads / 1, and the
one-time precomputation cost.

    python bench/fitness.py [--json PATH] [--plans N] [--datasets 1,8,16] [--threads N]

Bars: issue 2, at least 5,000 random-plan evaluations/s on dataset 16 (1 thread), precomputation
< 5 s; issue 22, at least 1.7 times the 1-thread rate with 2 threads.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from common.mission.encoding import Genomes  # noqa: E402
from common.fitness.evaluator import Fitness  # noqa: E402
from common.fitness.parallel import available_cores  # noqa: E402
from common.files.mission_file import load_mission  # noqa: E402
from common.files.plan_file import load_plan  # noqa: E402
from common.search.uniform import uniform_genomes  # noqa: E402


def plans_per_second(fitness: Fitness, genomes: Genomes, threads: int = 1, min_seconds: float = 1.0) -> float:
    """Plans per second of the fastest batch evaluated within about `min_seconds` (at least 3):
    on a shared VM interference only ever slows a batch down."""
    fitness.evaluate(genomes.take(slice(0, 2)))  # compile / warm up
    fastest, began, batches = float("inf"), time.perf_counter(), 0
    while batches < 3 or time.perf_counter() - began < min_seconds:
        start = time.perf_counter()
        fitness.evaluate(genomes, threads)
        fastest = min(fastest, time.perf_counter() - start)
        batches += 1
    return len(genomes) / fastest


def measure(mission_path: Path, n_plans: int, seed: int, threads: int) -> dict[str, float]:
    mission = load_mission(mission_path)
    fitness = Fitness.of(mission)
    rng = np.random.default_rng(seed)
    random_plans = uniform_genomes(fitness.space, n_plans, rng)
    random_valid = float(fitness.evaluate(random_plans).valid.mean())
    row = {
        "precompute_s": fitness.precompute_s,
        "evals_per_s_random": plans_per_second(fitness, random_plans),
        "evals_per_s_random_threads": plans_per_second(fitness, random_plans, threads),
        "random_valid_share": random_valid,
    }
    plan_path = mission_path.with_name(mission_path.name.replace(".json", ".plan.json"))
    if plan_path.exists():
        plan = load_plan(mission, plan_path)
        assert fitness.evaluate(plan).valid.all(), f"{plan_path} is not valid"
        valid_plans = Genomes.concat([plan] * n_plans)
        row["evals_per_s_valid"] = plans_per_second(fitness, valid_plans)
        row["evals_per_s_valid_threads"] = plans_per_second(fitness, valid_plans, threads)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", type=Path, help="write the figures to this file")
    parser.add_argument("--plans", type=int, default=1000, help="plans per evaluated batch")
    parser.add_argument("--datasets", default="", help="comma-separated ids (default: every bundled one)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=available_cores(),
                        help="the N of the N-thread figures (default: the cores this process may use)")
    args = parser.parse_args()
    paths = sorted((ROOT / "missions").glob("dataset-[0-9][0-9].json"))
    if args.datasets:
        wanted = {int(x) for x in args.datasets.split(",")}
        paths = [p for p in paths if int(p.stem.split("-")[1]) in wanted]
    results: dict[str, dict[str, float]] = {}
    n = args.threads
    print(f"evaluations/s on 1 thread and on {n} (x: the ratio), {args.plans} plans a batch")
    print(f"{'dataset':<12}{'precompute s':>14}{'random 1':>10}{f'random {n}':>10}{'x':>6}"
          f"{'valid 1':>10}{f'valid {n}':>10}{'x':>6}{'random valid':>14}")
    for path in paths:
        row = measure(path, args.plans, args.seed, n)
        results[path.stem] = row
        valid, valid_n = row.get("evals_per_s_valid", float("nan")), row.get("evals_per_s_valid_threads", float("nan"))
        print(f"{path.stem:<12}{row['precompute_s']:>14.2f}{row['evals_per_s_random']:>10,.0f}"
              f"{row['evals_per_s_random_threads']:>10,.0f}{row['evals_per_s_random_threads'] / row['evals_per_s_random']:>6.2f}"
              f"{valid:>10,.0f}{valid_n:>10,.0f}{valid_n / valid:>6.2f}{row['random_valid_share']:>14.4f}", flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"threads": n, "datasets": results}, indent=2))


if __name__ == "__main__":
    main()
