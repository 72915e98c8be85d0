"""The CP-SAT model of the plan's combinatorial core (docs/MODEL.md, "The constraint-programming
seed"): which UAVs do each task (k of them for a multi-UAV task), each UAV's circuit through its
tasks with the fastest precomputed legs, windows, every time dependency, same / different UAV,
GCS type and capacity; in the seed variant also the kernel's earliest-schedule rule and each
UAV's flight-time limit.

Fuel, range, separation, GCS range and terrain stay with the real fitness, which judges every
plan decoded from here.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from ortools.sat.python import cp_model

from common.feasibility.core import GAP_TICKS, RELATIONS, TICKS_PER_S, Core, Hint
from common.mission.encoding import Genomes
from common.mission.model import Mission, Relation

__all__ = ["CoreModel"]

#: What the model's sums are made of (CP-SAT's own alias also admits numpy integers, which its
#: operators' type stubs do not).
LinearExpr = cp_model.LinearExpr | cp_model.IntVar | int
#: The seed model keeps fuel, range and flight time this far inside their limits: its legs and
#: burns are rounded, and a plan right at a limit would break it when flown exactly.
_MARGIN = 0.995


@dataclass(slots=True)
class CoreModel:
    """The model and its variables. `assumptions` maps each assumption literal's index to the
    constraint it switches on (feasibility variant only)."""

    core: Core
    model: cp_model.CpModel
    assign: dict[tuple[int, int], cp_model.IntVar]
    used: list[cp_model.IntVar]
    arcs: list[dict[tuple[int, int], cp_model.IntVar]]  # per UAV, (from node, to node), node T = base
    start: list[cp_model.IntVar]
    duration: list[LinearExpr]
    control: dict[tuple[int, int], cp_model.IntVar]
    takeoff: list[cp_model.IntVar]
    landing: list[cp_model.IntVar]
    assumptions: dict[int, str] = field(default_factory=dict)

    @classmethod
    def build(cls, core: Core, mission: Mission, *, named: bool, earliest: bool) -> CoreModel:
        """named: each dependency, window, vehicle dependency, GCS type and capacity is switched
        on by an assumption literal (for naming a conflict); earliest: start times are the
        earliest schedule of the circuits, as the kernel flies them, and flight time is bounded."""
        model = cp_model.CpModel()
        n_t, n_u, n_g = core.n_tasks, core.n_uavs, core.n_gcs
        base = n_t
        horizon = core.horizon_ticks
        self = cls(core, model, {}, [], [], [], [], {}, [], [])
        task_ids = [t.id for t in mission.tasks]
        uav_ids = [u.id for u in mission.uavs]

        def switch(name: str) -> cp_model.IntVar | None:
            if not named:
                return None
            literal = model.new_bool_var(name)
            model.add_assumption(literal)
            self.assumptions[literal.index] = name
            return literal

        def enforce(constraint: cp_model.Constraint, literal: cp_model.IntVar | None) -> None:
            if literal is not None:
                constraint.only_enforce_if(literal)

        for t in range(n_t):
            for u in range(n_u):
                if core.eligible[t, u]:
                    self.assign[t, u] = model.new_bool_var(f"x_{t}_{u}")
        for t in range(n_t):
            uavs = [self.assign[t, u] for u in range(n_u) if (t, u) in self.assign]
            self.start.append(model.new_int_var(0, horizon, f"s_{t}"))
            if core.k_max[t] > 1:
                k = model.new_int_var(1, int(core.k_max[t]), f"k_{t}")
                model.add(k == sum(uavs))
                table = [int(core.duration_ticks[t, 1])] + [int(core.duration_ticks[t, j]) for j in range(1, int(core.k_max[t]) + 1)]
                d = model.new_int_var(min(table), max(table), f"d_{t}")
                model.add_element(k, table, d)
                self.duration.append(d)
            else:
                model.add(sum(uavs) == 1)  # an empty sum (no UAV can do it) is refused earlier
                self.duration.append(int(core.duration_ticks[t, 1]))
        ends: list[LinearExpr] = [self.start[t] + self.duration[t] for t in range(n_t)]

        for u in range(n_u):
            used = model.new_bool_var(f"used_{u}")
            self.used.append(used)
            tasks = [t for t in range(n_t) if (t, u) in self.assign]
            for t in tasks:
                model.add_implication(self.assign[t, u], used)
            arcs: dict[tuple[int, int], cp_model.IntVar] = {}
            if not tasks:
                model.add(used == 0)
                self.arcs.append(arcs)
                self.takeoff.append(model.new_constant(0))
                self.landing.append(model.new_constant(0))
                continue
            circuit = [(0, 0, ~used)] + [(t + 1, t + 1, ~self.assign[t, u]) for t in tasks]
            for a in [base, *tasks]:
                for b in [base, *tasks]:
                    if a == b or core.leg_ticks[u, a, b] < 0:
                        continue
                    if not named and not _order_allowed(core, u, a, b):
                        continue
                    literal = model.new_bool_var(f"arc_{u}_{a}_{b}")
                    arcs[a, b] = literal
                    circuit.append((0 if a == base else a + 1, 0 if b == base else b + 1, literal))
                    if b != base:
                        origin = 0 if a == base else ends[a]
                        model.add(self.start[b] >= origin + int(core.leg_ticks[u, a, b])).only_enforce_if(literal)
            model.add_circuit(circuit)
            self.arcs.append(arcs)
            takeoff = model.new_int_var(0, horizon, f"takeoff_{u}")
            landing = model.new_int_var(0, 2 * horizon, f"landing_{u}")
            for t in tasks:
                if (base, t) in arcs:
                    model.add(takeoff == self.start[t] - int(core.leg_ticks[u, base, t])).only_enforce_if(arcs[base, t])
                if (t, base) in arcs:
                    model.add(landing == ends[t] + int(core.leg_ticks[u, t, base])).only_enforce_if(arcs[t, base])
            model.add(takeoff == 0).only_enforce_if(~used)
            model.add(landing == 0).only_enforce_if(~used)
            if earliest:
                model.add(landing - takeoff <= int(core.max_flight_ticks[u] * _MARGIN))
            self.takeoff.append(takeoff)
            self.landing.append(landing)

        for t in range(n_t):
            if not core.has_window(t):
                continue
            lo, hi = int(core.window_lo_ticks[t]), int(core.window_hi_ticks[t])
            shown_hi = "open" if hi < 0 else f"{hi / TICKS_PER_S:g} s"
            window = switch(f"window of {task_ids[t]} [{lo / TICKS_PER_S:g} s, {shown_hi}]")
            enforce(model.add(self.start[t] >= lo), window)
            if hi >= 0:
                enforce(model.add(ends[t] <= hi), window)

        bounds: list[list[LinearExpr]] = [[] for _ in range(n_t)]  # lower bounds on each start
        for a, code, b in core.deps:
            relation = RELATIONS[int(code)]
            dependency = switch(f"time dependency {task_ids[a]} {relation.value} {task_ids[b]}")
            for constraint in _relation(relation, self.start[a], ends[a], self.start[b], ends[b]):
                enforce(model.add(constraint), dependency)
            for target, bound in _relation_bounds(relation, self.start[a], ends[a], self.duration[a],
                                                  self.start[b], ends[b], self.duration[b], a, b):
                bounds[target].append(bound)

        for a, code, b in core.vdeps:
            same = int(code) == 0
            vehicle = switch(f"vehicle dependency {task_ids[a]} {'same' if same else 'different'} {task_ids[b]}")
            both = [u for u in range(n_u) if (a, u) in self.assign and (b, u) in self.assign]
            if same:
                shared = []
                for u in both:
                    together = model.new_bool_var(f"same_{a}_{b}_{u}")
                    model.add_implication(together, self.assign[a, u])
                    model.add_implication(together, self.assign[b, u])
                    shared.append(together)
                enforce(model.add_bool_or(shared), vehicle)  # empty: no UAV can do both
            else:
                for u in both:
                    enforce(model.add_bool_or([~self.assign[a, u], ~self.assign[b, u]]), vehicle)

        for u in range(n_u):
            accepting = [g for g in range(n_g) if core.gcs_accepts[u, g]]
            for g in accepting:
                self.control[u, g] = model.new_bool_var(f"c_{u}_{g}")
            gcs_type = switch(f"GCS type of {uav_ids[u]}") if self.arcs[u] else None
            enforce(model.add(sum(self.control[u, g] for g in accepting) == self.used[u]), gcs_type)
        for g in range(n_g):
            controlled = [self.control[u, g] for u in range(n_u) if (u, g) in self.control]
            if len(controlled) > int(core.gcs_max_uavs[g]):
                capacity = switch(f"capacity of {mission.ground_stations[g].id} ({int(core.gcs_max_uavs[g])} UAVs)")
                enforce(model.add(sum(controlled) <= int(core.gcs_max_uavs[g])), capacity)

        if earliest:
            self._earliest_schedule(bounds, ends)
            self._flown_bounds()
        return self

    def _flown_bounds(self) -> None:
        """Fuel, range and GCS range of the fastest legs, as the kernel flies the earliest
        schedule: fuel = legs + tasks (min_consumption burn plus the sensor's) + airborne waits
        at the min_consumption burn. Not a relaxation (the slower profile may burn less), so
        only the seed model has them; the real fitness judges the plan either way."""
        core, model = self.core, self.model
        for u, arcs in enumerate(self.arcs):
            if not arcs:
                continue
            busy: dict[int, LinearExpr] = {}
            for t in range(core.n_tasks):
                if (t, u) not in self.assign:
                    continue
                x = self.assign[t, u]
                duration = self.duration[t]
                if isinstance(duration, int):
                    busy[t] = duration * x
                else:
                    held = model.new_int_var(0, int(core.duration_ticks[t, 1]), f"busy_{t}_{u}")
                    model.add(held == self.duration[t]).only_enforce_if(x)
                    model.add(held == 0).only_enforce_if(~x)
                    busy[t] = held
            wait = int(core.wait_burn_mg_tick[u])
            fuel: list[LinearExpr] = [wait * (self.landing[u] - self.takeoff[u])]
            fuel += [(int(core.leg_fuel_mg[u, a, b]) - wait * int(core.leg_ticks[u, a, b])) * arc
                     for (a, b), arc in arcs.items()]
            fuel += [int(core.sensor_burn_mg_tick[t, u]) * held for t, held in busy.items()]
            model.add(sum(fuel) <= int(core.fuel_mg[u] * _MARGIN))
            distance: list[LinearExpr] = [int(core.leg_dist_e4nm[u, a, b]) * arc for (a, b), arc in arcs.items()]
            distance += [int(core.task_dist_e4nm_tick[u]) * held for held in busy.values()]
            model.add(sum(distance) <= int(core.range_e4nm[u] * _MARGIN))
            for g in range(core.n_gcs):
                if (u, g) not in self.control:
                    continue
                control = self.control[u, g]
                for (a, b), arc in arcs.items():
                    if not core.leg_in_reach[u, a, b, g]:
                        model.add_bool_or([~control, ~arc])
                for t in busy:
                    if not core.task_in_reach[t, g]:
                        model.add_bool_or([~control, ~self.assign[t, u]])

    def _earliest_schedule(self, bounds: list[list[LinearExpr]], ends: list[LinearExpr]) -> None:
        """Each start equals its largest lower bound (the kernel flies the earliest schedule of
        the order): its window's opening, its arrival from the base or the previous task, or a
        time dependency's bound. Without this, CP's start times and the flown ones part by hours
        and the flight times CP bounds are not the real ones."""
        core, model = self.core, self.model
        base = core.n_tasks
        for t in range(core.n_tasks):
            tight: list[cp_model.IntVar] = []

            def candidate(expression: LinearExpr, arc: cp_model.IntVar | None, name: str,
                          start: cp_model.IntVar = self.start[t], tight: list[cp_model.IntVar] = tight) -> None:
                literal = model.new_bool_var(name)
                model.add(start == expression).only_enforce_if(literal)
                if arc is not None:
                    model.add_implication(literal, arc)
                tight.append(literal)

            candidate(int(core.window_lo_ticks[t]), None, f"tight_lo_{t}")
            for u, arcs in enumerate(self.arcs):
                for (a, b), arc in arcs.items():
                    if b != t:
                        continue
                    origin: LinearExpr = 0 if a == base else ends[a]
                    candidate(origin + int(core.leg_ticks[u, a, b]), arc, f"tight_arc_{u}_{a}_{t}")
            for i, bound in enumerate(bounds[t]):
                candidate(bound, None, f"tight_dep_{t}_{i}")
            model.add_bool_or(tight)

    # -- hints, solutions --------------------------------------------------------------------------
    def hint(self, hint: Hint) -> None:
        """Warm start: the greedy plan's assignment, routes, start times and GCSs."""
        model, core = self.model, self.core
        base = core.n_tasks
        for (t, u), var in self.assign.items():
            model.add_hint(var, bool(hint.assign[t, u]))
        taken: set[tuple[int, int, int]] = set()
        for u, sequence in enumerate(hint.sequences):
            nodes = [base, *sequence, base] if sequence else []
            taken.update((u, a, b) for a, b in itertools.pairwise(nodes))
            model.add_hint(self.used[u], bool(sequence))
        for u, arcs in enumerate(self.arcs):
            for (a, b), var in arcs.items():
                model.add_hint(var, (u, a, b) in taken)
        for t, var in enumerate(self.start):
            model.add_hint(var, int(min(max(hint.start_ticks[t], 0), core.horizon_ticks)))
        for (u, g), var in self.control.items():
            model.add_hint(var, bool(hint.sequences[u]) and int(hint.gcs[u]) == g)

    def hint_of(self, value: cp_model.CpSolver | cp_model.CpSolverSolutionCallback) -> Hint:
        """A solution as the warm start of the next solve."""
        core = self.core
        base = core.n_tasks
        assign = np.zeros((core.n_tasks, core.n_uavs), bool)
        for (t, u), var in self.assign.items():
            assign[t, u] = value.boolean_value(var)
        sequences = []
        for arcs in self.arcs:
            successor = {a: b for (a, b), var in arcs.items() if value.boolean_value(var)}
            sequence: list[int] = []
            node = successor.get(base, base)
            while node != base and len(sequence) <= core.n_tasks:
                sequence.append(node)
                node = successor.get(node, base)
            sequences.append(tuple(sequence))
        gcs = np.zeros(core.n_uavs, np.int64)
        for (u, g), var in self.control.items():
            if value.boolean_value(var):
                gcs[u] = g
        starts = np.array([value.value(s) for s in self.start], np.int64)
        return Hint(assign, tuple(sequences), starts, gcs)

    def taken_arcs(self, value: cp_model.CpSolver | cp_model.CpSolverSolutionCallback) -> list[tuple[int, int, int]]:
        """The solution's legs as (UAV, from node, to node)."""
        return [(u, a, b) for u, arcs in enumerate(self.arcs) for (a, b), var in arcs.items() if value.boolean_value(var)]

    def unclear_arcs(self, value: cp_model.CpSolver | cp_model.CpSolverSolutionCallback) -> list[tuple[int, int, int]]:
        """The solution's legs that are not proved clear of the terrain."""
        return [(u, a, b) for u, a, b in self.taken_arcs(value) if not self.core.leg_proved_clear[u, a, b]]

    def forbid_each(self, arcs: list[tuple[int, int, int]]) -> None:
        """No later solution flies any of these legs ((UAV, from, to) each)."""
        for u, a, b in arcs:
            if (a, b) in self.arcs[u]:
                self.model.add(self.arcs[u][a, b] == 0)

    def forbid(self, arcs: list[tuple[int, int, int]]) -> None:
        """No later solution flies all of these legs (a plan the real fitness refused)."""
        literals = [~self.arcs[u][a, b] for u, a, b in arcs if (a, b) in self.arcs[u]]
        if literals and len(literals) == len(arcs):
            self.model.add_bool_or(literals)

    def forbid_pairs(self, pairs: list[tuple[tuple[int, int, int], tuple[int, int, int]]]) -> None:
        """No later solution flies both arcs of any of these pairs ((UAV, from, to) each)."""
        for (u, a, b), (v, c, d) in pairs:
            first, second = self.arcs[u].get((a, b)), self.arcs[v].get((c, d))
            if first is not None and second is not None:
                self.model.add_bool_or([~first, ~second])

    def decode(self, value: cp_model.CpSolver | cp_model.CpSolverSolutionCallback) -> Genomes:
        """The solution as one plan: tasks ordered by start (then end), each leg's fastest
        profile, the cheapest accepted sensor, the chosen GCS (unused UAVs: the nearest
        accepting one)."""
        core = self.core
        n_t, n_u = core.n_tasks, core.n_uavs
        base = n_t
        genomes = Genomes.empty(1, n_t, n_u)
        starts = np.array([value.value(s) for s in self.start], np.int64)
        ends = np.array([starts[t] + value.value(self.duration[t]) for t in range(n_t)], np.int64)
        genomes.order[0] = np.lexsort((np.arange(n_t), ends, starts)).astype(np.int16)
        for (t, u), var in self.assign.items():
            if value.boolean_value(var):
                genomes.assign[0, t, u] = True
                genomes.sensor[0, t, u] = core.sensor[t, u]
        for u, arcs in enumerate(self.arcs):
            for (a, b), var in arcs.items():
                if not value.boolean_value(var):
                    continue
                profile = int(core.leg_profile[u, a, b])
                if b == base:
                    genomes.return_profile[0, u] = profile
                else:
                    genomes.path_profile[0, b, u] = profile
            accepting = [g for g in range(core.n_gcs) if (u, g) in self.control]
            chosen = [g for g in accepting if value.boolean_value(self.control[u, g])]
            if chosen:
                genomes.gcs[0, u] = chosen[0]
            else:
                pool = accepting or list(range(core.n_gcs))
                genomes.gcs[0, u] = min(pool, key=lambda g: core.gcs_distance[u, g])
        return genomes


def _order_allowed(core: Core, u: int, a: int, b: int) -> bool:
    """Whether u can fly task b right after a as the windows allow: a's earliest end (its
    window's opening, its shortest duration) plus the leg, no later than b's latest start.
    Only the seed model drops the other arcs (the check's windows are assumptions that may be
    switched off); on generated 48-task missions this keeps about a third of the arcs."""
    base = core.n_tasks
    if a == base or b == base:
        return True
    hi = int(core.window_hi_ticks[b])
    if hi < 0:
        return True
    earliest_end = int(core.window_lo_ticks[a]) + int(core.duration_ticks[a, int(core.k_max[a])])
    latest_start = hi - int(core.duration_ticks[b, int(core.k_max[b])])
    return earliest_end + int(core.leg_ticks[u, a, b]) <= latest_start


def _relation(relation: Relation, sa: LinearExpr, ea: LinearExpr, sb: LinearExpr, eb: LinearExpr) -> list[cp_model.BoundedLinearExpression | bool]:
    """`a relation b` as linear constraints (docs/MODEL.md, the table of relations)."""
    gap = GAP_TICKS
    if relation is Relation.BEFORE:
        return [sb >= ea]
    if relation is Relation.MEETS:
        return [sb == ea]
    if relation is Relation.OVERLAPS:
        return [sb >= sa + gap, ea >= sb + gap, eb >= ea + gap]
    if relation is Relation.STARTS:
        return [sa == sb]
    if relation is Relation.DURING:
        return [sa >= sb, ea <= eb]
    if relation is Relation.FINISHES:
        return [ea == eb]
    return [sa == sb, ea == eb]


def _relation_bounds(relation: Relation, sa: LinearExpr, ea: LinearExpr, da: LinearExpr, sb: LinearExpr,
                     eb: LinearExpr, db: LinearExpr, a: int, b: int) -> list[tuple[int, LinearExpr]]:
    """The kernel's propagation edges of one relation as (task, lower bound on its start)
    (common.fitness.kernel.schedule)."""
    gap = GAP_TICKS
    if relation is Relation.BEFORE:
        return [(b, ea)]
    if relation is Relation.MEETS:
        return [(b, ea), (a, sb - da)]
    if relation is Relation.OVERLAPS:
        return [(b, sa + gap), (a, sb + gap - da), (b, ea - db + gap)]
    if relation is Relation.STARTS:
        return [(b, sa), (a, sb)]
    if relation is Relation.DURING:
        return [(a, sb), (b, ea - db)]
    if relation is Relation.FINISHES:
        return [(b, ea - db), (a, eb - da)]
    return [(b, sa), (a, sb), (b, ea - db), (a, eb - da)]
