"""The mission in its local plane: projection, grown no-fly zones, exact shortest routes
(visibility graph, Theta* for comparison), terrain and the GCS viewsheds (docs/MODEL.md, "How a plan flies").
"""

# Each module's __all__ is its public part; the package re-exports them all.
from . import projection as _projection
from . import plane as _plane
from . import obstacles as _obstacles
from . import thetastar as _thetastar
from . import routes as _routes
from . import terrain as _terrain
from . import horizon as _horizon
from . import clearance as _clearance
from .projection import *  # noqa: F403
from .plane import *  # noqa: F403
from .obstacles import *  # noqa: F403
from .thetastar import *  # noqa: F403
from .routes import *  # noqa: F403
from .terrain import *  # noqa: F403
from .horizon import *  # noqa: F403
from .clearance import *  # noqa: F403

__all__ = [
    *_projection.__all__,
    *_plane.__all__,
    *_obstacles.__all__,
    *_thetastar.__all__,
    *_routes.__all__,
    *_terrain.__all__,
    *_horizon.__all__,
    *_clearance.__all__,
]
