"""The CP-SAT seed on generated missions past the paper's size (issue 20 item 4): per mission,
the greedy serial schedules' valid plans and fewest violations, the seeding's valid plans,
CP-SAT's statuses and its wall and deterministic seconds (`seed_plans`, run seed 1).

    python bench/cp_seed_large.py MISSION.json ... [--cp-seed-s 2]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, os.environ.get("WRNSGA_REPO", str(Path(__file__).resolve().parents[1])))

import numpy as np  # noqa: E402

from common.feasibility.core import Core  # noqa: E402
from common.feasibility.greedy import greedy_plans  # noqa: E402
from common.feasibility.seed import N_GREEDY, seed_plans  # noqa: E402
from common.files.mission_file import load_mission  # noqa: E402
from common.fitness.evaluator import Fitness  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("missions", type=Path, nargs="+")
    parser.add_argument("--cp-seed-s", type=float, default=2.0)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    print(f"{'mission':>14} {'greedy_ok':>9} {'greedy_min':>10} {'seed_ok':>7} {'plans':>5} {'wall_s':>6} {'det_s':>5} statuses",
          flush=True)
    for path in args.missions:
        fitness = Fitness.of(load_mission(path))
        core = Core.of(fitness, flown=True)
        greedy, _ = greedy_plans(core, N_GREEDY, np.random.default_rng([args.seed, 0x5EED]))
        totals = fitness.evaluate(greedy).total
        began = time.perf_counter()
        result = seed_plans(fitness, args.cp_seed_s, args.seed)
        wall = time.perf_counter() - began
        print(f"{path.stem:>14} {int((totals == 0).sum()):>9} {int(totals.min()):>10} {result.valid:>7} "
              f"{len(result.genomes):>5} {wall:>6.1f} {result.deterministic_s:>5.2f} {','.join(result.statuses)}",
              flush=True)


if __name__ == "__main__":
    main()
