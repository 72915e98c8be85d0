"""The mission generator behind the 16 datasets of the paper's Table 1 (section 4), and
missions of the same kind at any size.

`generate_dataset(dataset_id, seed)` designs a mission in central Spain around a feasible plan
(assignment first; no-fly zones across its legs; dependencies, windows and ground stations set so
that this plan keeps to them with some slack), proves the plan valid with the real fitness and
returns both as `wrnsga-mission/1` and `wrnsga-plan/1` documents. Design attempts are drawn
from (dataset id, seed, attempt) in turn until one verifies, so the output is a pure function of
(dataset id, seed): same inputs, byte-identical files. `generate_mission(tasks, uavs, seed)`
does the same for a mission of any size (`spec.sized_spec`); where the real fitness finds the
designed plan a few violations short of valid, it flips leg profiles one at a time, each time the
flip that leaves the fewest violations, until the plan is valid (`repair_profiles`), before it
draws the next attempt.

This module drives the attempts and writes the files; the design itself lives in `table1`
(Table 1), `designer` (the random draws), `layout` (no-fly zones, stations, vehicle
dependencies) and `design` (one attempt, step by step).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from common.errors import WrnsgaError

from .design import Design, design_attempt
from .documents import Json, to_json
from .spec import DesignSpec, sized_spec, table1_spec
from .table1 import TABLE_1, TableRow

__all__ = [
    "DEFAULT_SEED",
    "TableRow",
    "TABLE_1",
    "GenerationError",
    "GeneratedDataset",
    "design_attempt",
    "generate_dataset",
    "generate_mission",
    "repair_profiles",
    "to_json",
    "dataset_paths",
    "write_dataset",
]

if TYPE_CHECKING:
    from common.fitness.evaluator import Fitness
    from common.mission.encoding import Genomes

log = logging.getLogger(__name__)

DEFAULT_SEED = 2024
MAX_ATTEMPTS = 400
# A sized mission's plan is repaired by at most this many profile flips before the next attempt.
MAX_PROFILE_FLIPS = 12


class GenerationError(WrnsgaError):
    """No design attempt for a dataset verified within the attempt budget."""


@dataclass(frozen=True, slots=True)
class GeneratedDataset:
    """A generated mission and its known valid plan, as JSON documents.

    objectives: the plan's seven objectives by name (`common.fitness.evaluator.OBJECTIVES`).
    generated: what the plan file records under `generated` (dataset or sizes, seed, attempt,
    and for a sized mission the profile flips its plan needed).
    """

    seed: int
    attempt: int
    mission: Json
    plan: Json
    objectives: dict[str, float]
    generated: dict[str, int]

    @property
    def dataset_id(self) -> int | None:
        """Table 1's id, None for a sized mission."""
        return self.generated.get("dataset")


# ----------------------------------------------------------------------------- calibration


def _verify(design: Design, source: str, max_flips: int = 0) -> tuple[Json, dict[str, float], int] | None:
    """Fly the designed plan with the real fitness: its canonical plan document, objectives and
    the profile flips it took, when it (after at most `max_flips` flips) violates nothing, else
    None."""
    from common.fitness.evaluator import FAMILIES, OBJECTIVES, Fitness
    from common.files.mission_file import mission_from_dict
    from common.files.plan_file import plan_from_dict, plan_to_dict

    mission = mission_from_dict(design.mission, source)
    fitness = Fitness.of(mission)
    genomes = plan_from_dict(mission, design.plan, source)
    evaluation = fitness.evaluate(genomes)
    flips = 0
    if int(evaluation.total[0]) != 0 and max_flips:
        repaired = repair_profiles(fitness, genomes, max_flips)
        if repaired is not None:
            genomes, flips = repaired
            evaluation = fitness.evaluate(genomes)
    if int(evaluation.total[0]) != 0:
        by_family = {f: int(v) for f, v in zip(FAMILIES, evaluation.violations[0]) if v}
        log.debug("attempt rejected source=%s violations=%s", source, by_family)
        return None
    objectives = {name: float(v) for name, v in zip(OBJECTIVES, evaluation.objectives[0])}
    return plan_to_dict(mission, genomes), objectives, flips


