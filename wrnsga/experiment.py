"""The paper's study (section 4, Tables 2-5): NUS, DUS and DGS each with the four strategies
(the other two constant), then the best combination (geometric NUS, harmonic DUS and DGS)
against plain NSGA-II (all constant); R runs per dataset and configuration.

Every run is kept as `DIR/runs/dataset-<id>/<nus>-<dus>-<dgs>/run-RR.json.gz` (gzip JSON: its
figures, its per-generation front size and its valid front's objectives to 7 significant
digits); an invocation skips the runs already there, so an interrupted study resumes. Runs execute in worker processes (spawn).
Afterwards, per dataset, the hypervolume of every run is computed on objectives normalised
with bounds shared by all of that dataset's runs (docs/MODEL.md), and `DIR/tables.md`
(`wrnsga.study_tables`), `DIR/runs.csv`, `DIR/runs.json` and `DIR/study.png`/`.svg`
(`wrnsga.study_plots`) are written. The configurations are in `wrnsga.study`.
"""
from __future__ import annotations

import csv
import gzip
import io
import json
import logging
import multiprocessing
import os
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from common.fitness.evaluator import OBJECTIVES
from common.search.hypervolume import Normalisation, hv_approx, hypervolume, shared_bounds
from common.atomic import write_bytes_atomic, write_text_atomic
from common.reports.outputs import write_json_atomic
from common.reports.time_to_target import TARGETS, TTT_SAMPLES, ArchiveHistory, target_key
from common.search.plan_archive import ArchiveKind
from common.search.strategies import StrategyMix
from island.engine import EngineSettings
from wrnsga.study import unique_mixes
from wrnsga.study_tables import tables_markdown

__all__ = [
    "EXPERIMENT_FORMAT",
    "ExperimentSettings",
    "RunTask",
    "dataset_path",
    "run_one",
    "run_experiment",
    "ExperimentMismatch",
]

logger = logging.getLogger(__name__)

EXPERIMENT_FORMAT = "wrnsga-experiment/1"
RUN_FORMAT = "wrnsga-experiment-run/1"
EXACT_HV_MAX_POINTS = 150  # beyond this, 7-D exact hypervolume takes seconds to minutes
HV_SAMPLES = 1 << 16
FRONT_DIGITS = 7  # significant digits kept of each objective in the run files
REPO = Path(__file__).resolve().parents[1]


class ExperimentMismatch(ValueError):
    """The output directory holds runs made with other settings."""


def dataset_path(spec: str) -> tuple[str, Path]:
    """A dataset id (`4` -> missions/dataset-04.json) or a mission file path -> (id, path)."""
    if spec.strip().isdigit():
        number = int(spec)
        return str(number), REPO / "missions" / f"dataset-{number:02d}.json"
    path = Path(spec)
    return path.stem, path


@dataclass(frozen=True, slots=True)
class ExperimentSettings:
    """datasets: ids or mission paths; runs per configuration; the engine's settings; the
    hypervolume reference point (normalised units); worker processes."""

    datasets: tuple[str, ...]
    runs: int = 10
    engine: EngineSettings = field(default_factory=EngineSettings)
    reference: float = 1.1
    workers: int = 0
    epsilon: Mapping[str, float] = field(default_factory=dict)
    """Resolutions of the epsilon archive set by name; the others are each mission's defaults."""

    def signature(self) -> dict[str, object]:
        """What must match for runs in one directory to be comparable."""
        signature: dict[str, object] = {"engine": self.engine.as_dict()}
        if self.epsilon:
            signature["epsilon"] = dict(sorted(self.epsilon.items()))
        return signature


@dataclass(frozen=True, slots=True)
class RunTask:
    """One run: dataset id and mission file, mix, run index, seed, engine settings."""

    dataset: str
    mission_path: str
    mix: str
    run: int
    seed: int
    engine: Mapping[str, object]
    epsilon: Mapping[str, float] = field(default_factory=dict)


def _run_file(out_dir: Path, dataset: str, mix: str, run: int) -> Path:
    return out_dir / "runs" / f"dataset-{dataset}" / mix.replace(",", "-") / f"run-{run:02d}.json.gz"


def _write_run(path: Path, record: Mapping[str, object]) -> None:
    """gzip-compressed compact JSON, written to a temporary file and moved into place."""
    write_bytes_atomic(path, gzip.compress(json.dumps(record, separators=(",", ":"), allow_nan=False).encode("utf-8"), mtime=0))


def _read_run(path: Path) -> dict[str, object]:
    data: dict[str, object] = json.loads(gzip.decompress(path.read_bytes()).decode("utf-8"))
    return data


