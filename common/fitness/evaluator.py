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
    violations (N, 13) int32 per family in `FAMILIES` order."""

    objectives: np.ndarray
    violations: np.ndarray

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

    @classmethod
    def of(cls, mission: Mission, route_method: RouteMethod = "visibility") -> "Fitness":
        """Build the tables of `mission`; routes exact (visibility graph) or by Theta* (the
        paper's planner, on a 1 NM grid: slower, and its routes are never shorter)."""
        began = time.perf_counter()
        space = SearchSpace.of(mission)
        tables, routes, geometry, terrain = build_tables(mission, space, route_method=route_method)
        return cls(mission, space, geometry, terrain, routes, tables, time.perf_counter() - began)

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
        """Score N plans: objectives (N, 7) and violation counts (N, 13), on `threads` threads
        (the same results bit for bit for any count, `common.fitness.parallel`)."""
        n = len(genomes)
        objectives = np.zeros((n, kernel.N_OBJECTIVES))
        violations = np.zeros((n, kernel.N_FAMILIES), dtype=np.int32)
        if n:
            run_sliced(kernel.evaluate_batch, self.tables, (*self._genes(genomes), objectives, violations), threads)
        return Evaluation(objectives, violations)

    def timeline(self, genomes: Genomes, i: int = 0) -> dict[str, object]:
        """Plan i flown: per used UAV its take-off, each task's departure, start and end, its
        landing and the fuel left (s since mission start, kg), plus objectives and violations."""
        genes = [g[i] for g in self._genes(genomes)]
        n_t, n_u = self.space.n_tasks, self.space.n_uavs
        objectives = np.zeros(kernel.N_OBJECTIVES)
        violations = np.zeros(kernel.N_FAMILIES, dtype=np.int32)
        start, end = np.zeros(n_t), np.zeros(n_t)
        depart = np.zeros((n_t, n_u))
        takeoff, landing, fuel_used = np.zeros(n_u), np.zeros(n_u), np.zeros(n_u)
        risk_factors = np.zeros(4)
        kernel.evaluate_plan(self.tables, *genes, objectives, violations, start, end, depart,
                             takeoff, landing, fuel_used, risk_factors)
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
        return {
            "valid": total == 0,
            "violations": {"total": total, "by_family": {f: int(v) for f, v in zip(FAMILIES, violations)}},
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
