"""The CP-SAT seed against the paper's random start (issue 20 item 4): per dataset and seed, one
engine run with seeding off and one with `--cp-seed-s` (default 2 deterministic s), the paper's
best mix and settings otherwise. Reported per run: whether generation 0 holds a valid plan, the
first valid generation, the valid plans of the final front, the seeding's wall and deterministic
seconds (what CP-SAT was given is deterministic; its wall time follows the machine's load), and
how many seed plans it made and were valid.

    python bench/cp_seed.py [--datasets 16] [--seeds 1 2 3] [--max-generations 50]
                            [--cp-seed-s 2] [--out results/feasibility/cp_seed.txt]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common.feasibility.check import check_feasibility
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from common.search.strategies import StrategyMix
from island.engine import Engine, EngineSettings

REPO = Path(__file__).resolve().parents[1]


def run(fitness: Fitness, seed: int, max_generations: int, cp_seed_s: float) -> dict[str, object]:
    engine = Engine(fitness, StrategyMix.paper_best(), EngineSettings(max_generations=max_generations, cp_seed_s=cp_seed_s), seed)
    began = time.perf_counter()
    report = engine.step()
    valid_at_0 = report.valid_plans > 0
    while not engine.finished:
        report = engine.step()
    front = engine.front()
    seeding = engine.seeding
    return {
        "valid_at_0": valid_at_0,
        "first_valid": report.first_valid_generation,
        "generations": report.generation,
        "front_valid": int((front.violations == 0).sum()),
        "wall_s": time.perf_counter() - began,
        "seed_wall_s": seeding.wall_s if seeding else 0.0,
        "seed_det_s": seeding.deterministic_s if seeding else 0.0,
        "seed_plans": len(seeding.genomes) if seeding else 0,
        "seed_valid": seeding.valid if seeding else 0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasets", type=int, nargs="+", default=[16])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 11)))
    parser.add_argument("--max-generations", type=int, default=50)
    parser.add_argument("--cp-seed-s", type=float, default=2.0)
    parser.add_argument("--out", type=Path, default=None, help="Append the table to this text file.")
    args = parser.parse_args()
    header = (f"{'dataset':>7} {'seed':>4} {'cp_seed_s':>9} {'valid@0':>7} {'first':>5} {'gens':>4} {'valid':>5} "
              f"{'run_s':>6} {'seed_s':>6} {'det_s':>5} {'seeds':>5} {'ok':>3}")
    lines = [header]
    print(header, flush=True)
    for dataset in args.datasets:
        fitness = Fitness.of(load_mission(REPO / "missions" / f"dataset-{dataset:02d}.json"))
        check = check_feasibility(fitness, args.cp_seed_s)
        note = f"# dataset {dataset}: feasibility {check.status.value} in {check.wall_s:.2f} s wall, {check.deterministic_s:.2f} deterministic s"
        print(note, flush=True)
        lines.append(note)
        for seed in args.seeds:
            for budget in (0.0, args.cp_seed_s):
                r = run(fitness, seed, args.max_generations, budget)
                first = "-" if r["first_valid"] is None else str(r["first_valid"])
                line = (f"{dataset:>7} {seed:>4} {budget:>9g} {'yes' if r['valid_at_0'] else 'no':>7} {first:>5} "
                        f"{r['generations']:>4} {r['front_valid']:>5} {r['wall_s']:>6.1f} {r['seed_wall_s']:>6.1f} "
                        f"{r['seed_det_s']:>5.2f} {r['seed_plans']:>5} {r['seed_valid']:>3}")
                print(line, flush=True)
                lines.append(line)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with args.out.open("a") as handle:
            handle.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
