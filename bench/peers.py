"""WRNSGA-II against peer many-objective survivals on the same work (issue 12, part 6).

Every algorithm is OUR engine (`island.engine.Engine`) with the paper's best mix (geometric
NUS, harmonic DUS and DGS) for the weighted initial population and the weighted mutation, our
crossover and repair, our fitness and our epsilon archive; only the survival step (which
`population_size` plans of parents + offspring live on) differs:
  * wrnsga2: constrained NSGA-II survival (rank, then crowding distance), the planner's own;
  * nsga3: pymoo's `ReferenceDirectionSurvival` (Deb & Jain 2014) on 7-D reference directions,
    Riesz energy with as many directions as the population (`--ref-dirs das-dennis`: the
    Das-Dennis lattice with the most points not above it, 28 for 30), one survival object per
    run so its hyperplane normalisation accumulates over the run as in pymoo's NSGA3;
  * agemoea2: pymoo's `AGEMOEA2Survival` (Panichella 2022: fronts, then the survival score of
    the estimated front geometry; with fewer valid non-dominated plans than objectives it
    scores them all 0).
Both pymoo survivals normalise the objectives themselves (NSGA-III by its ideal point and the
intercepts of the extreme points' hyperplane, AGE-MOEA2 by the first front's ideal point and
intercepts), so they get our raw objectives (cost in currency units next to 1-10 UAVs). Our
violation count is pymoo's constraint violation CV: pymoo's `Survival.do` keeps feasible plans
first and fills up with the least-violating ones, the same feasibility-first rule as ours.
SMS-EMOA is left out: its exact hypervolume contributions of 330 plans in 7-D per generation
would cost more than the search.

Mating selection is each algorithm's own, expressed as the (rank, crowding) keys our binary
tournament reads: wrnsga2 the NSGA-II rank and crowding; nsga3 pymoo's NSGA3 default
(`comp_by_cv_then_random`: the fewer violations win, two valid plans are a random pick), i.e.
rank 0 for valid plans and 1 + the dense rank of the violation count otherwise, crowding 0;
agemoea2 pymoo's AGEMOEA2 default (`binary_tournament` on CV, then its front rank, then its
survival score). A full tie goes to the plan drawn first, which is drawn at random.

Equal evaluations: `--evaluations` (a multiple of the offspring size) per run, epsilon-progress
stopping disabled, so generation 0 and `evaluations / offspring - 1` more generations. Per
dataset: the hypervolume of each run's final archive on the bounds shared by every run of that
dataset (exact up to `--exact-hv-max-points` plans, else moocore's estimate, marked `~`), and
time to target (`common.reports.time_to_target`): the first generation and evaluation count at
which the archive reaches 90 / 95 / 99 % of a reference hypervolume, by default that of the best
run's final archive (`--reference-hv best-run`; `union`, docs/MODEL.md's study rule: of the union
of every run's final archive). Both use the time-to-target estimator (16,384 directions). Per
dataset and algorithm: median and IQR over seeds, and two-sided Mann-Whitney U of each peer
against wrnsga2 (a target never reached counts as later than any reached one); Kruskal-Wallis
over all algorithms on hypervolume. Wall time per run includes the fitness; numba compilation
(our fitness's, AGE-MOEA2's geometry) is warmed up outside the timing.

    python bench/peers.py [--datasets 8 12 16] [--seeds 5] [--evaluations 60000]
        [--algorithms wrnsga2 nsga3 agemoea2] [--ref-dirs energy] [--reference-hv best-run]
        [--quick] [--json PATH]

`--quick`: dataset 8, 1 seed, 3,000 evaluations.
"""
from __future__ import annotations

