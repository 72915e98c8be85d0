"""Generation overhead of `island.engine.Engine` (everything but fitness), target <= 5 ms for
30 + 300 on a 16-task x 10-UAV x 3-GCS mission.

With a mission file (default missions/dataset-16.json) the real fitness is used and its time
subtracted. With --synthetic (or when the file is missing) a synthetic 16 x 10 x 3 search
space and a cheap vectorised stand-in fitness are used instead, so the engine's own cost can
be measured before the datasets exist. Reported per generation (median over generations after
a warm-up): total step, fitness, variation (`common.search.variation.vary`: crossover, mutation,
repair) and the engine's own work (tournament, dedup, survival, archive).

    python bench/engine_overhead.py [--mission PATH | --synthetic] [--generations 200] [--json PATH]
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import island.engine as engine_module  # noqa: E402
from common.mission.encoding import Genomes  # noqa: E402
from common.search.space import SearchSpace  # noqa: E402
from common.search.strategies import StrategyMix  # noqa: E402
from island.engine import Engine, EngineSettings  # noqa: E402


@dataclass(frozen=True)
class _Evaluation:
    objectives: np.ndarray
    violations: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.violations.sum(axis=1, dtype=np.int32)

    @property
    def cv(self) -> np.ndarray:
        return self.total.astype(np.float64)


class SyntheticFitness:
    """Stand-in fitness over a synthetic space: seven cheap objectives of the genes and one
    constraint family (a UAV with more than 3 tasks)."""

    def __init__(self, space: SearchSpace) -> None:
        self.space = space

    def evaluate(self, genomes: Genomes, threads: int = 1) -> _Evaluation:
        s = self.space
        assign = genomes.assign
        used = assign.any(axis=1)  # (N, U)
        per_uav = assign.sum(axis=1)  # (N, U)
        gcs_d = s.gcs_distance[np.arange(s.n_uavs)[None, :], genomes.gcs]  # (N, U)
        objectives = np.stack(
            [
                (assign * s.task_distance[None]).sum(axis=(1, 2)),
                per_uav.max(axis=1),
                (genomes.path_profile * assign).sum(axis=(1, 2)),
                used.sum(axis=1),
                (gcs_d * used).sum(axis=1),
                (genomes.return_profile * used).sum(axis=1),
                np.abs(genomes.order - np.arange(s.n_tasks)[None]).sum(axis=1),
            ],
            axis=1,
        ).astype(np.float64)
        violations = np.zeros((len(genomes), 13), np.int32)
        violations[:, 0] = (per_uav > 3).sum(axis=1)
        return _Evaluation(objectives, violations)


def synthetic_space(seed: int = 0) -> SearchSpace:
    """16 tasks (5 multi-UAV), 10 UAVs, 3 GCSs, 4 sensor types, 5 precedences."""
    rng = np.random.default_rng(seed)
    n_t, n_u, n_g, n_s = 16, 10, 3, 4
    carries = rng.random((n_u, n_s)) < 0.6
    carries[:, 0] = True
    accepts = rng.random((n_t, n_s)) < 0.5
    accepts[:, 0] |= ~accepts.any(axis=1)
    sensor_ok = accepts[:, None, :] & carries[None, :, :]
    multi = np.zeros(n_t, bool)
    multi[:5] = True

    def frozen(a: np.ndarray) -> np.ndarray:
        a = np.ascontiguousarray(a)
        a.setflags(write=False)
        return a

    return SearchSpace(
        n_tasks=n_t, n_uavs=n_u, n_gcs=n_g, n_sensor_types=n_s,
        multi_uav=frozen(multi), sensor_ok=frozen(sensor_ok), capable=frozen(sensor_ok.any(axis=2)),
        task_distance=frozen(rng.uniform(0.2, 3.0, (n_t, n_u))),
        gcs_distance=frozen(rng.uniform(0.1, 2.0, (n_u, n_g))),
        gcs_accepts=frozen(np.ones((n_u, n_g), bool)),
        precedences=frozen(np.array([[0, 5], [1, 6], [2, 7], [8, 9], [10, 11]], np.int64)),
    )


class _Timed:
    """Wraps a fitness and adds up its time."""

    def __init__(self, inner: object) -> None:
        self.inner = inner
        self.space = inner.space  # type: ignore[attr-defined]
        self.seconds = 0.0

    def evaluate(self, genomes: Genomes, threads: int = 1) -> object:
        began = time.perf_counter()
        result = self.inner.evaluate(genomes, threads)  # type: ignore[attr-defined]
        self.seconds += time.perf_counter() - began
        return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mission", type=Path, default=Path(__file__).resolve().parents[1] / "missions" / "dataset-16.json")
    parser.add_argument("--synthetic", action="store_true")
    parser.add_argument("--generations", type=int, default=200)
    parser.add_argument("--warmup", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)

    if args.synthetic or not args.mission.exists():
        source = "synthetic 16x10x3"
        fitness = _Timed(SyntheticFitness(synthetic_space()))
    else:
        from common.fitness.evaluator import Fitness
        from common.files.mission_file import load_mission

        source = str(args.mission)
        fitness = _Timed(Fitness.of(load_mission(args.mission)))

    vary_s = [0.0]
    real_vary = engine_module.vary

    def timed_vary(*a: object, **k: object) -> Genomes:
        began = time.perf_counter()
        out = real_vary(*a, **k)  # type: ignore[arg-type]
        vary_s[0] += time.perf_counter() - began
        return out

    engine_module.vary = timed_vary  # type: ignore[assignment]
    settings = EngineSettings(max_generations=args.generations + args.warmup, stall_generations=10**6)
    engine = Engine(fitness, StrategyMix.paper_best(), settings, args.seed)  # type: ignore[arg-type]
    engine.step()
    totals, fits, varies = [], [], []
    for g in range(args.generations + args.warmup):
        f0, v0 = fitness.seconds, vary_s[0]
        began = time.perf_counter()
        engine.step()
        total = time.perf_counter() - began
        if g >= args.warmup:
            totals.append(total * 1e3)
            fits.append((fitness.seconds - f0) * 1e3)
            varies.append((vary_s[0] - v0) * 1e3)
    engine_module.vary = real_vary
    overhead = [t - f for t, f in zip(totals, fits)]
    own = [o - v for o, v in zip(overhead, varies)]
    figures = {
        "source": source,
        "population_size": settings.population_size,
        "offspring_size": settings.offspring_size,
        "generations": args.generations,
        "median_ms": {
            "step": statistics.median(totals),
            "fitness": statistics.median(fits),
            "overhead_excluding_fitness": statistics.median(overhead),
            "variation": statistics.median(varies),
            "engine_own": statistics.median(own),
        },
        "final_front_size": len(engine.front()),
    }
    print(f"engine overhead on {source}, {settings.population_size}+{settings.offspring_size}, "
          f"{args.generations} generations (median ms per generation)")
    for name, value in figures["median_ms"].items():  # type: ignore[union-attr]
        print(f"  {name:<28} {value:8.3f}")
    print(f"  final front size             {figures['final_front_size']:8d}")
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
