"""The files a run writes to its output directory (`wrnsga solve --out DIR`), atomically:

* `front.json`  every plan of the front as `wrnsga-plan/1` with its objectives (named as in
  `common.fitness.evaluator.OBJECTIVES`; null for an invalid plan, whose figures mean nothing) and its
  violations (total and by family; an invalid plan's also amounts, cv and every instance named);
* `front.csv`   one row per plan: its index in front.json and the seven objectives;
* `summary.json` mission, settings, seed, generations, evaluations, wall time, convergence,
  valid plans, hypervolume (with its normalisation bounds and reference point), first valid
  generation, plus whatever `extra` the caller adds (the island coordinator adds `islands` and
  `dropped_messages`);
* `history.json` the run's per-generation record (`wrnsga-history/1`, see `history_document`):
  front size per island and generation, and an APPROXIMATE hypervolume every few generations.

Each file is written to a temporary file in the same directory and moved into place with
`os.replace`, so a reader never sees half a file.
"""
from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from common.atomic import write_text_atomic
from common.mission.encoding import PlanBatch
from common.search.hypervolume import Normalisation, hv_approx, hypervolume, shared_bounds
from common.files.plan_file import plan_to_dict

if TYPE_CHECKING:
    from common.fitness.evaluator import Fitness

__all__ = [
    "FRONT_FORMAT",
    "SUMMARY_FORMAT",
    "OutputPaths",
    "write_text_atomic",
    "write_json_atomic",
    "objectives_dict",
    "front_document",
    "front_csv",
    "EXACT_HV_MAX_POINTS",
    "hypervolume_summary",
    "summary_document",
    "write_run_files",
    "write_run",
    "HISTORY_FORMAT",
    "HISTORY_FILE",
    "HISTORY_HV_SAMPLES",
    "HISTORY_HV_REFERENCE",
    "RunningHypervolume",
    "history_document",
    "write_history",
]

FRONT_FORMAT = "wrnsga-front/1"
SUMMARY_FORMAT = "wrnsga-summary/1"
HISTORY_FORMAT = "wrnsga-history/1"
HISTORY_FILE = "history.json"


@dataclass(frozen=True, slots=True)
class OutputPaths:
    front_json: Path
    front_csv: Path
    summary_json: Path


def write_json_atomic(path: Path, data: object) -> None:
    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _objective_names() -> tuple[str, ...]:
    from common.fitness.evaluator import OBJECTIVES

    return OBJECTIVES


def objectives_dict(values: np.ndarray, valid: bool) -> dict[str, float | int | None]:
    """One plan's objectives (7,) named by `OBJECTIVES` (`uavs` as an integer); all None when
    the plan is invalid."""
    names = _objective_names()
    if not valid:
        return {name: None for name in names}
    return {name: (int(round(v)) if name == "uavs" else float(v)) for name, v in zip(names, values)}


def front_document(fitness: "Fitness", front: PlanBatch) -> dict[str, object]:
    """front.json as plain data. The plans are re-evaluated here for their violations by family;
    an invalid plan's also carry their amounts, cv and every instance (docs/FORMATS.md)."""
    from common.fitness.evaluator import FAMILIES

    mission = fitness.mission
    by_family = fitness.evaluate(front.genomes).violations if len(front) else np.zeros((0, len(FAMILIES)), np.int32)
    plans = []
    for i in range(len(front)):
        total = int(front.violations[i])
        violations: dict[str, object] = {"total": total, "by_family": {f: int(v) for f, v in zip(FAMILIES, by_family[i])}}
        if total:
            # An invalid plan says what it breaks and by how much (a valid front's file is as before).
            flown = fitness.timeline(front.genomes, i)["violations"]
            assert isinstance(flown, dict)
            violations.update(amounts=flown["amounts"], cv=flown["cv"], instances=flown["instances"])
        plans.append(
            {
                "index": i,
                "valid": total == 0,
                "objectives": objectives_dict(front.objectives[i], total == 0),
                "violations": violations,
                "plan": plan_to_dict(mission, front.genomes, i),
            }
        )
    any_valid = bool(len(front)) and bool((front.violations == 0).any())
    return {
        "format": FRONT_FORMAT,
        "mission": mission.name,
        "valid": any_valid,
        "objectives": list(_objective_names()),
        "plans": plans,
    }


