"""The CSP fitness: per-mission leg tables, the compiled kernel, the evaluator and a plan's
flight as timed trajectories (docs/MODEL.md, "Constraints", "The seven objectives").
"""

from .tables import (
    FEET_PER_NM,
    RELATION_CODES,
    KernelTables,
    build_tables,
    leg_trajectory,
)
from .evaluator import (
    OBJECTIVES,
    FAMILIES,
    RISK_FACTORS,
    Evaluation,
    Fitness,
)
from .trajectory import (
    Segment,
    UavTrajectory,
    plan_trajectories,
)

__all__ = [
    "FEET_PER_NM",
    "RELATION_CODES",
    "KernelTables",
    "build_tables",
    "leg_trajectory",
    "OBJECTIVES",
    "FAMILIES",
    "RISK_FACTORS",
    "Evaluation",
    "Fitness",
    "Segment",
    "UavTrajectory",
    "plan_trajectories",
]
