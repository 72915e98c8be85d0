"""What a run hands to people: its output files, GeoJSON routes, autopilot missions
(QGroundControl plans, WPL waypoint files, KML), statistics of strategy studies and the choice
of a few plans for an operator, and time to target from an archive log.
"""

# Each module's __all__ is its public part; the package re-exports them all.
from . import outputs as _outputs
from . import geojson as _geojson
from . import survey as _survey
from . import autopilot as _autopilot
from . import qgc_plan as _qgc_plan
from . import waypoint_file as _waypoint_file
from . import kml as _kml
from . import statistics as _statistics
from . import choice as _choice
from . import time_to_target as _time_to_target
from .outputs import *  # noqa: F403
from .geojson import *  # noqa: F403
from .survey import *  # noqa: F403
from .autopilot import *  # noqa: F403
from .qgc_plan import *  # noqa: F403
from .waypoint_file import *  # noqa: F403
from .kml import *  # noqa: F403
from .statistics import *  # noqa: F403
from .choice import *  # noqa: F403
from .time_to_target import *  # noqa: F403

__all__ = [
    *_outputs.__all__,
    *_geojson.__all__,
    *_survey.__all__,
    *_autopilot.__all__,
    *_qgc_plan.__all__,
    *_waypoint_file.__all__,
    *_kml.__all__,
    *_statistics.__all__,
    *_choice.__all__,
    *_time_to_target.__all__,
]