def portable_mission_file(mission_file: str, out_dir: Path) -> str:
    """`mission_file` as runs.json keeps it: relative to the repository when the file lies in
    it (`missions/dataset-04.json`), else relative to the study directory when it lies there,
    else as given, so that a study directory means the same on every machine."""
    path = Path(mission_file)
    if not path.is_absolute():
        path = (Path.cwd() / path)
    resolved = path.resolve()
    for base in (REPO, Path(out_dir).resolve()):
        if resolved.is_relative_to(base):
            return resolved.relative_to(base).as_posix()
    return mission_file


def expand_dataset_specs(specs: str) -> tuple[str, ...]:
    """`1-3,7,path.json` -> ("1", "2", "3", "7", "path.json")."""
    names: list[str] = []
    for part in (p.strip() for p in specs.split(",")):
        low, dash, high = part.partition("-")
        if dash and low.isdigit() and high.isdigit():
            names += [str(i) for i in range(int(low), int(high) + 1)]
        elif part:
            names.append(part)
    return tuple(names)


_FITNESS_CACHE: dict[str, object] = {}


def run_one(task: RunTask) -> dict[str, object]:
    """Run one engine to its stopping rule; returns the run's record (front objectives (N, 7)
    as lists, the valid non-dominated plans only). Executed in worker processes."""
    from common.fitness.evaluator import Fitness
    from common.files.mission_file import load_mission
    from island.engine import Engine

    fitness = _FITNESS_CACHE.get(task.mission_path)
    if fitness is None:
        fitness = Fitness.of(load_mission(Path(task.mission_path)))
        _FITNESS_CACHE[task.mission_path] = fitness
    assert isinstance(fitness, Fitness)
    began = time.perf_counter()
    settings = EngineSettings(**task.engine)  # type: ignore[arg-type]
    if task.epsilon and settings.archive is ArchiveKind.EPSILON:
        from common.fitness.scales import archive_spec_with

        spec = archive_spec_with(fitness, ArchiveKind.EPSILON, task.epsilon)
        settings = EngineSettings(**{**settings.as_dict(), "epsilon": spec.epsilon})  # type: ignore[arg-type]
    engine = Engine(fitness, StrategyMix.parse(task.mix), settings, task.seed)
    front_sizes: list[int] = []
    report = engine.step()
    front_sizes.append(report.front_size if report.first_valid_generation is not None else 0)
    while not engine.finished:
        report = engine.step()
        front_sizes.append(report.front_size if report.first_valid_generation is not None else 0)
    wall_time_s = time.perf_counter() - began
    front = engine.front()
    valid = front.objectives[front.violations == 0]
    spec = engine.archive_spec
    log = engine.archive_log() if spec.kind is ArchiveKind.EPSILON else None  # full archives: too large to keep
    return {
        "format": RUN_FORMAT,
        "dataset": task.dataset,
        "mission_file": task.mission_path,
        "mix": task.mix,
        "run": task.run,
        "seed": task.seed,
        "engine": dict(task.engine),
        "generations": report.generation,
        "converged": report.converged,
        "first_valid_generation": report.first_valid_generation,
        "valid": bool(len(valid)),
        "front_size": int(len(valid)),
        "fewest_violations": int(front.violations.min()) if len(front) else None,
        "evaluations": report.evaluations,
        "wall_time_s": wall_time_s,
        "front_sizes": front_sizes,
        "front": [[float(f"{v:.{FRONT_DIGITS}g}") for v in row] for row in valid],
        "archive": spec.as_summary(OBJECTIVES),
        "archive_log": None if log is None else _compact_log(log),
    }


def _compact_log(log: Mapping[str, object]) -> dict[str, object]:
    """The archive log of a run as the run file keeps it (objectives to FRONT_DIGITS digits)."""
    return {
        "objectives": [[float(f"{v:.{FRONT_DIGITS}g}") for v in row] for row in log["objectives"]],  # type: ignore[attr-defined]
        "entered": log["entered"],
        "left": log["left"],
        "evaluations": log["evaluations"],
    }


def _run_tasks(settings: ExperimentSettings) -> list[RunTask]:
    tasks = []
    for spec in settings.datasets:
        dataset, path = dataset_path(spec)
        number = int(dataset) if dataset.isdigit() else 0
        for mix in unique_mixes():
            for run in range(settings.runs):
                tasks.append(RunTask(dataset, str(path), str(mix), run, 1000 * number + run, settings.engine.as_dict(),
                                     dict(settings.epsilon)))
    return tasks


