"""Fitness throughput on one core: evaluations per second of uniformly random plans and of the
bundled valid plan on every dataset, and the one-time precomputation cost.

    python bench/fitness.py [--json PATH] [--plans N] [--datasets 1,8,16]

Bar (issue 2): at least 5,000 random-plan evaluations/s on dataset 16, precomputation < 5 s.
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
from common.files.mission_file import load_mission  # noqa: E402
from common.files.plan_file import load_plan  # noqa: E402
from common.search.uniform import uniform_genomes  # noqa: E402


def plans_per_second(fitness: Fitness, genomes: Genomes, min_seconds: float = 1.0) -> float:
    """Plans per second of the fastest batch evaluated within about `min_seconds` (at least 3):
    on a shared VM interference only ever slows a batch down."""
    fitness.evaluate(genomes.take(slice(0, 2)))  # compile / warm up
    fastest, began, batches = float("inf"), time.perf_counter(), 0
    while batches < 3 or time.perf_counter() - began < min_seconds:
        start = time.perf_counter()
        fitness.evaluate(genomes)
        fastest = min(fastest, time.perf_counter() - start)
        batches += 1
    return len(genomes) / fastest


def measure(mission_path: Path, n_plans: int, seed: int) -> dict[str, float]:
    mission = load_mission(mission_path)
    fitness = Fitness.of(mission)
    rng = np.random.default_rng(seed)
    random_plans = uniform_genomes(fitness.space, n_plans, rng)
    random_valid = float(fitness.evaluate(random_plans).valid.mean())
    row = {
        "precompute_s": fitness.precompute_s,
        "evals_per_s_random": plans_per_second(fitness, random_plans),
        "random_valid_share": random_valid,
    }
    plan_path = mission_path.with_name(mission_path.name.replace(".json", ".plan.json"))
    if plan_path.exists():
        plan = load_plan(mission, plan_path)
        assert fitness.evaluate(plan).valid.all(), f"{plan_path} is not valid"
        row["evals_per_s_valid"] = plans_per_second(fitness, Genomes.concat([plan] * n_plans))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", type=Path, help="write the figures to this file")
    parser.add_argument("--plans", type=int, default=1000, help="plans per evaluated batch")
    parser.add_argument("--datasets", default="", help="comma-separated ids (default: every bundled one)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    paths = sorted((ROOT / "missions").glob("dataset-[0-9][0-9].json"))
    if args.datasets:
        wanted = {int(x) for x in args.datasets.split(",")}
        paths = [p for p in paths if int(p.stem.split("-")[1]) in wanted]
    results: dict[str, dict[str, float]] = {}
    print(f"{'dataset':<12}{'precompute s':>14}{'random evals/s':>16}{'valid evals/s':>15}{'random valid':>14}")
    for path in paths:
        row = measure(path, args.plans, args.seed)
        results[path.stem] = row
        valid = row.get("evals_per_s_valid", float("nan"))
        print(f"{path.stem:<12}{row['precompute_s']:>14.2f}{row['evals_per_s_random']:>16,.0f}"
              f"{valid:>15,.0f}{row['random_valid_share']:>14.4f}", flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"datasets": results}, indent=2))


if __name__ == "__main__":
    main()
