"""How invalid plans are ranked, measured: runs that find a valid plan, and the generation of
the first, for `--constraints count`, `cv` and `cv` with `--restart-after N` (issue 20 item 3).

    python bench/ranking.py --dataset 16 --seeds 1-5 --generations 300 [--restart-after 10]

One engine per run in this process (the paper's best mix and defaults otherwise); prints a
small text table (results/feasibility/ranking.txt is one).
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from common.search.strategies import StrategyMix
from common.search.survival import ConstraintRule
from island.engine import Engine, EngineSettings

REPO = Path(__file__).resolve().parents[1]


def _seeds(text: str) -> list[int]:
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def run_once(fitness: Fitness, settings: EngineSettings, seed: int) -> tuple[int | None, int, int, float]:
    """(first valid generation or None, generations run, restarts, wall s) of one run."""
    engine = Engine(fitness, StrategyMix.paper_best(), settings, seed)
    began = time.perf_counter()
    report = engine.step()
    while not engine.finished:
        report = engine.step()
    return report.first_valid_generation, report.generation, report.restarts, time.perf_counter() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=int, default=16)
    parser.add_argument("--seeds", default="1-5")
    parser.add_argument("--generations", type=int, default=300)
    parser.add_argument("--restart-after", type=int, default=10)
    args = parser.parse_args()
    fitness = Fitness.of(load_mission(REPO / "missions" / f"dataset-{args.dataset:02d}.json"))
    variants = [
        ("count", EngineSettings(max_generations=args.generations)),
        ("cv", EngineSettings(max_generations=args.generations, constraints=ConstraintRule.CV)),
        (f"cv + restart {args.restart_after}", EngineSettings(max_generations=args.generations,
                                                             constraints=ConstraintRule.CV,
                                                             restart_after=args.restart_after)),
    ]
    seeds = _seeds(args.seeds)
    print(f"dataset {args.dataset}, seeds {args.seeds}, at most {args.generations} generations, paper's best mix")
    print(f"{'ranking':<16} {'valid runs':>10} {'first valid generation per seed':>34} {'median':>7} {'restarts':>9} {'wall s':>7}")
    for name, settings in variants:
        outcomes = [run_once(fitness, settings, seed) for seed in seeds]
        firsts = [o[0] for o in outcomes]
        found = [f for f in firsts if f is not None]
        median = f"{statistics.median(found):g}" if found else "-"
        per_seed = " ".join("-" if f is None else str(f) for f in firsts)
        restarts = sum(o[2] for o in outcomes)
        wall = sum(o[3] for o in outcomes)
        print(f"{name:<16} {len(found):>5}/{len(seeds):<4} {per_seed:>34} {median:>7} {restarts:>9} {wall:>7.0f}",
              flush=True)


if __name__ == "__main__":
    main()
