"""Check of the NSGA-II core (`common.search.nsga2`) against pymoo's NSGA-II on DTLZ2.

Both run with the same population, offspring count (= population) and generations, so the
same number of evaluations, on pymoo's DTLZ2 (k = 10 distance variables). Ours: binary
tournament on (rank, crowding), SBX (eta 15, p 0.9) + polynomial mutation (eta 20, 1/D),
constrained (mu + lambda) survival. Reported per number of objectives: the exact hypervolume
of each final non-dominated set on objectives normalised by the ideal and nadir of the union of
every final front of both algorithms (reference point 1, docs/MODEL.md), mean over seeds; and the
time per generation with fitness evaluation excluded.

    python bench/dtlz.py [--objectives 3 7] [--seeds 5] [--generations 200] [--population 100] [--json PATH]
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common.search.hypervolume import hypervolume, shared_bounds  # noqa: E402
from common.search.nsga2 import (  # noqa: E402
    polynomial_mutation,
    rank_and_crowding,
    sbx_crossover,
    survival_order,
    tournament,
)
from common.search.pareto import non_dominated  # noqa: E402


@dataclass
class RunResult:
    algorithm: str
    n_objectives: int
    seed: int
    generations: int
    evaluations: int
    overhead_ms_per_generation: float
    front: list[list[float]]


def _problem(n_objectives: int):  # type: ignore[no-untyped-def]
    from pymoo.problems import get_problem

    return get_problem("dtlz2", n_var=n_objectives + 9, n_obj=n_objectives)


def run_ours(n_objectives: int, seed: int, population: int, generations: int) -> RunResult:
    """Our NSGA-II loop on DTLZ2; fitness time is measured apart and subtracted."""
    problem = _problem(n_objectives)
    lower, upper = np.asarray(problem.xl, float), np.asarray(problem.xu, float)
    rng = np.random.default_rng(seed)
    x = rng.uniform(lower, upper, size=(population, lower.size))
    f = problem.evaluate(x)
    zero = np.zeros(population, dtype=np.int32)
    rank, crowding = rank_and_crowding(f, zero)
    evaluations = population
    loop_began = time.perf_counter()
    loop_fitness_s = 0.0
    for _ in range(generations):
        a = tournament(rank, crowding, population, rng)
        b = tournament(rank, crowding, population, rng)
        children = polynomial_mutation(sbx_crossover(x[a], x[b], lower, upper, rng), lower, upper, rng)
        t = time.perf_counter()
        fc = problem.evaluate(children)
        loop_fitness_s += time.perf_counter() - t
        evaluations += population
        pool_x, pool_f = np.concatenate([children, x]), np.concatenate([fc, f])
        pool_rank, pool_crowding = rank_and_crowding(pool_f, np.zeros(len(pool_f), np.int32), population)
        keep = survival_order(pool_rank, pool_crowding)[:population]
        x, f, rank, crowding = pool_x[keep], pool_f[keep], pool_rank[keep], pool_crowding[keep]
    loop_s = time.perf_counter() - loop_began
    overhead = (loop_s - loop_fitness_s) / generations * 1e3
    front = f[non_dominated(f)]
    return RunResult("ours", n_objectives, seed, generations, evaluations, overhead, front.tolist())


def run_pymoo(n_objectives: int, seed: int, population: int, generations: int) -> RunResult:
    """pymoo's NSGA-II (defaults: SBX eta 15, PM eta 20, binary tournament, rank and crowding)."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    inner = _problem(n_objectives)
    fitness_s = [0.0]

    class Timed(Problem):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__(n_var=inner.n_var, n_obj=inner.n_obj, xl=inner.xl, xu=inner.xu)

        def _evaluate(self, x, out, *args, **kwargs):  # type: ignore[no-untyped-def]
            t = time.perf_counter()
            out["F"] = inner.evaluate(x)
            fitness_s[0] += time.perf_counter() - t

    problem = Timed()
    algorithm = NSGA2(pop_size=population)
    generation_times: list[float] = []
    fitness_marks: list[float] = []

    def callback(alg) -> None:  # type: ignore[no-untyped-def]
        generation_times.append(time.perf_counter())
        fitness_marks.append(fitness_s[0])

    result = minimize(problem, algorithm, ("n_gen", generations + 1), seed=seed, verbose=False, callback=callback)
    # callback fires after each generation; the first is the initial population.
    loop_s = generation_times[-1] - generation_times[0]
    loop_fitness_s = fitness_marks[-1] - fitness_marks[0]
    overhead = (loop_s - loop_fitness_s) / generations * 1e3
    f = np.asarray(result.pop.get("F"), float)
    front = f[non_dominated(f)]
    return RunResult("pymoo", n_objectives, seed, generations, int(result.algorithm.evaluator.n_eval), overhead, front.tolist())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objectives", type=int, nargs="+", default=[3, 7])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--generations", type=int, default=200)
    parser.add_argument("--population", type=int, default=100)
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    args = parser.parse_args(argv)

    rows = []
    runs: list[RunResult] = []
    for m in args.objectives:
        results = {"ours": [], "pymoo": []}  # type: dict[str, list[RunResult]]
        for seed in range(args.seeds):
            results["ours"].append(run_ours(m, seed, args.population, args.generations))
            results["pymoo"].append(run_pymoo(m, seed, args.population, args.generations))
        bounds = shared_bounds([np.asarray(r.front) for rs in results.values() for r in rs])
        row: dict[str, object] = {"objectives": m}
        for name, rs in results.items():
            hvs = [hypervolume(np.asarray(r.front), bounds) for r in rs]
            row[f"{name}_hv_mean"] = statistics.fmean(hvs)
            row[f"{name}_hv_sd"] = statistics.pstdev(hvs)
            row[f"{name}_ms_per_gen"] = statistics.fmean(r.overhead_ms_per_generation for r in rs)
            row[f"{name}_evaluations"] = rs[0].evaluations
        row["hv_ratio"] = float(row["ours_hv_mean"]) / float(row["pymoo_hv_mean"]) if row["pymoo_hv_mean"] else float("nan")
        row["speedup"] = float(row["pymoo_ms_per_gen"]) / float(row["ours_ms_per_gen"])
        row["bounds"] = None if bounds is None else bounds.as_dict()
        rows.append(row)
        runs.extend(r for rs in results.values() for r in rs)

    print(f"DTLZ2, population {args.population}, {args.generations} generations, {args.seeds} seeds; "
          "HV normalised by the union of all final fronts, reference point 1; time excludes fitness")
    print(f"{'M':>3} {'HV ours':>14} {'HV pymoo':>14} {'ratio':>7} {'ms/gen ours':>12} {'ms/gen pymoo':>13} {'speedup':>8}")
    for r in rows:
        print(
            f"{r['objectives']:>3} {r['ours_hv_mean']:>8.4f}±{r['ours_hv_sd']:.3f} "
            f"{r['pymoo_hv_mean']:>8.4f}±{r['pymoo_hv_sd']:.3f} {r['hv_ratio']:>7.3f} "
            f"{r['ours_ms_per_gen']:>12.3f} {r['pymoo_ms_per_gen']:>13.3f} {r['speedup']:>7.1f}x"
        )
    if args.json is not None:
        payload = {
            "benchmark": "dtlz2",
            "population": args.population,
            "generations": args.generations,
            "seeds": args.seeds,
            "rows": rows,
            "runs": [{k: v for k, v in asdict(r).items() if k != "front"} for r in runs],
        }
        args.json.write_text(json.dumps(payload, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