import argparse
import functools
import json
import logging
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common.fitness.evaluator import OBJECTIVES, Fitness  # noqa: E402
from common.files.mission_file import load_mission  # noqa: E402
from common.reports.statistics import kruskal_p as statistics_kruskal_p  # noqa: E402
from common.reports.statistics import mann_whitney_p as statistics_mann_whitney_p  # noqa: E402
from common.reports.time_to_target import TARGETS, TTT_SAMPLES, ArchiveHistory, target_key  # noqa: E402
from common.search.hypervolume import Normalisation, hv_approx, hypervolume, shared_bounds  # noqa: E402
from common.search.bounds import BOUNDS  # noqa: E402
from common.search.nsga2 import survival_order  # noqa: E402
from common.search.strategies import StrategyMix  # noqa: E402
from common.search.survival import Survival, Survivors, nsga2_survival  # noqa: E402
from island.engine import Engine, EngineSettings  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ALGORITHMS = ("wrnsga2", "nsga3", "agemoea2")
BASELINE = "wrnsga2"
RefDirsKind = Literal["energy", "das-dennis"]
ReferenceKind = Literal["best-run", "union"]
NO_STALL = int(BOUNDS["stall_generations"].high)  # the most the engine takes
"""stall_generations that never fires: every run spends its whole budget."""
HV_APPROX_SAMPLES = 1 << 15
SIGNIFICANCE = 0.05


# -- the peer survivals -------------------------------------------------------------------------
@functools.lru_cache(maxsize=8)
def reference_directions(kind: RefDirsKind, n_objectives: int, population_size: int) -> np.ndarray:
    """(k, M) NSGA-III reference directions: Riesz energy with k = population_size (seeded, so
    every run gets the same ones), or the largest Das-Dennis lattice with k <= population_size."""
    from pymoo.util.ref_dirs import get_reference_directions

    if kind == "energy":
        return np.asarray(get_reference_directions("energy", n_objectives, population_size, seed=1))
    partitions = 1
    while _das_dennis_size(n_objectives, partitions + 1) <= population_size:
        partitions += 1
    return np.asarray(get_reference_directions("das-dennis", n_objectives, n_partitions=partitions))


def _das_dennis_size(n_objectives: int, partitions: int) -> int:
    from math import comb

    return comb(n_objectives + partitions - 1, partitions)


def _violation_rank(violations: np.ndarray, offset: int) -> np.ndarray:
    """(n,) tournament rank from violation counts alone: 0 for valid rows, offset + 1 + the
    dense rank of the count for invalid ones (fewer violations rank better)."""
    rank = np.zeros(violations.shape[0], dtype=np.int64)
    invalid = violations > 0
    if invalid.any():
        _, dense = np.unique(violations[invalid], return_inverse=True)
        rank[invalid] = offset + 1 + dense.reshape(-1)
    return rank


