"""The mission and its plans as data: immutable mission records (`wrnsga-mission/1`) and the
six-allele plan encoding of a whole population (docs/MODEL.md, "The mission file", "The plan").
"""

from .model import (
    MISSION_FORMAT,
    LonLat,
    ClimbProfile,
    CruiseProfile,
    Profiles,
    Sensor,
    Uav,
    GroundStation,
    Zone,
    Task,
    NoFlyZone,
    Relation,
    TimeDependency,
    VehicleRelation,
    VehicleDependency,
    Terrain,
    Settings,
    Mission,
)
from .encoding import (
    PROFILE_MIN,
    PROFILE_MAX,
    PROFILE_NAMES,
    Genomes,
    PlanBatch,
)

__all__ = [
    "MISSION_FORMAT",
    "LonLat",
    "ClimbProfile",
    "CruiseProfile",
    "Profiles",
    "Sensor",
    "Uav",
    "GroundStation",
    "Zone",
    "Task",
    "NoFlyZone",
    "Relation",
    "TimeDependency",
    "VehicleRelation",
    "VehicleDependency",
    "Terrain",
    "Settings",
    "Mission",
    "PROFILE_MIN",
    "PROFILE_MAX",
    "PROFILE_NAMES",
    "Genomes",
    "PlanBatch",
]