def _hv_of(args: tuple[list[list[float]], Normalisation | None]) -> tuple[float, str]:
    front, bounds = args
    points = np.asarray(front, dtype=np.float64).reshape(-1, len(OBJECTIVES))
    if len(points) <= EXACT_HV_MAX_POINTS:
        return hypervolume(points, bounds), "exact"
    return hv_approx(points, bounds, n_samples=HV_SAMPLES), f"approx{HV_SAMPLES}"


def _check_directory(out_dir: Path, settings: ExperimentSettings) -> None:
    marker = out_dir / "experiment.json"
    signature = settings.signature()
    if marker.exists():
        recorded = json.loads(marker.read_text(encoding="utf-8"))
        # Engine settings added since the directory was made ran at their defaults there, except
        # the archive: directories from before the epsilon archive ran the paper's full one, and
        # those from before its cap never widened it.
        if isinstance(recorded.get("signature"), dict) and isinstance(recorded["signature"].get("engine"), dict):
            engine = dict(recorded["signature"]["engine"])
            engine.pop("stall_tolerance", None)  # an option of the past, always 0 in studies
            if "archive" not in engine:
                engine.update({"archive": ArchiveKind.FULL.value, "epsilon": None})
            engine.setdefault("archive_max_plans", 0)
            recorded["signature"]["engine"] = {**EngineSettings().as_dict(), **engine}
        if recorded.get("signature") != signature:
            raise ExperimentMismatch(
                f"{out_dir} holds runs made with {recorded.get('signature')}, not {signature}: use another --out"
            )
    else:
        write_json_atomic(marker, {"format": EXPERIMENT_FORMAT, "signature": signature})


def run_experiment(
    out_dir: Path,
    settings: ExperimentSettings,
    on_progress: Callable[[int, int, int], None] | None = None,
) -> dict[str, object]:
    """Run every missing run (skipping those kept in `out_dir`), then write tables.md,
    runs.csv, runs.json and study.png/.svg. `on_progress(done, total, skipped)` is called
    after each run.
    Returns runs.json's content."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    _check_directory(out_dir, settings)
    tasks = _run_tasks(settings)
    pending = [t for t in tasks if not _run_file(out_dir, t.dataset, t.mix, t.run).exists()]
    skipped = len(tasks) - len(pending)
    logger.info("experiment start runs=%d skipped=%d pending=%d", len(tasks), skipped, len(pending))
    done = skipped
    if on_progress is not None:
        on_progress(done, len(tasks), skipped)
    began = time.perf_counter()
    workers = settings.workers or os.cpu_count() or 1
    if pending:
        context = multiprocessing.get_context("spawn")
        with context.Pool(min(workers, len(pending))) as pool:
            for record in pool.imap_unordered(run_one, pending):
                _write_run(_run_file(out_dir, str(record["dataset"]), str(record["mix"]), int(record["run"])), record)  # type: ignore[call-overload]
                done += 1
                if on_progress is not None:
                    on_progress(done, len(tasks), skipped)
    records = [_read_run(_run_file(out_dir, t.dataset, t.mix, t.run)) for t in tasks]
    for record in records:  # runs of earlier versions kept the absolute path of their machine
        record["mission_file"] = portable_mission_file(str(record["mission_file"]), out_dir)
    result = _aggregate(records, settings, workers)
    result["wall_time_s"] = time.perf_counter() - began
    result["skipped_runs"] = skipped
    write_json_atomic(out_dir / "runs.json", result)
    write_text_atomic(out_dir / "runs.csv", _runs_csv(result["runs"]))  # type: ignore[arg-type]
    write_text_atomic(out_dir / "tables.md", tables_markdown(result))
    from wrnsga.study_plots import write_study_figure  # matplotlib only once there is a result

    write_study_figure(result, out_dir)
    return result


def _aggregate(records: list[dict[str, object]], settings: ExperimentSettings, workers: int) -> dict[str, object]:
    by_dataset: dict[str, list[dict[str, object]]] = {}
    for record in records:
        by_dataset.setdefault(str(record["dataset"]), []).append(record)
    bounds: dict[str, Normalisation | None] = {
        dataset: shared_bounds([np.asarray(r["front"], dtype=np.float64).reshape(-1, len(OBJECTIVES)) for r in runs],
                               reference=settings.reference)
        for dataset, runs in by_dataset.items()
    }
    jobs = [(r["front"], bounds[str(r["dataset"])]) for r in records]
    if sum(len(j[0]) > EXACT_HV_MAX_POINTS // 2 for j in jobs) > 4 and workers > 1:  # type: ignore[arg-type]
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            values = pool.map(_hv_of, jobs)  # type: ignore[arg-type]
    else:
        values = [_hv_of(j) for j in jobs]  # type: ignore[arg-type]
    references = {dataset: _reference_hv(runs, bounds[dataset]) for dataset, runs in by_dataset.items()}
    median_runs = {dataset: _median_run_hv(runs, bounds[dataset]) for dataset, runs in by_dataset.items()}
    rows = []
    for record, (value, method) in zip(records, values):
        row = {k: v for k, v in record.items() if k not in ("front", "front_sizes", "format", "engine", "archive_log")}
        row["hypervolume"] = value
        row["hypervolume_method"] = method
        dataset = str(record["dataset"])
        row.update(_time_to_target(record, bounds[dataset], {"ttt": references[dataset],
                                                              "ttt_median": median_runs[dataset]}))
        rows.append(row)
    return {
        "format": EXPERIMENT_FORMAT,
        "settings": {
            "datasets": list(settings.datasets),
            "runs": settings.runs,
            "engine": settings.engine.as_dict(),
            "hypervolume": {
                "normalisation": "per dataset, ideal and nadir of the union of every run's valid front",
                "reference_point": settings.reference,
                "exact_up_to_points": EXACT_HV_MAX_POINTS,
                "approximation": f"moocore.hv_approx, {HV_SAMPLES} samples",
            },
        },
        "machine": {"platform": platform.platform(), "processor": platform.processor(),
                    "cpus": os.cpu_count(), "workers": workers, "python": platform.python_version()},
        "bounds": {d: (b.as_dict(OBJECTIVES) if b is not None else None) for d, b in bounds.items()},
        "time_to_target": {
            "targets": list(TARGETS),
            "reference_hypervolume": references,
            "median_run_hypervolume": median_runs,
            "method": (f"moocore.hv_approx with {TTT_SAMPLES} directions on the dataset's shared bounds; the "
                       "reference (ttt_*) is the union of every run's final front, the reachable reference "
                       "(ttt_median_*) the median of the runs' final hypervolumes; the generation is found by "
                       "bisection over the generations in which the archive changed "
                       "(common/reports/time_to_target.py)"),
        },
        "runs": rows,
    }


def _reference_hv(runs: Sequence[Mapping[str, object]], bounds: Normalisation | None) -> float | None:
    """The hypervolume of the union of every run's final front of a dataset (time to target)."""
    if bounds is None or not any(r.get("archive_log") for r in runs):
        return None
    union = np.concatenate([np.asarray(r["front"], dtype=np.float64).reshape(-1, len(OBJECTIVES)) for r in runs])
    return hv_approx(union, bounds, n_samples=TTT_SAMPLES)