class PymooSurvival:
    """A pymoo survival operator as our `Survival`: the pool becomes a pymoo Population (F our
    objectives, CV our violation count), pymoo picks the survivors, and their mating keys are
    read back (see the module docstring). Holds pymoo's state and its own generator, seeded
    from the run's seed, so the engine's stream (initial population, variation) is the same
    for every algorithm."""

    def __init__(self, algorithm: str, survival: object, seed: int) -> None:
        from pymoo.core.problem import Problem

        self.algorithm = algorithm
        self._survival = survival
        self._problem = Problem(n_var=1, n_obj=len(OBJECTIVES), n_ieq_constr=1)  # only has_constraints() is read
        self._rng = np.random.default_rng([int(seed), 1])

    def __repr__(self) -> str:
        return f"PymooSurvival({self.algorithm})"

    def __call__(self, objectives: np.ndarray, violations: np.ndarray, n_survivors: int) -> Survivors:
        from pymoo.core.population import Population

        violations = np.asarray(violations)
        # Invalid plans' objectives mean nothing (risk is NaN); pymoo never reads them, but
        # keep them finite so that no NaN can reach its normalisation.
        points = np.where(violations[:, None] == 0, np.asarray(objectives, dtype=np.float64), 0.0)
        pool = Population.new("F", points, "CV", violations.astype(np.float64)[:, None])
        chosen = np.asarray(
            self._survival.do(self._problem, pool, n_survive=n_survivors, return_indices=True,  # type: ignore[attr-defined]
                              random_state=self._rng),
            dtype=np.int64,
        )
        rank, crowding = self._mating_keys(pool[chosen], violations[chosen])
        order = survival_order(rank, crowding)
        return Survivors(chosen[order], rank[order], crowding[order])

    def _mating_keys(self, survivors: object, violations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.algorithm == "nsga3":
            return _violation_rank(violations, 0), np.zeros(violations.shape[0])
        valid = violations == 0
        front = np.zeros(violations.shape[0], dtype=np.int64)
        score = np.zeros(violations.shape[0])
        if valid.any():
            front[valid] = np.asarray(survivors[valid].get("rank"), dtype=np.int64)  # type: ignore[index]
            # AGE-MOEA's score can be NaN on a degenerate first front (an objective whose
            # maximum is 0): no preference then, as for a tie.
            score[valid] = np.nan_to_num(np.asarray(survivors[valid].get("crowding"), dtype=np.float64),  # type: ignore[index]
                                         nan=0.0, posinf=np.inf)
        offset = int(front[valid].max()) if valid.any() else 0
        return np.where(valid, front, _violation_rank(violations, offset)), score


def make_survival(algorithm: str, seed: int, population_size: int, ref_dirs: RefDirsKind = "energy") -> Survival:
    """A fresh survival rule of `algorithm` for one run."""
    if algorithm == "wrnsga2":
        return nsga2_survival
    if algorithm == "nsga3":
        from pymoo.algorithms.moo.nsga3 import ReferenceDirectionSurvival

        directions = reference_directions(ref_dirs, len(OBJECTIVES), population_size)
        return PymooSurvival(algorithm, ReferenceDirectionSurvival(directions), seed)
    if algorithm == "agemoea2":
        from pymoo.algorithms.moo.age2 import AGEMOEA2Survival

        return PymooSurvival(algorithm, AGEMOEA2Survival(), seed)
    raise ValueError(f"algorithm must be one of {', '.join(ALGORITHMS)}, got {algorithm!r}")


def warm_up_survival(algorithm: str, population_size: int, ref_dirs: RefDirsKind = "energy") -> None:
    """Run `algorithm`'s survival once on a pool of four layered fronts, cut in the third, so
    that all of pymoo's numba code (AGE-MOEA2's geometry of the first front, its distances in
    later ones) compiles before any timed run: a run whose first generations have no valid plan
    would otherwise pay for it later."""
    rng = np.random.default_rng(0)
    layer = np.abs(rng.normal(size=(max(population_size // 3, 1), len(OBJECTIVES))))
    layer /= layer.sum(axis=1, keepdims=True)  # on the simplex: none dominates another
    pool = np.concatenate([layer + k for k in range(4)])  # layer k + 1 dominated by layer k
    make_survival(algorithm, 0, population_size, ref_dirs)(pool, np.zeros(len(pool), dtype=np.int32), population_size)


# -- runs ---------------------------------------------------------------------------------------
def budget_settings(evaluations: int, population_size: int = 30, offspring_size: int = 300) -> EngineSettings:
    """Engine settings that spend exactly `evaluations` (generation 0 and every later one
    evaluate `offspring_size` plans) and never stop early."""
    if evaluations < offspring_size or evaluations % offspring_size:
        raise ValueError(f"evaluations must be a positive multiple of the offspring size {offspring_size}, "
                         f"got {evaluations}")
    return EngineSettings(population_size=population_size, offspring_size=offspring_size,
                          stall_generations=NO_STALL, max_generations=evaluations // offspring_size - 1)


@dataclass
class PeerRun:
    """One run: its figures (JSON) and, not written, its final valid archive (k, 7) and log."""

    dataset: str
    algorithm: str
    seed: int
    generations: int
    evaluations: int
    wall_time_s: float
    evaluations_per_s: float
    archive_size: int
    first_valid_generation: int | None
    hypervolume: float = 0.0
    hv_exact: bool = True
    time_to_target: dict[str, int | None] = field(default_factory=dict)
    front: np.ndarray = field(default_factory=lambda: np.zeros((0, len(OBJECTIVES))), repr=False)
    archive_log: dict[str, object] = field(default_factory=dict, repr=False)

    def figures(self) -> dict[str, object]:
        plain = asdict(self)
        del plain["front"], plain["archive_log"]
        return plain


def run_one(fitness: Fitness, dataset: str, algorithm: str, seed: int, settings: EngineSettings,
            ref_dirs: RefDirsKind = "energy") -> PeerRun:
    """Our engine with `algorithm`'s survival, to the end of its budget."""
    survival = make_survival(algorithm, seed, settings.population_size, ref_dirs)
    engine = Engine(fitness, StrategyMix.paper_best(), settings, seed, survival=survival)
    began = time.perf_counter()
    report = engine.step()
    while not engine.finished:
        report = engine.step()
    wall_time_s = time.perf_counter() - began
    front = engine.front()
    valid = front.objectives[front.violations == 0]
    return PeerRun(
        dataset=dataset, algorithm=algorithm, seed=seed, generations=report.generation,
        evaluations=report.evaluations, wall_time_s=wall_time_s,
        evaluations_per_s=report.evaluations / max(wall_time_s, 1e-9), archive_size=len(valid),
        first_valid_generation=report.first_valid_generation, front=valid, archive_log=engine.archive_log(),
    )


# -- scores -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DatasetScore:
    """The shared bounds of a dataset's runs and the reference hypervolume of time to target."""

    bounds: Normalisation | None
    reference_hv: float | None
    reference_kind: ReferenceKind

    def as_dict(self) -> dict[str, object]:
        return {"bounds": None if self.bounds is None else self.bounds.as_dict(OBJECTIVES),
                "reference_hv": self.reference_hv, "reference_kind": self.reference_kind}


def score_runs(runs: Sequence[PeerRun], exact_hv_max_points: int = 400,
               reference_kind: ReferenceKind = "best-run") -> DatasetScore:
    """Fill in each run's hypervolume and time to target, on bounds shared by all `runs` (one
    dataset's)."""
    bounds = shared_bounds([r.front for r in runs])
    for run in runs:
        if len(run.front) <= exact_hv_max_points:
            run.hypervolume, run.hv_exact = hypervolume(run.front, bounds), True
        else:
            run.hypervolume, run.hv_exact = hv_approx(run.front, bounds, n_samples=HV_APPROX_SAMPLES), False
    reference = _reference_hv(runs, bounds, reference_kind)
    for run in runs:  # a run without a valid plan has an empty log: every target None
        run.time_to_target = ArchiveHistory.of(run.archive_log).time_to_target(bounds, reference)
    return DatasetScore(bounds, reference, reference_kind)


def _reference_hv(runs: Sequence[PeerRun], bounds: Normalisation | None, kind: ReferenceKind) -> float | None:
    """With the time-to-target estimator: the best final archive's hypervolume (best-run), or
    that of the union of every final archive (union)."""
    if bounds is None:
        return None
    if kind == "union":
        return hv_approx(np.concatenate([r.front for r in runs]), bounds, n_samples=TTT_SAMPLES)
    return max(hv_approx(r.front, bounds, n_samples=TTT_SAMPLES) for r in runs)


# -- summaries ----------------------------------------------------------------------------------
def _median_iqr(values: Sequence[float]) -> tuple[float, float]:
    """Median and interquartile range; +inf values (targets never reached) sort last, and
    quartiles are then order statistics, as interpolating towards infinity means nothing."""
    a = np.asarray(values, dtype=np.float64)
    median = float(np.median(a))
    if np.isfinite(a).all():
        q1, q3 = np.quantile(a, [0.25, 0.75])
    else:
        q1, q3 = np.quantile(a, [0.25, 0.75], method="nearest")
    return median, float(q3 - q1) if np.isfinite(q3) else float("inf")


def mann_whitney_p(peer: Sequence[float], baseline: Sequence[float]) -> float | None:
    """Two-sided Mann-Whitney U p-value (`common.reports.statistics`; None with fewer than 2
    runs a side). Infinite values (targets never reached) rank after every finite one."""
    if len(peer) < 2 or len(baseline) < 2:
        return None
    return statistics_mann_whitney_p(*_finite_ranks(peer, baseline))


def kruskal_p(groups: Sequence[Sequence[float]]) -> float | None:
    """Kruskal-Wallis p-value over the groups (`common.reports.statistics`; None with fewer than
    2 runs in a group)."""
    if len(groups) < 2 or any(len(g) < 2 for g in groups):
        return None
    return statistics_kruskal_p(*groups)


def _finite_ranks(a: Sequence[float], b: Sequence[float]) -> tuple[list[float], list[float]]:
    """a and b with +inf replaced by one value above every finite one (ties among them kept)."""
    finite = [v for v in (*a, *b) if np.isfinite(v)]
    above = (max(finite) + 1.0) if finite else 1.0
    return [v if np.isfinite(v) else above for v in a], [v if np.isfinite(v) else above for v in b]


def _ttt(run: PeerRun, target: float, unit: str) -> float:
    value = run.time_to_target.get(target_key(target, unit))
    return float("inf") if value is None else float(value)


def summarise(runs: Sequence[PeerRun], algorithms: Sequence[str]) -> list[dict[str, object]]:
    """One row per dataset x algorithm: medians, IQRs, targets reached, and p-values against
    wrnsga2 (hypervolume and each target's generation) and over all algorithms (hypervolume)."""
    rows: list[dict[str, object]] = []
    for dataset in dict.fromkeys(r.dataset for r in runs):
        mine = {a: [r for r in runs if r.dataset == dataset and r.algorithm == a] for a in algorithms}
        kruskal_hv = kruskal_p([[r.hypervolume for r in rs] for rs in mine.values() if rs])
        base = mine.get(BASELINE, [])
        for algorithm, rs in mine.items():
            if not rs:
                continue
            hv = [r.hypervolume for r in rs]
            row: dict[str, object] = {"dataset": dataset, "algorithm": algorithm, "runs": len(rs)}
            row["hv_median"], row["hv_iqr"] = _median_iqr(hv)
            row["hv_exact"] = all(r.hv_exact for r in rs)
            row["wall_time_s_median"] = statistics.median(r.wall_time_s for r in rs)
            row["evaluations_per_s_median"] = statistics.median(r.evaluations_per_s for r in rs)
            row["archive_size_median"] = statistics.median(r.archive_size for r in rs)
            for target in TARGETS:
                for unit in ("generation", "evaluations"):
                    values = [_ttt(r, target, unit) for r in rs]
                    median, iqr = _median_iqr(values)
                    row[f"{target_key(target, unit)}_median"] = _plain(median)
                    row[f"{target_key(target, unit)}_iqr"] = _plain(iqr)
                row[target_key(target, "reached")] = sum(1 for r in rs if np.isfinite(_ttt(r, target, "generation")))
            if algorithm != BASELINE and base:
                row["hv_p_vs_wrnsga2"] = mann_whitney_p(hv, [r.hypervolume for r in base])
                row["hv_verdict"] = _verdict(row["hv_p_vs_wrnsga2"], float(row["hv_median"]),  # type: ignore[arg-type]
                                             _median_iqr([r.hypervolume for r in base])[0], larger_is_better=True)
                for target in TARGETS:
                    row[f"{target_key(target, 'generation')}_p_vs_wrnsga2"] = mann_whitney_p(
                        [_ttt(r, target, "generation") for r in rs], [_ttt(r, target, "generation") for r in base])
            row["hv_kruskal_p"] = kruskal_hv
            rows.append(row)
    return rows


def _verdict(p: float | None, peer_median: float, base_median: float, larger_is_better: bool) -> str:
    if p is None:
        return "n/a (1 run)"
    if p >= SIGNIFICANCE or peer_median == base_median:
        return "no difference"
    return "better" if (peer_median > base_median) == larger_is_better else "worse"


def _plain(value: float) -> float | None:
    """JSON has no infinity: a target most runs never reached is None."""
    return None if not np.isfinite(value) else value


# -- output -------------------------------------------------------------------------------------
def format_table(rows: Sequence[Mapping[str, object]], offspring_size: int) -> str:
    lines = [
        f"{'data':>4} {'algorithm':>9} {'runs':>4} {'HV median':>9} {'IQR':>7} {'p vs II':>7} {'verdict':>13} "
        + " ".join(f"{f'ttt{round(t * 100)} gen':>13}" for t in TARGETS)
        + f" {'archive':>7} {'wall s':>7} {'evals/s':>8}"
    ]
    for r in rows:
        p = r.get("hv_p_vs_wrnsga2")
        ttt = []
        for t in TARGETS:
            median = r[f"{target_key(t, 'generation')}_median"]
            shown = "-" if median is None else f"{median:.0f}"
            ttt.append(f"{shown} ({r[target_key(t, 'reached')]}/{r['runs']})")
        lines.append(
            f"{r['dataset']:>4} {r['algorithm']:>9} {r['runs']:>4} "
            f"{('' if r['hv_exact'] else '~') + format(float(r['hv_median']), '.4f'):>9} {float(r['hv_iqr']):>7.4f} "
            f"{'-' if p is None else format(float(p), '.3f'):>7} {str(r.get('hv_verdict', 'baseline')):>13} "
            + " ".join(f"{s:>13}" for s in ttt)
            + f" {float(r['archive_size_median']):>7.0f} {float(r['wall_time_s_median']):>7.1f} "
            f"{float(r['evaluations_per_s_median']):>8.0f}"
        )
    lines.append(f"HV: final archive on the dataset's shared bounds (~: estimated), median and IQR over seeds; "
                 f"p: two-sided Mann-Whitney U against wrnsga2; ttt: median generation reaching the target "
                 f"(evaluations = {offspring_size} x (generation + 1); -: most runs never did), runs reaching it")
    return "\n".join(lines)


def run_study(datasets: Sequence[int], seeds: int, algorithms: Sequence[str], settings: EngineSettings,
              ref_dirs: RefDirsKind, reference_kind: ReferenceKind,
              exact_hv_max_points: int) -> tuple[list[PeerRun], dict[str, DatasetScore]]:
    runs: list[PeerRun] = []
    scores: dict[str, DatasetScore] = {}
    for algorithm in algorithms:
        warm_up_survival(algorithm, settings.population_size, ref_dirs)
    for dataset in datasets:
        fitness = Fitness.of(load_mission(ROOT / "missions" / f"dataset-{dataset:02d}.json"))
        run_one(fitness, str(dataset), BASELINE, 0, budget_settings(settings.offspring_size * 2,
                settings.population_size, settings.offspring_size))  # the fitness's numba code, outside the timing
        mine: list[PeerRun] = []
        for seed in range(1, seeds + 1):
            for algorithm in algorithms:
                run = run_one(fitness, str(dataset), algorithm, seed, settings, ref_dirs)
                mine.append(run)
                print(f"  dataset {dataset} {algorithm} seed={seed}: {run.wall_time_s:.1f} s, "
                      f"{run.evaluations} evaluations, {run.archive_size} archived", file=sys.stderr, flush=True)
        scores[str(dataset)] = score_runs(mine, exact_hv_max_points, reference_kind)
        runs += mine
    return runs, scores


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--datasets", type=int, nargs="+", default=[8, 12, 16])
    parser.add_argument("--seeds", type=int, default=5, help="seeds 1..N per algorithm")
    parser.add_argument("--evaluations", type=int, default=60_000, help="evaluations per run")
    parser.add_argument("--algorithms", nargs="+", default=list(ALGORITHMS), choices=ALGORITHMS)
    parser.add_argument("--population", type=int, default=30)
    parser.add_argument("--offspring", type=int, default=300)
    parser.add_argument("--ref-dirs", choices=["energy", "das-dennis"], default="energy")
    parser.add_argument("--reference-hv", choices=["best-run", "union"], default="best-run")
    parser.add_argument("--exact-hv-max-points", type=int, default=400)
    parser.add_argument("--quick", action="store_true", help="dataset 8, 1 seed, 3,000 evaluations")
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    args = parser.parse_args(argv)
    if args.quick:
        args.datasets, args.seeds, args.evaluations = [8], 1, 3_000
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(levelname)s %(name)s %(message)s")
    settings = budget_settings(args.evaluations, args.population, args.offspring)
    algorithms = list(dict.fromkeys([BASELINE, *args.algorithms])) if BASELINE in args.algorithms else args.algorithms
    runs, scores = run_study(args.datasets, args.seeds, algorithms, settings, args.ref_dirs, args.reference_hv,
                             args.exact_hv_max_points)
    rows = summarise(runs, algorithms)
    print(f"Same engine, fitness, mix ({StrategyMix.paper_best()}) and variation; survival differs. "
          f"{args.population} + {args.offspring}, {args.evaluations} evaluations per run, {args.seeds} seed(s); "
          f"time to target against the {args.reference_hv} reference hypervolume")
    print(format_table(rows, args.offspring))
    if args.json is not None:
        payload = {
            "benchmark": "peers",
            "settings": {**settings.as_dict(), "evaluations": args.evaluations, "seeds": args.seeds,
                         "mix": str(StrategyMix.paper_best()), "algorithms": algorithms, "ref_dirs": args.ref_dirs,
                         "reference_hv": args.reference_hv, "exact_hv_max_points": args.exact_hv_max_points,
                         "targets": list(TARGETS), "ttt_samples": TTT_SAMPLES},
            "datasets": {d: s.as_dict() for d, s in scores.items()},
            "summaries": rows,
            "runs": [r.figures() for r in runs],
        }
        args.json.write_text(json.dumps(payload, indent=2, allow_nan=False) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
