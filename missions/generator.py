"""The mission generator behind the 16 datasets of the paper's Table 1 (section 4).

`generate_dataset(dataset_id, seed)` designs a mission in central Spain around a feasible plan
(assignment first; no-fly zones across its legs; dependencies, windows and ground stations set so
that this plan keeps to them with some slack), proves the plan valid with the real fitness and
returns both as `wrnsga-mission/1` and `wrnsga-plan/1` documents. Design attempts are drawn
from (dataset id, seed, attempt) in turn until one verifies, so the output is a pure function of
(dataset id, seed): same inputs, byte-identical files.

This module drives the attempts and writes the files; the design itself lives in `table1`
(Table 1), `designer` (the random draws), `layout` (no-fly zones, stations, vehicle
dependencies) and `design` (one attempt, step by step).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

from common.errors import WrnsgaError

from .design import Design, design_attempt
from .documents import Json, to_json
from .table1 import TABLE_1, TableRow

__all__ = [
    "DEFAULT_SEED",
    "TableRow",
    "TABLE_1",
    "GenerationError",
    "GeneratedDataset",
    "design_attempt",
    "generate_dataset",
    "to_json",
    "dataset_paths",
    "write_dataset",
]

log = logging.getLogger(__name__)

DEFAULT_SEED = 2024
MAX_ATTEMPTS = 400


class GenerationError(WrnsgaError):
    """No design attempt for a dataset verified within the attempt budget."""


@dataclass(frozen=True, slots=True)
class GeneratedDataset:
    """A generated mission and its known valid plan, as JSON documents.

    objectives: the plan's seven objectives by name (`common.fitness.evaluator.OBJECTIVES`).
    """

    dataset_id: int
    seed: int
    attempt: int
    mission: Json
    plan: Json
    objectives: dict[str, float]


# ----------------------------------------------------------------------------- calibration


def _verify(design: Design, source: str) -> tuple[Json, dict[str, float]] | None:
    """Fly the designed plan with the real fitness: its canonical plan document and objectives
    when it violates nothing, else None."""
    from common.fitness.evaluator import OBJECTIVES, Fitness
    from common.files.mission_file import mission_from_dict
    from common.files.plan_file import plan_from_dict, plan_to_dict

    mission = mission_from_dict(design.mission, source)
    genomes = plan_from_dict(mission, design.plan, source)
    evaluation = Fitness.of(mission).evaluate(genomes)
    if int(evaluation.total[0]) != 0:
        from common.fitness.evaluator import FAMILIES

        by_family = {f: int(v) for f, v in zip(FAMILIES, evaluation.violations[0]) if v}
        log.debug("attempt rejected source=%s violations=%s", source, by_family)
        return None
    objectives = {name: float(v) for name, v in zip(OBJECTIVES, evaluation.objectives[0])}
    return plan_to_dict(mission, genomes), objectives


def generate_dataset(dataset_id: int, seed: int = DEFAULT_SEED, max_attempts: int = MAX_ATTEMPTS) -> GeneratedDataset:
    """The mission and known valid plan of Table 1's dataset `dataset_id`, made from `seed`.

    Raises `GenerationError` if no attempt verifies within `max_attempts`.
    """
    if dataset_id not in TABLE_1:
        raise GenerationError(f"dataset id: expected one of 1..16 (the paper's Table 1), got {dataset_id}")
    for attempt in range(max_attempts):
        design = design_attempt(dataset_id, seed, attempt)
        if design is None:
            continue
        result = _verify(design, f"dataset-{dataset_id:02d} (seed {seed}, attempt {attempt})")
        if result is None:
            continue
        plan, objectives = result
        log.info("generated dataset=%d seed=%d attempt=%d", dataset_id, seed, attempt)
        return GeneratedDataset(dataset_id, seed, attempt, design.mission, plan, objectives)
    raise GenerationError(f"dataset {dataset_id}: no valid design within {max_attempts} attempts (seed {seed})")


# ----------------------------------------------------------------------------- files


def dataset_paths(out_dir: Path, dataset_id: int) -> tuple[Path, Path]:
    """`dataset-NN.json` and `dataset-NN.plan.json` in `out_dir`."""
    return out_dir / f"dataset-{dataset_id:02d}.json", out_dir / f"dataset-{dataset_id:02d}.plan.json"


def write_dataset(generated: GeneratedDataset, mission_path: Path, plan_path: Path | None) -> None:
    """Write the mission (and, if `plan_path` is given, its known valid plan with objectives)."""
    mission_path.parent.mkdir(parents=True, exist_ok=True)
    mission_path.write_text(to_json(generated.mission), encoding="utf-8")
    if plan_path is not None:
        plan = dict(generated.plan)
        plan["objectives"] = {k: round(v, 3) for k, v in generated.objectives.items()}
        plan["generated"] = {"dataset": generated.dataset_id, "seed": generated.seed, "attempt": generated.attempt}
        plan_path.parent.mkdir(parents=True, exist_ok=True)
        plan_path.write_text(to_json(plan), encoding="utf-8")
