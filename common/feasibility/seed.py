"""Seed plans for generation 0 (issue 20 item 4, docs/MODEL.md "The constraint-programming seed"):
randomised greedy serial schedules, then CP-SAT solutions of the core warm-started from the best
of them, under three objectives. Every plan is scored by the real fitness; a CP plan it refuses
has its routes forbidden and the model is solved again while budget is left.

Reproducible: the greedy draws come from a generator seeded by the caller, and CP-SAT runs on
one worker with a fixed seed and a deterministic-time budget, never a wall-clock one, so the
same mission, budget and seed give the same seed plans on any machine under any load.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from common.feasibility.check import solver_for
from common.feasibility.core import Core, Hint
from common.feasibility.greedy import greedy_plans
from common.feasibility.separation import too_close_arcs
from common.fitness.evaluator import FAMILIES, Fitness
from common.mission.encoding import Genomes
from common.search.pareto import plan_keys, unique_rows

if TYPE_CHECKING:
    from common.feasibility.model import CoreModel

__all__ = ["N_GREEDY", "OBJECTIVE_KINDS", "SeedResult", "seed_plans"]

N_GREEDY = 16
#: What the successive CP solves minimise: the latest landing, the UAVs' total flight time, and
#: the number of UAVs used (then the latest landing): three corners of the front.
OBJECTIVE_KINDS = ("makespan", "flight_time", "uavs")
_MAX_RETRIES = 4  # re-solves after a refused plan, per objective
_MAX_SOLUTIONS = 6  # solutions kept per solve (the improving ones, last first)
SEPARATION = FAMILIES.index("separation")


@dataclass(frozen=True, slots=True)
class SeedResult:
    """genomes: the seed plans (distinct); valid: how many the real fitness scores valid;
    statuses: CP-SAT's status of each solve; wall_s, deterministic_s: time spent."""

    genomes: Genomes
    valid: int
    greedy_valid: int
    statuses: tuple[str, ...]
    wall_s: float
    deterministic_s: float

    def as_dict(self) -> dict[str, object]:
        return {"plans": len(self.genomes), "valid": self.valid, "greedy_valid": self.greedy_valid,
                "cp_statuses": list(self.statuses), "wall_s": self.wall_s, "deterministic_s": self.deterministic_s}


def seed_plans(fitness: Fitness, budget_s: float, seed: int) -> SeedResult:
    """Seed plans for `fitness`'s mission within `budget_s` deterministic seconds of CP-SAT."""
    from ortools.sat.python import cp_model

    from common.feasibility.model import CoreModel

    began = time.perf_counter()
    core = Core.of(fitness, flown=True)
    rng = np.random.default_rng([int(seed), 0x5EED])
    if not core.eligible.any(axis=1).all():  # a task no UAV can do: nothing to model
        greedy, _ = greedy_plans(core, N_GREEDY, rng)
        valid = int((fitness.evaluate(greedy).total == 0).sum())
        return SeedResult(greedy, valid, valid, (), time.perf_counter() - began, 0.0)
    greedy, hints = greedy_plans(core, N_GREEDY, rng)
    scored = fitness.evaluate(greedy).total
    greedy_valid = int((scored == 0).sum())
    plans = [greedy]
    statuses: list[str] = []
    spent = 0.0
    per_solve = budget_s / len(OBJECTIVE_KINDS)
    hint = hints[int(np.argmin(scored))]
    for i, kind in enumerate(OBJECTIVE_KINDS):
        built = CoreModel.build(core, fitness.mission, named=False, earliest=True)
        _objective(built, kind)
        built.hint(hint)
        left = per_solve
        for _ in range(_MAX_RETRIES + 1):
            if left <= 0.01:
                break
            collector = _Collector(built)
            solver = solver_for(left, int(seed) * 7919 + i)
            status = solver.solve(built.model, collector.callback)
            used = float(solver.deterministic_time)
            spent += used
            left -= used
            statuses.append(solver.status_name(status))
            if not collector.plans:
                break
            found = Genomes.concat(collector.plans)
            if collector.hint is not None:
                hint = collector.hint  # the next objective starts from the latest CP solution
            plans.append(found)
            scores = fitness.evaluate(found)
            if scores.valid.any() or status == cp_model.INFEASIBLE:
                break
            for k, arcs in enumerate(collector.arcs):
                pairs = too_close_arcs(fitness, found.take([k])) if scores.violations[k, SEPARATION] else []
                if pairs and scores.total[k] == scores.violations[k, SEPARATION]:
                    built.forbid_pairs(pairs)  # only separation: those legs may not be flown together
                else:
                    built.forbid(arcs)
    genomes = Genomes.concat(plans)
    genomes = genomes.take(unique_rows(plan_keys(genomes)))
    valid = int((fitness.evaluate(genomes).total == 0).sum())
    return SeedResult(genomes, valid, greedy_valid, tuple(statuses), time.perf_counter() - began, spent)


def _objective(built: CoreModel, kind: str) -> None:
    from ortools.sat.python import cp_model

    model = built.model
    makespan = model.new_int_var(0, 2 * built.core.horizon_ticks, "makespan")
    model.add_max_equality(makespan, built.landing)
    if kind == "makespan":
        model.minimize(makespan)
    elif kind == "flight_time":
        model.minimize(cp_model.LinearExpr.sum([land - take for land, take in zip(built.landing, built.takeoff)]))
    else:
        model.minimize(2 * built.core.horizon_ticks * cp_model.LinearExpr.sum(built.used) + makespan)


class _Collector:
    """Keeps each improving solution's plan and its routes (one worker: always in the same order)."""

    def __init__(self, built: CoreModel) -> None:
        from ortools.sat.python import cp_model

        outer = self

        class Callback(cp_model.CpSolverSolutionCallback):
            def on_solution_callback(self) -> None:
                outer.plans.append(built.decode(self))
                outer.arcs.append(built.taken_arcs(self))
                outer.hint = built.hint_of(self)
                if len(outer.plans) > _MAX_SOLUTIONS:
                    del outer.plans[0], outer.arcs[0]

        self.hint: Hint | None = None
        self.plans: list[Genomes] = []
        self.arcs: list[list[cp_model.IntVar]] = []
        self.callback = Callback()
