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
from dataclasses import dataclass, field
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
    from ortools.sat.python import cp_model

    from common.feasibility.model import CoreModel

__all__ = ["N_GREEDY", "OBJECTIVE_KINDS", "SeedResult", "scaled_budget", "seed_plans", "seed_solver"]

N_GREEDY = 16
FIRST_SHARE = 2 / 3  # of the budget, for the first solve
TASKS_PER_BUDGET = 16  # --cp-seed-s is per this many tasks (scaled_budget)
#: What the successive CP solves minimise: the latest landing, the UAVs' total flight time, and
#: the number of UAVs used (then the latest landing): three corners of the front.
OBJECTIVE_KINDS = ("makespan", "flight_time", "uavs")
_MAX_RETRIES = 4  # re-solves after a refused plan, per objective
_MAX_SOLUTIONS = 6  # solutions kept per solve (the improving ones, last first)
SEPARATION = FAMILIES.index("separation")
GROUND = FAMILIES.index("ground")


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
    budget_s = scaled_budget(budget_s, core.n_tasks)
    hint = hints[int(np.argmin(scored))]
    bans = _Bans()  # what the real fitness refused, for every later model (each objective builds its own)
    for i, kind in enumerate(OBJECTIVE_KINDS):
        # The first solve, from the greedy hint, gets two thirds: the later ones start from a CP
        # solution and need little. What a solve leaves, the next may use.
        per_solve = (budget_s - spent) * (FIRST_SHARE if i == 0 else 1.0 / (len(OBJECTIVE_KINDS) - i))
        built = CoreModel.build(core, fitness.mission, named=False, earliest=True)
        _objective(built, kind)
        built.hint(hint)
        bans.apply(built)
        left = per_solve
        for _ in range(_MAX_RETRIES + 1):
            if left <= 0.01:
                break
            collector = _Collector(built)
            solver = seed_solver(left, int(seed) * 7919 + i)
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
                unclear = collector.unclear[k] if scores.violations[k, GROUND] else []
                targeted = scores.violations[k, SEPARATION] + scores.violations[k, GROUND]
                if (pairs or unclear) and scores.total[k] == targeted:
                    # only separation and terrain: those legs may not be flown together, and the
                    # legs not proved clear of the terrain not at all (generated 48-task missions:
                    # the first CP plans broke nothing else)
                    bans.pairs += pairs
                    bans.legs += unclear
                    built.forbid_pairs(pairs)
                    built.forbid_each(unclear)
                else:
                    bans.routes.append(arcs)
                    built.forbid(arcs)
    genomes = Genomes.concat(plans)
    genomes = genomes.take(unique_rows(plan_keys(genomes)))
    valid = int((fitness.evaluate(genomes).total == 0).sum())
    return SeedResult(genomes, valid, greedy_valid, tuple(statuses), time.perf_counter() - began, spent)


def scaled_budget(budget_s: float, n_tasks: int) -> float:
    """The seed's deterministic budget: `budget_s` per 16 tasks (the paper's largest mission),
    never less than `budget_s`. The seed model grows as UAVs x tasks squared; on generated
    48-task, 20-UAV missions a first solution took 2.5 deterministic s, more than the whole
    default 2 s (docs/MODEL.md section 12)."""
    return float(budget_s) * max(1.0, n_tasks / TASKS_PER_BUDGET)


def seed_solver(budget_s: float, seed: int) -> cp_model.CpSolver:
    """The check's solver (one worker, fixed seed, deterministic time) without the LP
    relaxation and probing: on the seed model they took the budget without a first solution
    (generated 32-task mission: UNKNOWN after 2 s with them, OPTIMAL in 1.7 s without the LP)."""
    solver = solver_for(budget_s, seed)
    solver.parameters.linearization_level = 0
    solver.parameters.cp_model_probing_level = 0
    return solver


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


@dataclass(slots=True)
class _Bans:
    """Legs refused by the real fitness, as (UAV, from, to): pairs not to be flown together,
    legs not to be flown, routes not to be flown whole."""

    pairs: list[tuple[tuple[int, int, int], tuple[int, int, int]]] = field(default_factory=list)
    legs: list[tuple[int, int, int]] = field(default_factory=list)
    routes: list[list[tuple[int, int, int]]] = field(default_factory=list)

    def apply(self, built: CoreModel) -> None:
        built.forbid_pairs(self.pairs)
        built.forbid_each(self.legs)
        for route in self.routes:
            built.forbid(route)


class _Collector:
    """Keeps each improving solution's plan and its routes (one worker: always in the same order)."""

    def __init__(self, built: CoreModel) -> None:
        from ortools.sat.python import cp_model

        outer = self

        class Callback(cp_model.CpSolverSolutionCallback):
            def on_solution_callback(self) -> None:
                outer.plans.append(built.decode(self))
                outer.arcs.append(built.taken_arcs(self))
                outer.unclear.append(built.unclear_arcs(self))
                outer.hint = built.hint_of(self)
                if len(outer.plans) > _MAX_SOLUTIONS:
                    del outer.plans[0], outer.arcs[0], outer.unclear[0]

        self.hint: Hint | None = None
        self.plans: list[Genomes] = []
        self.arcs: list[list[tuple[int, int, int]]] = []
        self.unclear: list[list[tuple[int, int, int]]] = []
        self.callback = Callback()
