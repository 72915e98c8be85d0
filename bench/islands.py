"""Does the island model earn its keep? (issue 13, "Scaling, measured".) On datasets 8, 12 and 16,
5 seeds each, every run gets the same wall time (`--wall-s`, 20 s) from the moment `wrnsga.solve`
is called, mission precomputation and island start-up included:

    1          one island, the plain engine in this process
    2 fixed    2 island processes + coordinator over loopback Zenoh, fixed mixes (the default order)
    2 adaptive the same with `mixes="adaptive"`
    4 fixed / 4 adaptive            4 island processes on this 2-core machine
    8 threads fixed / adaptive      8 in-process islands (threads: one core's worth under the GIL)

Every run keeps its archive log (each plan that entered the epsilon archive, with the step, the
evaluation count and the seconds at which it entered and left), so one run answers three
questions; per dataset, on bounds shared by every run's final front (hypervolume: the
deterministic quasi-Monte-Carlo estimate of time to target, one sample set for every figure):

  * equal wall time: the hypervolume of the final archive;
  * equal evaluations: the hypervolume of the archive once the run had spent as many
    evaluations as the 1-island run of the same seed spent in all of its time;
  * time to target: seconds to 90 / 95 / 99 % of the dataset's best final hypervolume, and the
    seconds the run needs to reach the FINAL hypervolume of the 1-island run of the same seed,
    as a share of the seconds that run itself needed to get there (the goal: at most 0.55 for
    2 islands).

Runs are stored as they finish (`--runs-dir`, gzip JSON, one file per dataset, config and seed)
and a stopped benchmark resumes where it was; `--analyse-only` re-tables stored runs.

    python bench/islands.py [--datasets 8 12 16] [--seeds 5] [--wall-s 20]
        [--configs 1 "2 fixed" ...] [--runs-dir DIR] [--analyse-only] [--quick] [--json PATH]

`--quick`: dataset 8, 1 seed, configs 1 and 2 fixed, 6 s, runs in a temporary directory.
Loopback only.
"""
from __future__ import annotations

import argparse
import gzip
import json
import logging
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common.atomic import write_bytes_atomic  # noqa: E402
from common.reports.statistics import mann_whitney_p  # noqa: E402
from common.reports.time_to_target import TARGETS, TTT_SAMPLES, ArchiveHistory  # noqa: E402
from common.search.hypervolume import hv_approx, shared_bounds  # noqa: E402
import wrnsga  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ("1", "2 fixed", "2 adaptive", "4 fixed", "4 adaptive", "8 threads fixed", "8 threads adaptive")
BASELINE = "1"
GOAL_SHARE = 0.55
UNLIMITED = 1_000_000  # the largest generation count the wire format takes


@dataclass(frozen=True)
class Config:
    label: str
    islands: int
    in_process: bool
    mixes: str

    @classmethod
    def parse(cls, label: str) -> "Config":
        """"1", "2 fixed", "8 threads adaptive"."""
        words = label.split()
        islands = int(words[0])
        mixes = words[-1] if islands > 1 else "fixed"
        return cls(label, islands, "threads" in words, mixes)

    @property
    def slug(self) -> str:
        return self.label.replace(" ", "-")


def run_path(runs_dir: Path, dataset: int, config: Config, seed: int) -> Path:
    return runs_dir / f"dataset-{dataset:02d}" / f"{config.slug}-seed-{seed}.json.gz"


def run_one(dataset: int, config: Config, seed: int, wall_s: float) -> dict[str, object]:
    """One run of `config` for `wall_s` seconds, stopping rules off, as a plain record."""
    mission = ROOT / "missions" / f"dataset-{dataset:02d}.json"
    called = time.perf_counter()
    result = wrnsga.solve(mission, islands=config.islands, in_process=config.in_process, mixes=config.mixes,
                          seed=seed, time_limit_s=wall_s, max_generations=UNLIMITED, stall_generations=UNLIMITED,
                          stall_rounds=UNLIMITED)
    wall = time.perf_counter() - called
    summary = result.summary
    islands = summary.get("islands", [])
    log = dict(result.history["archive_log"])
    log.pop("unit", None)
    return {
        "dataset": dataset, "config": config.label, "seed": seed, "wall_limit_s": wall_s,
        "wall_time_s": round(wall, 3),
        # The archive log's clock starts once the mission is precomputed (the engine, or the
        # coordinator, is made then); the offset puts its seconds on the clock of the call.
        "clock_offset_s": float(summary.get("precompute_s", 0.0)),
        "evaluations": int(summary.get("evaluations") or sum(int(i["evaluations"]) for i in islands)),
        "generations": max([int(i["generations"]) for i in islands] or [int(summary.get("generations", 0))]),
        "switches": len((summary.get("adaptive") or {}).get("switches", [])),
        "stopped_by": str(summary.get("stopped_by")),
        "archive_log": log,
    }


def store(path: Path, record: dict[str, object]) -> None:
    write_bytes_atomic(path, gzip.compress(json.dumps(record, separators=(",", ":")).encode("utf-8")))


