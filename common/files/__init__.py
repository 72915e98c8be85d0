"""Mission and plan files: reading, validating (JSON Schema, then meaning) and writing
`wrnsga-mission/1` and `wrnsga-plan/1`, the summary `wrnsga validate` prints, and missions
built from and exported to GIS files (GeoJSON features, a fleet file, a GeoTIFF DEM).
"""

from .mission_file import (
    DEFAULT_ANTENNA_FT,
    json_path,
    read_json,
    schema_problems,
    non_finite_problems,
    load_mission,
    mission_from_dict,
    mission_to_dict,
    mission_warnings,
)
from .plan_file import (
    PLAN_FORMAT,
    plan_from_dict,
    load_plan,
    plan_to_dict,
    write_plan,
)
from .mission_summary import (
    ALLELES,
    allele_space_sizes,
    search_space_size,
    log10_int,
    MissionSummary,
    summarize,
)
from .fleet_file import (
    FLEET_FORMAT,
    UavSpec,
    Fleet,
    FleetUav,
    fleet_from_dict,
    load_fleet,
    fleet_to_dict,
)
from .gis_features import (
    Role,
    GisFeature,
    ROLE_PROPERTIES,
    features_from_dict,
    mission_features,
)
from .dem import (
    MAX_TERRAIN_NODES,
    TERRAIN_MARGIN_NM,
    VerticalUnit,
    Extent,
    DemReading,
    read_dem,
    dem_bytes,
    write_dem,
)
from .gis_mission import (
    FEATURES_FILE,
    FLEET_FILE,
    TERRAIN_FILE,
    BuiltMission,
    build_mission,
    export_mission,
)

__all__ = [
    "DEFAULT_ANTENNA_FT",
    "json_path",
    "read_json",
    "schema_problems",
    "non_finite_problems",
    "load_mission",
    "mission_from_dict",
    "mission_to_dict",
    "mission_warnings",
    "PLAN_FORMAT",
    "plan_from_dict",
    "load_plan",
    "plan_to_dict",
    "write_plan",
    "ALLELES",
    "allele_space_sizes",
    "search_space_size",
    "log10_int",
    "MissionSummary",
    "summarize",
    "FLEET_FORMAT",
    "UavSpec",
    "Fleet",
    "FleetUav",
    "fleet_from_dict",
    "load_fleet",
    "fleet_to_dict",
    "Role",
    "GisFeature",
    "ROLE_PROPERTIES",
    "features_from_dict",
    "mission_features",
    "MAX_TERRAIN_NODES",
    "TERRAIN_MARGIN_NM",
    "VerticalUnit",
    "Extent",
    "DemReading",
    "read_dem",
    "dem_bytes",
    "write_dem",
    "FEATURES_FILE",
    "FLEET_FILE",
    "TERRAIN_FILE",
    "BuiltMission",
    "build_mission",
    "export_mission",
]
