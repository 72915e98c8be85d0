"""What a run hands to people: its output files, GeoJSON routes, autopilot missions
(QGroundControl plans, WPL waypoint files, KML), statistics of strategy studies and the choice
of a few plans for an operator, and time to target from an archive log.
"""

# Each module's __all__ is its public part; the package re-exports them all, each on first use
# (common/lazy.py), so importing one submodule does not import the others.
from common.lazy import reexport

__getattr__, __dir__ = reexport(__name__, (
    "outputs",
    "geojson",
    "survey",
    "autopilot",
    "qgc_plan",
    "waypoint_file",
    "kml",
    "statistics",
    "choice",
    "time_to_target",
))
