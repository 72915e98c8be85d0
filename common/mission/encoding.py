"""The six alleles of a plan (paper section 3.1) as compact numpy arrays, for a whole population.

Indices follow the mission file: task t is `mission.tasks[t]`, UAV u is `mission.uavs[u]`, GCS g
is `mission.ground_stations[g]`, sensor s is `mission.sensor_types[s]`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PROFILE_MIN", "PROFILE_MAX", "PROFILE_NAMES", "Genomes", "PlanBatch"]

PROFILE_MIN = 0  # min_consumption
PROFILE_MAX = 1  # max_speed
PROFILE_NAMES = ("min", "max")

_FIELDS = ("assign", "path_profile", "sensor", "order", "gcs", "return_profile")
_DTYPES = {
    "assign": np.bool_,
    "path_profile": np.uint8,
    "sensor": np.int8,
    "order": np.int16,
    "gcs": np.int16,
    "return_profile": np.uint8,
}


@dataclass(frozen=True, slots=True)
class Genomes:
    """N plans over T tasks and U UAVs.

    assign         (N, T, U) bool   UAVs per task (allele 1)
    path_profile   (N, T, U) uint8  profile flown to each task, 0 = min, 1 = max (allele 2)
    sensor         (N, T, U) int8   sensor type used on each task, -1 where not assigned (allele 3)
    order          (N, T)    int16  permutation of task indices: absolute order (allele 4)
    gcs            (N, U)    int16  GCS controlling each UAV (allele 5)
    return_profile (N, U)    uint8  profile of the flight home (allele 6)
    """

    assign: np.ndarray
    path_profile: np.ndarray
    sensor: np.ndarray
    order: np.ndarray
    gcs: np.ndarray
    return_profile: np.ndarray

    @classmethod
    def empty(cls, n: int, n_tasks: int, n_uavs: int) -> "Genomes":
        return cls(
            assign=np.zeros((n, n_tasks, n_uavs), np.bool_),
            path_profile=np.zeros((n, n_tasks, n_uavs), np.uint8),
            sensor=np.full((n, n_tasks, n_uavs), -1, np.int8),
            order=np.tile(np.arange(n_tasks, dtype=np.int16), (n, 1)),
            gcs=np.zeros((n, n_uavs), np.int16),
            return_profile=np.zeros((n, n_uavs), np.uint8),
        )

    @classmethod
    def concat(cls, parts: "list[Genomes]") -> "Genomes":
        return cls(**{f: np.concatenate([getattr(p, f) for p in parts]) for f in _FIELDS})

    @classmethod
    def from_arrays(cls, arrays: "dict[str, np.ndarray]") -> "Genomes":
        """Build from a mapping of field name to array, casting to the canonical dtypes."""
        return cls(**{f: np.ascontiguousarray(arrays[f], dtype=_DTYPES[f]) for f in _FIELDS})

    def as_arrays(self) -> "dict[str, np.ndarray]":
        return {f: getattr(self, f) for f in _FIELDS}

    def __len__(self) -> int:
        return int(self.assign.shape[0])

    @property
    def n_tasks(self) -> int:
        return int(self.assign.shape[1])

    @property
    def n_uavs(self) -> int:
        return int(self.assign.shape[2])

    def take(self, index: "np.ndarray | list[int] | slice") -> "Genomes":
        return Genomes(**{f: getattr(self, f)[index] for f in _FIELDS})

    def copy(self) -> "Genomes":
        return Genomes(**{f: getattr(self, f).copy() for f in _FIELDS})

    def canonical(self) -> "Genomes":
        """Genes that count for nothing (profiles and sensors of unassigned pairs) set to defaults,
        so that two plans that fly the same have equal arrays."""
        copy = self.copy()
        copy.path_profile[~copy.assign] = PROFILE_MIN
        copy.sensor[~copy.assign] = -1
        return copy

    def keys(self) -> list[bytes]:
        """One hashable key per plan (of its canonical form), to deduplicate fronts."""
        canon = self.canonical()
        n = len(canon)
        flat = [getattr(canon, f).reshape(n, -1).view(np.uint8) for f in _FIELDS]
        return [b"".join(part[i].tobytes() for part in flat) for i in range(n)]

    def shape_problems(self, n_tasks: int, n_uavs: int, n_gcs: int, n_sensor_types: int) -> list[str]:
        """Why these arrays cannot be plans of a mission of these sizes (empty if they can)."""
        problems: list[str] = []
        n = len(self)
        expected = {
            "assign": (n, n_tasks, n_uavs),
            "path_profile": (n, n_tasks, n_uavs),
            "sensor": (n, n_tasks, n_uavs),
            "order": (n, n_tasks),
            "gcs": (n, n_uavs),
            "return_profile": (n, n_uavs),
        }
        for name, shape in expected.items():
            if getattr(self, name).shape != shape:
                problems.append(f"{name}: expected shape {shape}, got {getattr(self, name).shape}")
        if problems:
            return problems
        if n and not (np.sort(self.order, axis=1) == np.arange(n_tasks)).all():
            problems.append("order: every row must be a permutation of the task indices")
        if ((self.gcs < 0) | (self.gcs >= n_gcs)).any():
            problems.append(f"gcs: indices must lie in [0, {n_gcs})")
        if (self.path_profile > 1).any() or (self.return_profile > 1).any():
            problems.append("profiles: must be 0 (min) or 1 (max)")
        used_sensors = self.sensor[self.assign]
        if ((used_sensors < 0) | (used_sensors >= n_sensor_types)).any():
            problems.append(f"sensor: assigned pairs need a sensor index in [0, {n_sensor_types})")
        if n and (self.assign.sum(axis=2) == 0).any():
            problems.append("assign: every task needs at least one UAV")
        return problems


@dataclass(frozen=True, slots=True)
class PlanBatch:
    """Plans with their fitness, as the engine exports them and the wire carries them.

    objectives (N, 7) float64 in the order of `common.fitness.evaluator.OBJECTIVES` (meaningful for valid
    plans only); violations (N,) int32: total constraint violations, 0 for a valid plan; cv (N,)
    float64: the total constraint violation, amounts over the mission's scales (docs/MODEL.md
    section 5), 0 for a valid plan; when not given (plans from before it), the count.
    """

    genomes: Genomes
    objectives: np.ndarray
    violations: np.ndarray
    cv: np.ndarray = None  # type: ignore[assignment]  # filled in __post_init__

    def __post_init__(self) -> None:
        if self.cv is None:
            object.__setattr__(self, "cv", np.asarray(self.violations, dtype=np.float64))

    def __len__(self) -> int:
        return len(self.genomes)

    def take(self, index: "np.ndarray | list[int] | slice") -> "PlanBatch":
        return PlanBatch(self.genomes.take(index), self.objectives[index], self.violations[index], self.cv[index])

    @classmethod
    def concat(cls, parts: "list[PlanBatch]") -> "PlanBatch":
        return cls(
            Genomes.concat([p.genomes for p in parts]),
            np.concatenate([p.objectives for p in parts]),
            np.concatenate([p.violations for p in parts]),
            np.concatenate([p.cv for p in parts]),
        )
