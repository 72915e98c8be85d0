"""The fitness kernel's safety net: record what it says of 4,000 seeded plans per mission, then
check a changed kernel says exactly the same, bit for bit.

    python bench/fitness_equality.py record DIR   # with the kernel you trust (writes DIR/NAME.npz)
    python bench/fitness_equality.py check DIR    # after a change: a table, exit 1 on any difference

Missions: every bundled dataset (missions/dataset-NN.json) and tests/data/tiny.json. Plans per
mission, all seeded: uniform random, weighted random (paper Algorithm 1), the bundled valid
plan and repaired mutants of it (near-valid plans, where the amounts' worst-sample searches run).
Recorded: objectives, violation counts and amounts (`Fitness.evaluate`) of all of them, and
the violations of `Fitness.timeline` (counts, amounts, cv, every instance named) of a few
hundred, as canonical JSON. Floats are compared by their bits, so NaN equals NaN and -0.0
differs from 0.0.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from common.files.mission_file import load_mission  # noqa: E402
from common.files.plan_file import load_plan  # noqa: E402
from common.fitness.evaluator import Fitness  # noqa: E402
from common.mission.encoding import Genomes  # noqa: E402
from common.search.operators import mutate_in_place  # noqa: E402
from common.search.strategies import StrategyMix  # noqa: E402
from common.search.uniform import uniform_genomes  # noqa: E402
from common.search.variation import random_population, repair  # noqa: E402
from common.search.weighted import weight_tables  # noqa: E402

N_UNIFORM, N_WEIGHTED, N_MUTANTS = 1600, 1600, 799  # + the valid plan itself: 4,000
N_LOGGED = 300
SEED = 22


def missions() -> list[Path]:
    return [*sorted((ROOT / "missions").glob("dataset-[0-9][0-9].json")), ROOT / "tests" / "data" / "tiny.json"]


def plan_path(mission_path: Path) -> Path | None:
    for candidate in (mission_path.with_name(mission_path.stem + ".plan.json"),
                      mission_path.with_name(mission_path.stem + "_plan.json")):
        if candidate.exists():
            return candidate
    return None


def seeded_plans(fitness: Fitness, mission_path: Path) -> Genomes:
    """The 4,000 plans of one mission, the same on every call."""
    rng = np.random.default_rng(SEED)
    mix = StrategyMix.paper_best()
    parts = [uniform_genomes(fitness.space, N_UNIFORM, rng), random_population(fitness.space, mix, N_WEIGHTED, rng)]
    path = plan_path(mission_path)
    base = load_plan(fitness.mission, path) if path else random_population(fitness.space, mix, 1, rng)
    mutants = Genomes.concat([base] * N_MUTANTS).copy()
    mutate_in_place(weight_tables(fitness.space, mix), mutants, 0.02, rng)
    parts += [base, repair(fitness.space, mix, mutants, rng)]
    return Genomes.concat(parts)


def record_of(mission_path: Path) -> dict[str, np.ndarray]:
    fitness = Fitness.of(load_mission(mission_path))
    plans = seeded_plans(fitness, mission_path)
    scored = fitness.evaluate(plans)
    # Logged plans spread over every kind, the valid plan and the first mutants included.
    logged = np.unique(np.r_[np.linspace(0, len(plans) - 1, N_LOGGED - 20).astype(np.int64),
                             np.arange(N_UNIFORM + N_WEIGHTED, N_UNIFORM + N_WEIGHTED + 20)])
    logs = [json.dumps(fitness.timeline(plans, int(i))["violations"], sort_keys=True) for i in logged]
    return {
        "objectives": scored.objectives, "violations": scored.violations, "amounts": scored.amounts,
        "cv": scored.cv, "logged": logged, "logs": np.array(logs),
    }


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a.view(np.uint64 if a.itemsize == 8 else np.uint32),
                                   b.view(np.uint64 if b.itemsize == 8 else np.uint32)))
    return bool(np.array_equal(a, b))


def differing_plans(a: np.ndarray, b: np.ndarray) -> int:
    if a.shape != b.shape:
        return -1
    if a.dtype.kind == "f":
        a, b = a.view(np.uint64), b.view(np.uint64)
    rows = a != b
    return int(rows.reshape(len(rows), -1).any(axis=1).sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=("record", "check"))
    parser.add_argument("directory", type=Path, help="where the records are (outside the repository)")
    args = parser.parse_args()
    args.directory.mkdir(parents=True, exist_ok=True)
    keys = ("objectives", "violations", "amounts", "cv", "logs")
    if args.mode == "check":
        print(f"{'mission':<14}" + "".join(f"{k:>12}" for k in keys) + f"{'result':>8}  (plans that differ)")
    failed = False
    for path in missions():
        now = record_of(path)
        target = args.directory / f"{path.stem}.npz"
        if args.mode == "record":
            np.savez_compressed(target, **now)
            print(f"{path.stem}: {len(now['cv'])} plans, {len(now['logs'])} logs -> {target}", flush=True)
            continue
        before = np.load(target)
        same = {k: same_bits(before[k], now[k]) for k in keys}
        same["logs"] = same["logs"] and same_bits(before["logged"], now["logged"])
        failed |= not all(same.values())
        cells = "".join(f"{'same' if same[k] else differing_plans(before[k], now[k]):>12}" for k in keys)
        print(f"{path.stem:<14}{cells}{'ok' if all(same.values()) else 'DIFFER':>8}", flush=True)
    if args.mode == "check":
        print("all identical" if not failed else "DIFFERENCES found")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