def load(path: Path) -> dict[str, object]:
    with gzip.open(path, "rt") as f:
        return json.load(f)


@dataclass
class Figures:
    """One run's figures on its dataset's shared bounds (seconds on the clock of the call;
    evaluations: those spent by the last archive change within the wall time)."""
    dataset: int
    config: str
    seed: int
    evaluations: int | None  # None: no valid plan, so no logged step, within the wall time
    hv_at_wall: float
    hv_at_baseline_evaluations: float
    ttt_90_s: float | None  # None: never within the wall time
    ttt_95_s: float | None
    ttt_99_s: float | None
    reach_baseline_s: float | None
    reach_share: float | None
    switches: int
    valid: bool  # a valid plan within the wall time


def _clock(history: ArchiveHistory, record: dict[str, object]) -> np.ndarray:
    """The seconds of each logged step on the clock of the call (none: a run that never found
    a valid plan logs no step)."""
    if not len(history.steps):
        return np.zeros(0)
    if history.seconds is None:
        raise SystemExit(f"dataset {record['dataset']} {record['config']} seed {record['seed']}: the archive log "
                         "has no seconds (a run stored before logs were timed); delete it and run again")
    return history.seconds + float(record["clock_offset_s"])  # type: ignore[arg-type]


def analyse(records: list[dict[str, object]]) -> list[Figures]:
    """The figures of every run of one dataset (see the module docstring). A run is cut at its
    wall time: the island model's coordinator still merges the islands' last fronts after the
    time limit fires, and nothing logged after it counts."""
    histories = [ArchiveHistory.of(r["archive_log"]) for r in records]  # type: ignore[arg-type]
    clocks = [_clock(h, r) for h, r in zip(histories, records)]
    cuts = [int(np.searchsorted(c, float(r["wall_limit_s"]), side="right")) - 1  # type: ignore[arg-type]
            for c, r in zip(clocks, records)]
    finals_at = [h.archive_at(int(h.steps[k])) if k >= 0 else h.objectives[:0] for h, k in zip(histories, cuts)]
    bounds = shared_bounds(finals_at)
    if bounds is None:
        return []
    finals = [hv_approx(f, bounds, n_samples=TTT_SAMPLES) for f in finals_at]
    reference = max(finals)

    def seconds_to(k: int, goals: list[float]) -> list[float | None]:
        hits = histories[k].first_reaching(goals, bounds)
        return [float(clocks[k][h]) if h is not None and h <= cuts[k] else None for h in hits]

    baseline = {int(r["seed"]): k for k, r in enumerate(records) if r["config"] == BASELINE}  # type: ignore[call-overload]
    # A baseline without a valid plan sets no bar; the others' own time to their final value.
    bars = {seed: k for seed, k in baseline.items() if finals[k] > 0}
    own_time = {seed: seconds_to(k, [finals[k]])[0] for seed, k in bars.items()}
    rows = []
    for k, (record, history) in enumerate(zip(records, histories)):
        seed = int(record["seed"])  # type: ignore[call-overload]
        base = baseline.get(seed)
        bar = bars.get(seed)
        hits = seconds_to(k, [t * reference for t in TARGETS] + ([finals[bar]] if bar is not None else []))
        ttt = hits[:len(TARGETS)]
        reach = hits[len(TARGETS)] if bar is not None else None
        own = own_time.get(seed)
        spent = int(history.evaluations[cuts[k]]) if cuts[k] >= 0 else None
        budget = int(histories[base].evaluations[cuts[base]]) if base is not None and cuts[base] >= 0 else spent
        rows.append(Figures(
            dataset=int(record["dataset"]), config=str(record["config"]), seed=seed,  # type: ignore[call-overload]
            evaluations=spent, hv_at_wall=finals[k],
            hv_at_baseline_evaluations=(hv_approx(history.archive_within(budget), bounds, n_samples=TTT_SAMPLES)
                                        if budget is not None else 0.0),
            ttt_90_s=ttt[0], ttt_95_s=ttt[1], ttt_99_s=ttt[2],
            reach_baseline_s=reach, reach_share=reach / own if reach is not None and own else None,
            switches=int(record["switches"]),  # type: ignore[call-overload]
            valid=cuts[k] >= 0,
        ))
    return rows


def _median(values: list[float | None]) -> float | None:
    present = [v for v in values if v is not None]
    return float(np.median(present)) if present else None


def _median_never_as_infinite(values: list[float | None]) -> float | None:
    """The median over every run, a run that never got there counting as infinitely late (so
    a configuration that got there in 2 of 5 runs has no finite median): None when infinite."""
    median = float(np.median([np.inf if v is None else v for v in values])) if values else np.inf
    return None if not np.isfinite(median) else median


