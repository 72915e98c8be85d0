"""Line of sight in the risk objective: evaluations per second of valid plans with the viewshed's
envelope shortcut (common/geometry/horizon.py) against the same kernel made to compute every sample's
azimuth, in one process, interleaved, on the same plans (engine populations of a seeded run).

    python bench/line_of_sight.py [--json PATH] [--datasets 1,3,8,10] [--generations 60] [--repeats 7]

Both ways must give bit-identical objectives (checked); the figure is the ratio.
"""
from __future__ import annotations

import argparse
import dataclasses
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
from common.search.strategies import StrategyMix  # noqa: E402
from island.engine import Engine, EngineSettings  # noqa: E402


def valid_plans(fitness: Fitness, generations: int, seed: int) -> Genomes:
    """Every valid plan of a seeded run's populations, generation after generation."""
    engine = Engine(fitness, StrategyMix(), EngineSettings(max_generations=generations), seed=seed)
    batches = []
    while not engine.finished:
        engine.step()
        population = engine.population()
        batches.append(population.genomes.take(np.flatnonzero(population.violations == 0)))
    return Genomes.concat(batches)


def without_envelope(fitness: Fitness) -> Fitness:
    """The same tables with an envelope that never answers, so every sample takes the azimuth path."""
    never = np.empty_like(fitness.tables.horizon_envelope)
    never[:, 0, :], never[:, 1, :] = -np.inf, np.inf
    return dataclasses.replace(fitness, tables=fitness.tables._replace(horizon_envelope=never))


def seconds(fitness: Fitness, plans: Genomes) -> float:
    began = time.perf_counter()
    fitness.evaluate(plans)
    return time.perf_counter() - began


def measure(path: Path, generations: int, repeats: int, seed: int) -> dict[str, float]:
    fast = Fitness.of(load_mission(path))
    slow = without_envelope(fast)
    plans = valid_plans(fast, generations, seed)
    a, b = fast.evaluate(plans), slow.evaluate(plans)
    assert np.array_equal(a.objectives, b.objectives, equal_nan=True) and np.array_equal(a.total, b.total), path
    t_fast, t_slow = [], []
    for _ in range(repeats):
        t_fast.append(seconds(fast, plans))
        t_slow.append(seconds(slow, plans))
    # The fastest of each: on this shared VM interference only ever slows a run down.
    fast_rate, slow_rate = len(plans) / min(t_fast), len(plans) / min(t_slow)
    return {"plans": len(plans), "azimuth_every_sample_per_s": slow_rate, "envelope_per_s": fast_rate,
            "speedup": fast_rate / slow_rate}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", type=Path, help="write the figures to this file")
    parser.add_argument("--datasets", default="1,3,8,10", help="comma-separated ids")
    parser.add_argument("--generations", type=int, default=60, help="generations of the run that makes the plans")
    parser.add_argument("--repeats", type=int, default=7, help="timed evaluations of each kind (the fastest counts)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    results: dict[str, dict[str, float]] = {}
    print(f"{'dataset':<12}{'valid plans':>12}{'azimuth/s':>12}{'envelope/s':>12}{'speedup':>9}")
    for ident in (int(x) for x in args.datasets.split(",")):
        path = ROOT / "missions" / f"dataset-{ident:02d}.json"
        row = measure(path, args.generations, args.repeats, args.seed)
        results[path.stem] = row
        print(f"{path.stem:<12}{row['plans']:>12,}{row['azimuth_every_sample_per_s']:>12,.0f}"
              f"{row['envelope_per_s']:>12,.0f}{row['speedup']:>8.2f}x", flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"datasets": results}, indent=2))


if __name__ == "__main__":
    main()
