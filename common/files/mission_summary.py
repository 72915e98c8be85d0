"""What `wrnsga validate` reports about a mission: counts, the paper's search-space sizes
(section 3.1, "Encoding", one formula per allele) and the loader's warnings."""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

from common.errors import Problem
from common.files.mission_file import mission_warnings
from common.mission.model import Mission

__all__ = ["ALLELES", "allele_space_sizes", "search_space_size", "log10_int", "MissionSummary", "summarize"]

# The six alleles, named as the fields of `common.mission.encoding.Genomes`.
ALLELES = ("assign", "path_profile", "sensor", "order", "gcs", "return_profile")


def allele_space_sizes(mission: Mission) -> dict[str, int]:
    """Each allele's search-space size as the paper's section 3.1 gives it, as exact ints.

    With T tasks of which T_MU are multi-UAV, U UAVs and G GCSs:
      assign          U^(T - T_MU) x (2^U - 1)^T_MU
      path_profile    2^(T - T_MU) x (2^(U+1) - 2)^T_MU
      sensor          prod over single-UAV tasks of s_t x prod over multi-UAV tasks of sum_{i=1..U} s_t^i
      order           T!
      gcs             G^U
      return_profile  2^U
    The paper assumes every vehicle has s sensors; here s_t is each task's actual count, the
    number of sensor types that can do task t (`len(task.sensors)`), so the formula is the
    paper's whenever every task accepts s sensor types.
    """
    n_tasks = len(mission.tasks)
    n_multi = sum(1 for t in mission.tasks if t.multi_uav)
    n_single = n_tasks - n_multi
    n_uavs = len(mission.uavs)
    n_gcs = len(mission.ground_stations)
    sensor = 1
    for task in mission.tasks:
        s = len(task.sensors)
        sensor *= sum(s**i for i in range(1, n_uavs + 1)) if task.multi_uav else s
    return {
        "assign": n_uavs**n_single * (2**n_uavs - 1) ** n_multi,
        "path_profile": 2**n_single * (2 ** (n_uavs + 1) - 2) ** n_multi,
        "sensor": sensor,
        "order": math.factorial(n_tasks),
        "gcs": n_gcs**n_uavs,
        "return_profile": 2**n_uavs,
    }


def search_space_size(mission: Mission) -> int:
    """The total search-space size: the product of the six allele sizes (paper, section 3.1)."""
    return math.prod(allele_space_sizes(mission).values())


def log10_int(value: int) -> float:
    """log10 of a non-negative int of any size (-inf for 0)."""
    return math.log10(value) if value > 0 else float("-inf")


@dataclass(frozen=True, slots=True)
class MissionSummary:
    """The facts `validate` prints about a valid mission."""

    name: str
    n_tasks: int
    n_multi_uav_tasks: int
    uavs_by_type: dict[str, int]
    n_ground_stations: int
    n_no_fly_zones: int
    n_time_dependencies: int
    n_vehicle_dependencies: int
    space_sizes: dict[str, int]
    warnings: tuple[Problem, ...]

    @property
    def n_uavs(self) -> int:
        return sum(self.uavs_by_type.values())

    @property
    def total_space_size(self) -> int:
        return math.prod(self.space_sizes.values())

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form; sizes stay exact ints, with their log10 alongside."""
        return {
            "name": self.name,
            "tasks": self.n_tasks,
            "multi_uav_tasks": self.n_multi_uav_tasks,
            "uavs": self.n_uavs,
            "uavs_by_type": dict(self.uavs_by_type),
            "ground_stations": self.n_ground_stations,
            "no_fly_zones": self.n_no_fly_zones,
            "time_dependencies": self.n_time_dependencies,
            "vehicle_dependencies": self.n_vehicle_dependencies,
            "search_space": {
                "alleles": dict(self.space_sizes),
                "total": self.total_space_size,
                "total_log10": log10_int(self.total_space_size) if self.total_space_size > 0 else None,
            },
            "warnings": [{"path": w.path, "message": w.message} for w in self.warnings],
        }


def summarize(mission: Mission) -> MissionSummary:
    """Counts, search-space sizes and warnings of a mission."""
    return MissionSummary(
        name=mission.name,
        n_tasks=len(mission.tasks),
        n_multi_uav_tasks=sum(1 for t in mission.tasks if t.multi_uav),
        uavs_by_type=dict(Counter(u.type for u in mission.uavs)),
        n_ground_stations=len(mission.ground_stations),
        n_no_fly_zones=len(mission.no_fly_zones),
        n_time_dependencies=len(mission.time_dependencies),
        n_vehicle_dependencies=len(mission.vehicle_dependencies),
        space_sizes=allele_space_sizes(mission),
        warnings=tuple(mission_warnings(mission)),
    )
