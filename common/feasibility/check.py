"""Can any plan of this mission be valid? CP-SAT on the relaxed core (`common.feasibility.model`,
fastest legs, no fuel, range, separation, GCS range or terrain): if the relaxation is
infeasible, no valid plan exists, and the constraints in conflict are named from CP-SAT's
sufficient assumptions for infeasibility, shrunk one by one while time is left."""
from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

from common.feasibility.core import Core
from common.fitness.evaluator import Fitness

if TYPE_CHECKING:
    from ortools.sat.python import cp_model

    from common.feasibility.model import CoreModel

__all__ = ["Feasibility", "FeasibilityReport", "check_feasibility", "solver_for"]

#: Solver seed of the check: fixed, so the same mission gets the same answer and conflicts.
CHECK_SEED = 0


class Feasibility(str, Enum):
    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    UNKNOWN = "unknown"


@dataclass(frozen=True, slots=True)
class FeasibilityReport:
    """status; conflicts: the constraints that cannot hold together (infeasible only);
    wall_s and deterministic_s: the solver's time."""

    status: Feasibility
    conflicts: tuple[str, ...]
    wall_s: float
    deterministic_s: float

    def message(self, source: str) -> str:
        if self.status is Feasibility.FEASIBLE:
            return f"{source}: feasible: the relaxed core has a solution ({self.wall_s:.2f} s)"
        if self.status is Feasibility.UNKNOWN:
            return (f"{source}: unknown: the check ran out of time ({self.deterministic_s:.1f} deterministic s); "
                    f"raise --cp-seed-s to decide")
        lines = [f"{source}: infeasible: no plan can be valid; these constraints cannot hold together:"]
        lines += [f"  {conflict}" for conflict in self.conflicts]
        return "\n".join(lines)

    def as_dict(self) -> dict[str, object]:
        return {"status": self.status.value, "conflicts": list(self.conflicts), "wall_s": self.wall_s,
                "deterministic_s": self.deterministic_s}


def solver_for(budget_s: float, seed: int) -> cp_model.CpSolver:
    """A CP-SAT solver bounded by deterministic time, one worker and a fixed seed: the same
    model gives the same search on any machine and under any load."""
    from ortools.sat.python import cp_model

    solver = cp_model.CpSolver()
    solver.parameters.max_deterministic_time = float(budget_s)
    solver.parameters.num_workers = 1
    solver.parameters.random_seed = int(seed) % (2**31)
    solver.parameters.log_search_progress = False
    return solver


def _static_conflicts(fitness: Fitness, core: Core) -> list[str]:
    """Conflicts that need no solver: a task no UAV can do at all."""
    problems = []
    for t, task in enumerate(fitness.mission.tasks):
        if not core.eligible[t].any():
            problems.append(f"task {task.id}: no UAV carries an accepted sensor and flies at its altitude")
    return problems


def check_feasibility(fitness: Fitness, budget_s: float, *, minimize: bool = True) -> FeasibilityReport:
    """Decide whether the relaxed core has a solution within `budget_s` deterministic seconds
    (the core is shrunk within the same budget, so the whole check stays bounded by it)."""
    from ortools.sat.python import cp_model

    from common.feasibility.model import CoreModel

    began = time.perf_counter()
    core = Core.of(fitness)
    static = _static_conflicts(fitness, core)
    if static:
        return FeasibilityReport(Feasibility.INFEASIBLE, tuple(static), time.perf_counter() - began, 0.0)
    built = CoreModel.build(core, fitness.mission, named=True, earliest=False)
    solver = solver_for(budget_s, CHECK_SEED)
    status = solver.solve(built.model)
    spent = float(solver.deterministic_time)
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return FeasibilityReport(Feasibility.FEASIBLE, (), time.perf_counter() - began, spent)
    if status != cp_model.INFEASIBLE:
        return FeasibilityReport(Feasibility.UNKNOWN, (), time.perf_counter() - began, spent)
    core_indices = list(solver.sufficient_assumptions_for_infeasibility())
    if minimize:
        core_indices, spent = _shrink(built, core_indices, budget_s, spent)
    names = tuple(built.assumptions[i] for i in core_indices if i in built.assumptions)
    if not names:
        names = ("the UAVs' routes and time windows together (no single constraint named)",)
    return FeasibilityReport(Feasibility.INFEASIBLE, names, time.perf_counter() - began, spent)


def _shrink(built: CoreModel, indices: list[int], budget_s: float, spent: float) -> tuple[list[int], float]:
    """Drop each assumption in turn while the rest stays infeasible (deletion filter), within
    what is left of the budget: a smaller set names the conflict more precisely."""
    from ortools.sat.python import cp_model

    model = built.model
    kept = list(indices)
    for index in list(indices):
        if len(kept) <= 1 or spent >= budget_s:
            break
        trial = [i for i in kept if i != index]
        model.clear_assumptions()
        model.add_assumptions([model.get_bool_var_from_proto_index(i) for i in trial])
        solver = solver_for(max(budget_s - spent, 0.01), CHECK_SEED)
        status = solver.solve(model)
        spent += float(solver.deterministic_time)
        if status == cp_model.INFEASIBLE:
            kept = trial
    return kept, spent