def front_csv(front: PlanBatch) -> str:
    """front.csv: header `plan,<the seven objectives>`, one row per plan; an invalid plan's
    objective cells are empty."""
    names = _objective_names()
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["plan", *names])
    for i in range(len(front)):
        if front.violations[i] == 0:
            cells = [str(int(round(v))) if n == "uavs" else repr(float(v)) for n, v in zip(names, front.objectives[i])]
        else:
            cells = [""] * len(names)
        writer.writerow([i, *cells])
    return buffer.getvalue()


EXACT_HV_MAX_POINTS = 500
"""Exact 7-objective hypervolume grows steeply with the front (about 5 s for 500 points, 28 s
for 800, 75 s for 1000 on one core): larger fronts get the quasi-Monte-Carlo estimate unless
the caller asks for exact (`exact_max_points=None`). The entry always says which it is."""

APPROX_HV_SAMPLES = 2**18


def hypervolume_summary(
    front: PlanBatch, bounds: Normalisation | None = None, exact_max_points: int | None = EXACT_HV_MAX_POINTS
) -> dict[str, object]:
    """The `hypervolume` entry of summary.json: the normalised hypervolume of the valid plans
    of `front`, with the bounds used (the front's own ideal and nadir unless `bounds` is given,
    e.g. shared by runs being compared) and the reference point. No valid plan: 0. Exact
    (`moocore.hypervolume`) up to `exact_max_points` plans (None: always), else the
    deterministic estimate `hv_approx` with 2^18 directions, marked `"exact": false`."""
    names = _objective_names()
    valid = front.objectives[front.violations == 0]
    own = bounds is None
    if own:
        bounds = shared_bounds([valid])
    exact = exact_max_points is None or len(valid) <= exact_max_points
    if exact:
        value = hypervolume(valid, bounds)
        method = "moocore.hypervolume (exact)"
    else:
        value = hv_approx(valid, bounds, n_samples=APPROX_HV_SAMPLES)
        method = f"moocore.hv_approx Rphi-FWE+ with {APPROX_HV_SAMPLES} directions (estimate; front of {len(valid)} plans)"
    entry: dict[str, object] = {
        "value": value,
        "exact": exact,
        "method": method,
        "bounds_from": "this run's front" if own else "given",
        "normalisation": (
            "(f - ideal) / (nadir - ideal); an objective with ideal == nadir maps to 0; "
            "a plan at the reference point in any objective adds no volume"
        ),
    }
    if bounds is None:
        entry.update({"ideal": None, "nadir": None, "reference_point": None, "note": "no valid plan: hypervolume 0"})
    else:
        entry.update(bounds.as_dict(names))
    return entry


def summary_document(
    front: PlanBatch,
    summary: Mapping[str, object],
    extra: Mapping[str, object] | None = None,
    bounds: Normalisation | None = None,
) -> dict[str, object]:
    """summary.json of a run: `summary` holds the run's figures (mission, settings, seed,
    generations, evaluations, wall_time_s, converged, valid_plans, first_valid_generation, ...);
    `hypervolume` is added from `front` (see `hypervolume_summary`) unless the summary already has
    one, then `front_size`; `extra` entries are merged last (e.g. `islands`, `dropped_messages`)."""
    document: dict[str, object] = {"format": SUMMARY_FORMAT, **summary}
    if "hypervolume" not in document:
        document["hypervolume"] = hypervolume_summary(front, bounds)
    document["front_size"] = len(front)
    if extra:
        document.update(extra)
    return document


