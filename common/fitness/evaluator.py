"""The CSP fitness (paper section 2.1, docs/MODEL.md "Constraints" and "Objectives"): the Python face
of the compiled kernel in `common.fitness.kernel`, built once per mission."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from common.fitness import kernel
from common.fitness.parallel import run_sliced
from common.mission.encoding import Genomes
from common.geometry.plane import MissionGeometry
from common.mission.model import Mission
from common.geometry.routes import RouteMethod, Routes
from common.search.space import SearchSpace
from common.fitness.tables import KernelTables, build_tables
from common.fitness.violations import describe_log, total_violation, violation_scales
from common.geometry.terrain import TerrainModel

__all__ = ["OBJECTIVES", "FAMILIES", "RISK_FACTORS", "Evaluation", "Fitness"]

OBJECTIVES: tuple[str, ...] = (
    "cost", "makespan_s", "risk_pct", "uavs", "fuel_kg", "flight_time_s", "distance_nm",
)
FAMILIES: tuple[str, ...] = (
    "sensor", "temporal", "vehicle", "gcs_type", "gcs_capacity", "gcs_range", "path",
    "altitude", "ground", "separation", "fuel", "flight_time", "range",
)


RISK_FACTORS: tuple[str, ...] = ("low_fuel", "near_ground", "out_of_sight", "near_others")


@dataclass(frozen=True, slots=True)
class Evaluation:
    """objectives (N, 7) float64 in `OBJECTIVES` order (risk NaN for invalid plans);
    violations (N, 13) int32 per family in `FAMILIES` order; amounts (N, 13) float64, how
    much each family is broken by in its unit (`common.fitness.violations.FAMILY_UNITS`);
    cv (N,) float64, the total constraint violation (0 for valid plans, docs/MODEL.md
    section 5)."""

    objectives: np.ndarray
    violations: np.ndarray
    amounts: np.ndarray
    cv: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """(N,) int32: the paper's fitness of an invalid plan, its violation count."""
        return self.violations.sum(axis=1, dtype=np.int32)

    @property
    def valid(self) -> np.ndarray:
        return self.total == 0