def _show(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def table(figures: list[Figures], configs: list[str]) -> tuple[str, list[dict[str, object]]]:
    """Medians over seeds per dataset and config, with the Mann-Whitney p of the hypervolume at
    equal wall time against one island."""
    header = (f"{'data':>4} {'config':<19} {'runs':>4} {'evals':>8} {'HV wall':>7} {'p':>6} {'HV evals':>8} "
              f"{'t90 s':>6} {'t95 s':>6} {'t99 s':>6} {'reach s':>7} {'share':>6} {'reached':>7} {'valid':>5} {'switch':>6}")
    lines, summary = [header], []
    for dataset in sorted({f.dataset for f in figures}):
        base = [f.hv_at_wall for f in figures if f.dataset == dataset and f.config == BASELINE]
        for config in configs:
            mine = [f for f in figures if f.dataset == dataset and f.config == config]
            if not mine:
                continue
            hv = [f.hv_at_wall for f in mine]
            p = None
            if config != BASELINE and len(base) >= 2 and len(hv) >= 2:
                p = mann_whitney_p(hv, base)
            row = {
                "dataset": dataset, "config": config, "runs": len(mine),
                "evaluations": _median([f.evaluations for f in mine]),
                "hv_at_wall": _median(hv), "p_against_one_island": p,
                "hv_at_baseline_evaluations": _median([f.hv_at_baseline_evaluations for f in mine]),
                "ttt_90_s": _median([f.ttt_90_s for f in mine]), "ttt_95_s": _median([f.ttt_95_s for f in mine]),
                "ttt_99_s": _median([f.ttt_99_s for f in mine]),
                "reach_baseline_s": _median_never_as_infinite([f.reach_baseline_s for f in mine]),
                "reach_share": _median_never_as_infinite([f.reach_share for f in mine]),
                "reached": sum(f.reach_baseline_s is not None for f in mine),
                "with_valid_plan": sum(f.valid for f in mine),
                "switches": _median([f.switches for f in mine]),
            }
            summary.append(row)
            lines.append(
                f"{dataset:>4} {config:<19} {len(mine):>4} {_show(row['evaluations'], 0):>8} {_show(row['hv_at_wall']):>7} "
                f"{_show(p, 3):>6} {_show(row['hv_at_baseline_evaluations']):>8} {_show(row['ttt_90_s'], 1):>6} "
                f"{_show(row['ttt_95_s'], 1):>6} {_show(row['ttt_99_s'], 1):>6} {_show(row['reach_baseline_s'], 1):>7} "
                f"{_show(row['reach_share'], 2):>6} {row['reached']:>3}/{len(mine):<3} {row['with_valid_plan']:>3}/{len(mine):<1} "
                f"{row['switches']:>6.0f}")
    lines.append(f"evals: evaluations by the last archive change within the wall time; p: Mann-Whitney U of HV wall "
                 f"against 1 island; HV evals: at the 1-island run's evaluations; t90-t99: seconds to 90-99 % of the "
                 f"dataset's best final HV; reach s / share: seconds to the 1-island run's final HV (same seed), and "
                 f"as a share of that run's own seconds, medians with a run that never reached it counted as "
                 f"infinitely late (-: the median never did; a 1-island run without a valid plan sets no bar); "
                 f"valid: runs with a valid plan within the wall time; goal for 2 islands <= {GOAL_SHARE}")
    return "\n".join(lines), summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--datasets", type=int, nargs="+", default=[8, 12, 16])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--wall-s", type=float, default=20.0, help="seconds of wall time per run")
    parser.add_argument("--configs", nargs="+", default=list(CONFIGS))
    parser.add_argument("--runs-dir", type=Path, default=ROOT / "results" / "islands" / "runs")
    parser.add_argument("--analyse-only", action="store_true", help="table the stored runs, run nothing")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    if args.quick:
        args.datasets, args.seeds, args.wall_s, args.configs = [8], 1, 6.0, ["1", "2 fixed"]
        args.runs_dir = Path(tempfile.mkdtemp(prefix="wrnsga-islands-"))
    configs = [Config.parse(label) for label in args.configs]
    if BASELINE not in args.configs:
        parser.error(f"--configs must include {BASELINE!r}: every comparison is against one island")
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(levelname)s %(name)s %(message)s")
    figures: list[Figures] = []
    for dataset in args.datasets:
        records = []
        for seed in range(1, args.seeds + 1):
            for config in configs:
                path = run_path(args.runs_dir, dataset, config, seed)
                if not path.exists() and not args.analyse_only:
                    record = run_one(dataset, config, seed, args.wall_s)
                    store(path, record)
                    print(f"  dataset {dataset} {config.label} seed {seed}: {record['wall_time_s']:.1f} s, "
                          f"{record['evaluations']} evaluations", file=sys.stderr)
                if path.exists():
                    records.append(load(path))
        figures += analyse(records)
    text, summary = table(figures, args.configs)
    print(text)
    if args.json:
        args.json.write_text(json.dumps({"wall_s": args.wall_s, "summary": summary,
                                         "runs": [asdict(f) for f in figures]}, indent=2))


if __name__ == "__main__":
    main()
