"""Mission and plan files: reading, validating (JSON Schema, then meaning) and writing
`wrnsga-mission/1` and `wrnsga-plan/1`, and the summary `wrnsga validate` prints.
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
]
