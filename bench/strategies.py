"""The constant mix (plain NSGA-II) against the paper's best mix (geometric NUS, harmonic DUS
and DGS) on the paper's datasets (section 4, Tables 2-5).

For each dataset and mix, one engine run per seed with the paper's settings (30 + 300, 10 %
mutation, stop after 10 unchanged generations or --max-generations). Reported per dataset and
mix (mean ± sd over seeds): generations to the first valid plan (runs that found none are
counted apart), generations to converge (the last generation run), and the exact final
hypervolume on objectives normalised by the ideal and nadir of the union of every run's front
on that dataset, reference point 1 (docs/MODEL.md); a run with no valid plan scores 0. The
Kruskal-Wallis p-value between the two mixes is given for generations and hypervolume.

    python bench/strategies.py [--datasets 4 8 12] [--seeds 5] [--max-generations 1000]
                               [--missions-dir missions] [--jobs 2] [--json PATH]
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common.search.hypervolume import hv_approx, hypervolume, shared_bounds  # noqa: E402
from common.search.strategies import StrategyMix  # noqa: E402
from island.engine import Engine, EngineSettings  # noqa: E402

MIXES = {"constant": StrategyMix.constant(), "paper_best": StrategyMix.paper_best()}


@dataclass
class Run:
    dataset: int
    mix: str
    seed: int
    first_valid_generation: int | None
    generations: int
    converged: bool
    evaluations: int
    wall_time_s: float
    front: list[list[float]]
    hypervolume: float = 0.0
    hv_exact: bool = True


def _one_run(job: tuple[Path, int, str, int, int]) -> Run:
    from common.fitness.evaluator import Fitness
    from common.files.mission_file import load_mission

    path, dataset, mix_name, seed, max_generations = job
    fitness = Fitness.of(load_mission(path))
    engine = Engine(fitness, MIXES[mix_name], EngineSettings(max_generations=max_generations), seed)
    began = time.perf_counter()
    report = engine.step()
    while not engine.finished:
        report = engine.step()
    front = engine.front()
    valid = front.objectives[front.violations == 0]
    return Run(
        dataset, mix_name, seed, report.first_valid_generation, report.generation, report.converged,
        report.evaluations, time.perf_counter() - began, valid.tolist(),
    )


def _mean_sd(values: list[float]) -> tuple[float, float]:
    if not values:
        return math.nan, math.nan
    return statistics.fmean(values), statistics.pstdev(values)


def _kruskal(a: list[float], b: list[float]) -> float:
    from scipy.stats import kruskal

    if len(a) < 2 or len(b) < 2 or len(set(a) | set(b)) < 2:
        return math.nan
    return float(kruskal(a, b).pvalue)


def _clean(value: object) -> object:
    """JSON-safe copy: NaN becomes null, tuples lists."""
    if isinstance(value, float):
        return None if math.isnan(value) else value
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--datasets", type=int, nargs="+", default=[4, 8, 12])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--max-generations", type=int, default=1000)
    parser.add_argument("--missions-dir", type=Path, default=Path(__file__).resolve().parents[1] / "missions")
    parser.add_argument("--jobs", type=int, default=1, help="runs in parallel (processes)")
    parser.add_argument("--exact-hv-max-points", type=int, default=500,
                        help="exact HV up to this front size, the hv_approx estimate (2^18 directions) beyond")
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    args = parser.parse_args(argv)

    jobs = []
    for dataset in args.datasets:
        path = args.missions_dir / f"dataset-{dataset:02d}.json"
        if not path.exists():
            print(f"skipping dataset {dataset}: {path} does not exist", file=sys.stderr)
            continue
        for mix_name in MIXES:
            for seed in range(args.seeds):
                jobs.append((path, dataset, mix_name, seed, args.max_generations))
    if not jobs:
        print("no dataset to run", file=sys.stderr)
        return 1
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            runs = list(pool.map(_one_run, jobs))
    else:
        runs = [_one_run(job) for job in jobs]

    rows = []
    for dataset in sorted({r.dataset for r in runs}):
        mine = [r for r in runs if r.dataset == dataset]
        bounds = shared_bounds([np.asarray(r.front).reshape(-1, 7) for r in mine])
        for r in mine:
            points = np.asarray(r.front).reshape(-1, 7)
            if len(points) <= args.exact_hv_max_points:
                r.hypervolume = hypervolume(points, bounds)
            else:
                r.hypervolume = hv_approx(points, bounds, n_samples=2**18)
                r.hv_exact = False
        by_mix = {name: [r for r in mine if r.mix == name] for name in MIXES}
        for name, rs in by_mix.items():
            found = [float(r.first_valid_generation) for r in rs if r.first_valid_generation is not None]
            row = {
                "dataset": dataset,
                "mix": name,
                "strategies": str(MIXES[name]),
                "runs": len(rs),
                "runs_with_valid_plan": len(found),
                "first_valid_generation": _mean_sd(found),
                "generations": _mean_sd([float(r.generations) for r in rs]),
                "converged_runs": sum(r.converged for r in rs),
                "hypervolume": _mean_sd([r.hypervolume for r in rs]),
                "hypervolume_estimated_runs": sum(not r.hv_exact for r in rs),
                "wall_time_s": _mean_sd([r.wall_time_s for r in rs]),
            }
            rows.append(row)
        a, b = by_mix["constant"], by_mix["paper_best"]
        rows[-1]["kruskal_p_generations"] = _kruskal([r.generations for r in a], [r.generations for r in b])
        rows[-1]["kruskal_p_hypervolume"] = _kruskal([r.hypervolume for r in a], [r.hypervolume for r in b])
        rows[-1]["bounds"] = None if bounds is None else bounds.as_dict()

    print(f"{args.seeds} seeds, max {args.max_generations} generations; HV: union bounds per dataset, reference point 1, "
          f"exact up to {args.exact_hv_max_points} plans, estimated beyond")
    header = f"{'ds':>3} {'mix':<11} {'valid runs':>10} {'first valid gen':>16} {'generations':>14} {'conv':>5} {'hypervolume':>16} {'p(gen)':>7} {'p(HV)':>7}"
    print(header)
    for row in rows:
        fv, gen, hv = row["first_valid_generation"], row["generations"], row["hypervolume"]
        p_gen = row.get("kruskal_p_generations")
        p_hv = row.get("kruskal_p_hypervolume")
        print(
            f"{row['dataset']:>3} {row['mix']:<11} {row['runs_with_valid_plan']:>4}/{row['runs']:<5} "
            f"{fv[0]:>8.1f}±{fv[1]:<7.1f} {gen[0]:>7.1f}±{gen[1]:<6.1f} {row['converged_runs']:>5} "
            f"{hv[0]:>8.4f}±{hv[1]:<7.4f} "
            f"{'' if p_gen is None else f'{p_gen:.3f}':>7} {'' if p_hv is None else f'{p_hv:.3f}':>7}"
        )
    if args.json is not None:
        payload = {
            "benchmark": "strategies",
            "seeds": args.seeds,
            "max_generations": args.max_generations,
            "rows": rows,
            "runs": [{k: v for k, v in asdict(r).items() if k != "front"} for r in runs],
        }
        args.json.write_text(json.dumps(_clean(payload), indent=2, allow_nan=False) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
