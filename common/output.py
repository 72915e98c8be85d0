"""The files a run writes to its output directory (`wrnsga solve --out DIR`), atomically:

* `front.json`  every plan of the front as `wrnsga-plan/1` with its objectives (named as in
  `common.fitness.OBJECTIVES`; null for an invalid plan, whose figures mean nothing) and its
  violations (total and by family);
* `front.csv`   one row per plan: its index in front.json and the seven objectives;
* `summary.json` mission, settings, seed, generations, evaluations, wall time, convergence,
  valid plans, hypervolume (with its normalisation bounds and reference point), first valid
  generation, plus whatever `extra` the caller adds (the island coordinator adds `islands` and
  `dropped_messages`).

Each file is written to a temporary file in the same directory and moved into place with
`os.replace`, so a reader never sees half a file.
"""
from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .encoding import PlanBatch
from .hypervolume import Normalisation, hv_approx, hypervolume, shared_bounds
from .planfile import plan_to_dict

if TYPE_CHECKING:
    from .fitness import Fitness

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
    "write_run",
]

FRONT_FORMAT = "wrnsga-front/1"
SUMMARY_FORMAT = "wrnsga-summary/1"


@dataclass(frozen=True, slots=True)
class OutputPaths:
    front_json: Path
    front_csv: Path
    summary_json: Path


def write_text_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` through a temporary file in the same directory and os.replace."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "w", encoding="utf-8", newline="") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_json_atomic(path: Path, data: object) -> None:
    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _objective_names() -> tuple[str, ...]:
    from .fitness import OBJECTIVES

    return OBJECTIVES


def objectives_dict(values: np.ndarray, valid: bool) -> dict[str, float | int | None]:
    """One plan's objectives (7,) named by `OBJECTIVES` (`uavs` as an integer); all None when
    the plan is invalid."""
    names = _objective_names()
    if not valid:
        return {name: None for name in names}
    return {name: (int(round(v)) if name == "uavs" else float(v)) for name, v in zip(names, values)}


def front_document(fitness: "Fitness", front: PlanBatch) -> dict[str, object]:
    """front.json as plain data. The plans are re-evaluated here for their violations by family."""
    from .fitness import FAMILIES

    mission = fitness.mission
    by_family = fitness.evaluate(front.genomes).violations if len(front) else np.zeros((0, len(FAMILIES)), np.int32)
    plans = []
    for i in range(len(front)):
        total = int(front.violations[i])
        plans.append(
            {
                "index": i,
                "valid": total == 0,
                "objectives": objectives_dict(front.objectives[i], total == 0),
                "violations": {"total": total, "by_family": {f: int(v) for f, v in zip(FAMILIES, by_family[i])}},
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


def write_run(
    out_dir: Path,
    fitness: "Fitness",
    front: PlanBatch,
    summary: Mapping[str, object],
    extra: Mapping[str, object] | None = None,
    bounds: Normalisation | None = None,
) -> OutputPaths:
    """Write front.json, front.csv and summary.json into `out_dir` (created if missing).

    `summary` holds the run's figures (mission, settings, seed, generations, evaluations,
    wall_time_s, converged, valid_plans, first_valid_generation, ...); `hypervolume` is added
    here from `front` (see `hypervolume_summary`) unless the summary already has one; `extra`
    entries are merged last (e.g. `islands`, `dropped_messages`).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = OutputPaths(out / "front.json", out / "front.csv", out / "summary.json")
    document: dict[str, object] = {"format": SUMMARY_FORMAT, **summary}
    if "hypervolume" not in document:
        document["hypervolume"] = hypervolume_summary(front, bounds)
    document["front_size"] = len(front)
    if extra:
        document.update(extra)
    write_json_atomic(paths.front_json, front_document(fitness, front))
    write_text_atomic(paths.front_csv, front_csv(front))
    write_json_atomic(paths.summary_json, document)
    return paths