@dataclass(frozen=True, slots=True)
class Fitness:
    """Everything needed to score plans of one mission; `evaluate` is pure and does no I/O."""

    mission: Mission
    space: SearchSpace
    geometry: MissionGeometry
    terrain: TerrainModel
    routes: Routes
    tables: KernelTables
    precompute_s: float
    violation_scales: np.ndarray
    """(13,) the amount of each family worth one unit of cv (`violation_scales`)."""

    @classmethod
    def of(cls, mission: Mission, route_method: RouteMethod = "visibility") -> "Fitness":
        """Build the tables of `mission`; routes exact (visibility graph) or by Theta* (the
        paper's planner, on a 1 NM grid: slower, and its routes are never shorter)."""
        began = time.perf_counter()
        space = SearchSpace.of(mission)
        tables, routes, geometry, terrain = build_tables(mission, space, route_method=route_method)
        return cls(mission, space, geometry, terrain, routes, tables, time.perf_counter() - began,
                   violation_scales(tables))

    def _genes(self, genomes: Genomes) -> tuple[np.ndarray, ...]:
        problems = genomes.shape_problems(
            self.space.n_tasks, self.space.n_uavs, self.space.n_gcs, self.space.n_sensor_types
        )
        if problems:
            raise ValueError("genomes do not fit this mission: " + "; ".join(problems))
        return (
            np.ascontiguousarray(genomes.assign),
            np.ascontiguousarray(genomes.path_profile, dtype=np.int64),
            np.ascontiguousarray(genomes.sensor, dtype=np.int64),
            np.ascontiguousarray(genomes.order, dtype=np.int64),
            np.ascontiguousarray(genomes.gcs, dtype=np.int64),
            np.ascontiguousarray(genomes.return_profile, dtype=np.int64),
        )

    def evaluate(self, genomes: Genomes, threads: int = 1) -> Evaluation:
        """Score N plans: objectives (N, 7), violation counts and amounts (N, 13), cv (N,), on
        `threads` threads (the same results bit for bit for any count, `common.fitness.parallel`)."""
        n = len(genomes)
        objectives = np.zeros((n, kernel.N_OBJECTIVES))
        violations = np.zeros((n, kernel.N_FAMILIES), dtype=np.int32)
        amounts = np.zeros((n, kernel.N_FAMILIES))
        if n:
            run_sliced(kernel.evaluate_batch, self.tables, (*self._genes(genomes), objectives, violations, amounts),
                       threads)
        return Evaluation(objectives, violations, amounts, total_violation(violations, amounts, self.violation_scales))

    def _log_rows(self) -> int:
        """Rows enough for every violation instance a plan of this mission can have."""
        t, u, g = self.space.n_tasks, self.space.n_uavs, self.space.n_gcs
        tb = self.tables
        return int(tb.dep_a.shape[0] + tb.vdep_a.shape[0] + g + 3 * t * u + 3 * t + 8 * u + u * u + 1)

    def timeline(self, genomes: Genomes, i: int = 0) -> dict[str, object]:
        """Plan i flown: per used UAV its take-off, each task's departure, start and end, its
        landing and the fuel left (s since mission start, kg), plus objectives and violations:
        counts and amounts by family, cv, and every instance named (docs/MODEL.md section 5)."""
        genes = [g[i] for g in self._genes(genomes)]
        n_t, n_u = self.space.n_tasks, self.space.n_uavs
        objectives = np.zeros(kernel.N_OBJECTIVES)
        violations = np.zeros(kernel.N_FAMILIES, dtype=np.int32)
        amounts = np.zeros(kernel.N_FAMILIES)
        log = np.zeros((self._log_rows(), kernel.LOG_COLUMNS))
        n_log = np.zeros(1, dtype=np.int64)
        start, end = np.zeros(n_t), np.zeros(n_t)
        depart = np.zeros((n_t, n_u))
        takeoff, landing, fuel_used = np.zeros(n_u), np.zeros(n_u), np.zeros(n_u)
        risk_factors = np.zeros(4)
        kernel.evaluate_plan(self.tables, *genes, objectives, violations, amounts, log, n_log, start, end,
                             depart, takeoff, landing, fuel_used, risk_factors)
        assert n_log[0] <= log.shape[0], "violation log too short"
        assign, order = genes[0], genes[3]
        uavs = []
        for u, uav in enumerate(self.mission.uavs):
            tasks = [int(t) for t in order if assign[t, u]]
            if not tasks:
                continue
            uavs.append({
                "uav": uav.id,
                "gcs": self.mission.ground_stations[int(genes[4][u])].id,
                "takeoff_s": float(takeoff[u]),
                "tasks": [
                    {"task": self.mission.tasks[t].id, "departure_s": float(depart[t, u]),
                     "start_s": float(start[t]), "end_s": float(end[t])}
                    for t in tasks
                ],
                "landing_s": float(landing[u]),
                "fuel_used_kg": float(fuel_used[u]),
                "fuel_left_kg": float(uav.fuel_kg - fuel_used[u]),
            })
        total = int(violations.sum())
        cv = total_violation(violations[None, :], amounts[None, :], self.violation_scales)[0]
        return {
            "valid": total == 0,
            "violations": {
                "total": total,
                "by_family": {f: int(v) for f, v in zip(FAMILIES, violations)},
                "amounts": {f: float(a) for f, a in zip(FAMILIES, amounts) if a > 0},
                "cv": float(cv),
                "instances": describe_log(self.mission, assign, start, end, log[: int(n_log[0])]),
            },
            "objectives": {
                name: (None if np.isnan(value) else (int(value) if name == "uavs" else float(value)))
                for name, value in zip(OBJECTIVES, objectives)
            },
            "risk_factors_pct": {
                name: (None if np.isnan(value) else float(value))
                for name, value in zip(RISK_FACTORS, risk_factors)
            },
            "timeline": uavs,
        }
