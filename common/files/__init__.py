"""Mission and plan files: reading, validating (JSON Schema, then meaning) and writing
`wrnsga-mission/1` and `wrnsga-plan/1`, the summary `wrnsga validate` prints, and missions
built from and exported to GIS files (GeoJSON features, a fleet file, a GeoTIFF DEM).
"""

# Each module's __all__ is its public part; the package re-exports them all.
from . import mission_file as _mission_file
from . import plan_file as _plan_file
from . import mission_summary as _mission_summary
from . import fleet_file as _fleet_file
from . import gis_features as _gis_features
from . import dem as _dem
from . import gis_mission as _gis_mission
from .mission_file import *  # noqa: F403
from .plan_file import *  # noqa: F403
from .mission_summary import *  # noqa: F403
from .fleet_file import *  # noqa: F403
from .gis_features import *  # noqa: F403
from .dem import *  # noqa: F403
from .gis_mission import *  # noqa: F403

__all__ = [
    *_mission_file.__all__,
    *_plan_file.__all__,
    *_mission_summary.__all__,
    *_fleet_file.__all__,
    *_gis_features.__all__,
    *_dem.__all__,
    *_gis_mission.__all__,
]