def write_run_files(out_dir: Path, fitness: "Fitness", front: PlanBatch, summary: Mapping[str, object]) -> OutputPaths:
    """Write front.json, front.csv and summary.json (the finished `summary_document`) into
    `out_dir` (created if missing)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = OutputPaths(out / "front.json", out / "front.csv", out / "summary.json")
    write_json_atomic(paths.front_json, front_document(fitness, front))
    write_text_atomic(paths.front_csv, front_csv(front))
    write_json_atomic(paths.summary_json, summary)
    return paths


def write_run(
    out_dir: Path,
    fitness: "Fitness",
    front: PlanBatch,
    summary: Mapping[str, object],
    extra: Mapping[str, object] | None = None,
    bounds: Normalisation | None = None,
) -> OutputPaths:
    """Write front.json, front.csv and summary.json into `out_dir`; see `summary_document`."""
    return write_run_files(out_dir, fitness, front, summary_document(front, summary, extra, bounds))


HISTORY_HV_SAMPLES = 2048
"""Directions of the history's hypervolume estimate: a few ms for a front of a few hundred
plans in 7 objectives, enough for a curve, not for a result."""

HISTORY_HV_REFERENCE = 1.1
"""The history's reference point (after normalisation): beyond the nadir, so that a plan worst
in one objective still adds volume (at 1, a small front whose plans are each worst in
something, e.g. the number of UAVs, scores 0 all run long)."""


class RunningHypervolume:
    """APPROXIMATE hypervolume (`hv_approx`) of one series of fronts (one island, or the global
    front) on the series' *running* bounds: the ideal and nadir of the valid plans of every
    front measured so far in that series; reference point `HISTORY_HV_REFERENCE` in every
    normalised objective, the volume divided by that box's (reference^M), so values lie in
    [0, 1]. Display only: the bounds widen as the run goes, so values of different series, or
    of other runs, do not compare."""

    __slots__ = ("n_samples", "reference", "_ideal", "_nadir")

    def __init__(self, n_samples: int = HISTORY_HV_SAMPLES, reference: float = HISTORY_HV_REFERENCE) -> None:
        self.n_samples = n_samples
        self.reference = reference
        self._ideal: np.ndarray | None = None
        self._nadir: np.ndarray | None = None

    def measure(self, valid_objectives: np.ndarray) -> float:
        """(N, M) objectives of the front's valid plans -> the estimate in [0, 1]; N == 0 -> 0.0."""
        points = np.asarray(valid_objectives, dtype=np.float64)
        if points.ndim != 2 or points.shape[0] == 0:
            return 0.0
        low, high = points.min(axis=0), points.max(axis=0)
        self._ideal = low if self._ideal is None else np.minimum(self._ideal, low)
        self._nadir = high if self._nadir is None else np.maximum(self._nadir, high)
        bounds = Normalisation(self._ideal, self._nadir, self.reference)
        return hv_approx(points, bounds, n_samples=self.n_samples)  # already a fraction of the box


def history_document(rows: Sequence[Mapping[str, object]], hypervolume_every: int, every_unit: str = "generations",
                     n_samples: int = HISTORY_HV_SAMPLES,
                     archive_log: Mapping[str, object] | None = None) -> dict[str, object]:
    """history.json as plain data: `generations` holds `rows` ({"generation", "island",
    "front_size", ... , "hypervolume": float or None}) in the order recorded; `hypervolume`
    says which hypervolume the rows carry (None in a row: not measured at that row);
    `archive_log` (when given) every plan that entered the archive, with the generation (or
    round) it entered and left, so that the archive's hypervolume over time can be computed
    later on any bounds (docs/MODEL.md, "Time to target")."""
    document: dict[str, object] = {
        "format": HISTORY_FORMAT,
        "hypervolume": {
            "exact": False,
            "method": f"moocore.hv_approx Rphi-FWE+ with {n_samples} directions (estimate, display only)",
            "bounds": ("running bounds of each series (island or global): ideal and nadir of the valid plans "
                       "of every front measured so far in it"),
            "reference_point": HISTORY_HV_REFERENCE,
            "scale": f"volume / {HISTORY_HV_REFERENCE}^M (the fraction of the reference box, in [0, 1])",
            "every": hypervolume_every,
            "every_unit": every_unit,
            "note": "not comparable with summary.json's hypervolume, nor between series or runs",
        },
        "generations": [dict(row) for row in rows],
    }
    if archive_log is not None:
        document["archive_log"] = {**archive_log, "unit": every_unit}
    return document


def write_history(out_dir: Path, document: Mapping[str, object]) -> Path:
    """Write `document` (see `history_document`) as `out_dir`/history.json, atomically."""
    path = Path(out_dir) / HISTORY_FILE
    write_json_atomic(path, document)
    return path