def _median_run_hv(runs: Sequence[Mapping[str, object]], bounds: Normalisation | None) -> float | None:
    """The median of the final hypervolumes of a dataset's runs (no valid plan: 0), the
    reachable reference of time to target: about half the runs end at or above it, so its
    targets tell fast runs from slow ones where the union's are out of every run's reach."""
    if bounds is None or not any(r.get("archive_log") for r in runs):
        return None
    finals = [hv_approx(np.asarray(r["front"], dtype=np.float64).reshape(-1, len(OBJECTIVES)), bounds,
                        n_samples=TTT_SAMPLES) for r in runs]
    return float(np.median(finals))


def _time_to_target(record: Mapping[str, object], bounds: Normalisation | None,
                    references: Mapping[str, float | None]) -> dict[str, object]:
    """{name}_90_generation, {name}_90_evaluations, ... of one run for each named reference
    hypervolume (None: never reached, or no log)."""
    log = record.get("archive_log")
    history = ArchiveHistory.of(log) if isinstance(log, Mapping) else None
    figures: dict[str, object] = {}
    for name, reference in references.items():
        if history is None:
            figures.update({target_key(t, unit, name): None for t in TARGETS for unit in ("generation", "evaluations")})
        else:
            figures.update(history.time_to_target(bounds, reference, name=name))
    return figures


CSV_COLUMNS = ("dataset", "mix", "run", "seed", "hypervolume", "hypervolume_method", "generations", "converged",
               "first_valid_generation", "valid", "front_size", "fewest_violations", "evaluations", "wall_time_s",
               *(target_key(t, unit, name) for name in ("ttt", "ttt_median") for unit in ("generation", "evaluations")
                 for t in TARGETS),
               "mission_file")


def _runs_csv(rows: Sequence[Mapping[str, object]]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_COLUMNS, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in CSV_COLUMNS})
    return buffer.getvalue()
