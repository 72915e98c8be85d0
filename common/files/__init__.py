"""Mission and plan files: reading, validating (JSON Schema, then meaning) and writing
`wrnsga-mission/1` and `wrnsga-plan/1`, the summary `wrnsga validate` prints, and missions
built from and exported to GIS files (GeoJSON features, a fleet file, a GeoTIFF DEM).
"""

# Each module's __all__ is its public part; the package re-exports them all, each on first use
# (common/lazy.py), so importing one submodule does not import the others.
from common.lazy import reexport

__getattr__, __dir__ = reexport(__name__, (
    "json_checks",
    "mission_file",
    "plan_file",
    "mission_summary",
    "fleet_file",
    "gis_features",
    "dem",
    "gis_mission",
))