def repair_profiles(fitness: Fitness, genomes: Genomes, max_flips: int) -> tuple[Genomes, int] | None:
    """The one plan of `genomes` made valid by flipping leg profiles (min <-> max; the legs to
    its tasks and the ways home), greedily: each step evaluates every single flip at once and
    keeps the first with the fewest violations, while that count falls. Returns the valid plan
    and the flips it took, or None."""
    from common.mission.encoding import Genomes as _Genomes

    assert len(genomes) == 1
    plan = genomes
    best = int(fitness.evaluate(plan).total[0])
    legs = [(int(t), int(u)) for t, u in zip(*np.nonzero(plan.assign[0]))]
    homes = [int(u) for u in np.flatnonzero(plan.assign[0].any(axis=0))]
    for flips in range(max_flips + 1):
        if best == 0:
            return plan, flips
        if flips == max_flips:
            break
        trial = _Genomes(**{f: np.repeat(a, len(legs) + len(homes), axis=0) for f, a in plan.as_arrays().items()})
        for i, (t, u) in enumerate(legs):
            trial.path_profile[i, t, u] ^= 1
        for i, u in enumerate(homes, start=len(legs)):
            trial.return_profile[i, u] ^= 1
        totals = np.asarray(fitness.evaluate(trial).total)
        pick = int(np.argmin(totals))  # the first of the fewest: deterministic
        if int(totals[pick]) >= best:
            break
        plan, best = trial.take([pick]), int(totals[pick])
    return None


def _generate(spec: DesignSpec, seed: int, max_attempts: int, max_flips: int, what: str) -> GeneratedDataset:
    for attempt in range(max_attempts):
        design = design_attempt(spec, attempt)
        if design is None:
            continue
        result = _verify(design, f"{what} (seed {seed}, attempt {attempt})", max_flips)
        if result is None:
            continue
        plan, objectives, flips = result
        generated = {**spec.generated, "attempt": attempt}
        if max_flips:
            generated["profile_flips"] = flips
        log.info("generated %s seed=%d attempt=%d flips=%d", what, seed, attempt, flips)
        return GeneratedDataset(seed, attempt, design.mission, plan, objectives, generated)
    raise GenerationError(f"{what}: no valid design within {max_attempts} attempts (seed {seed})")


def generate_dataset(dataset_id: int, seed: int = DEFAULT_SEED, max_attempts: int = MAX_ATTEMPTS) -> GeneratedDataset:
    """The mission and known valid plan of Table 1's dataset `dataset_id`, made from `seed`.

    Raises `GenerationError` if no attempt verifies within `max_attempts`.
    """
    if dataset_id not in TABLE_1:
        raise GenerationError(f"dataset id: expected one of 1..16 (the paper's Table 1), got {dataset_id}")
    # No repair: the bundled files are the first attempt whose plan was valid as designed.
    return _generate(table1_spec(dataset_id, seed), seed, max_attempts, 0, f"dataset {dataset_id:02d}")


def generate_mission(tasks: int, uavs: int, seed: int = DEFAULT_SEED, max_attempts: int = MAX_ATTEMPTS) -> GeneratedDataset:
    """A mission of the bundled kind with `tasks` tasks and `uavs` UAVs, and its planted valid
    plan, made from `seed` (`spec.sized_spec`). Raises `GenerationError` for sizes out of range
    or if no attempt verifies within `max_attempts`."""
    try:
        spec = sized_spec(tasks, uavs, seed)
    except ValueError as error:
        raise GenerationError(str(error)) from None
    return _generate(spec, seed, max_attempts, MAX_PROFILE_FLIPS, f"{tasks} tasks, {uavs} UAVs")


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
        plan["generated"] = dict(generated.generated)
        plan_path.parent.mkdir(parents=True, exist_ok=True)
        plan_path.write_text(to_json(plan), encoding="utf-8")
