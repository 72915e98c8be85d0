"""The mission in its local plane: projection, grown no-fly zones, exact shortest routes
(visibility graph, Theta* for comparison), terrain and the GCS viewsheds (docs/MODEL.md, "How a plan flies").
"""

from .projection import (
    EARTH_RADIUS_NM,
    LocalProjection,
    geodesic_nm,
)
from .plane import (
    NFZ_QUAD_SEGMENTS,
    MissionGeometry,
    grow_no_fly_zone,
)
from .obstacles import (
    ObstacleIndex,
)
from .thetastar import (
    theta_star_route,
)
from .routes import (
    RouteMethod,
    Routes,
    polyline_length_nm,
    shortest_routes,
)
from .terrain import (
    MAX_GRID_NODES,
    MAX_GRID_SPACING_NM,
    TerrainModel,
    grid_elevation_ft,
    grid_line_of_sight,
)
from .horizon import (
    HORIZON_AZIMUTHS,
    HORIZON_DR_NM,
    gcs_horizons,
    horizon_envelope,
    horizon_visible,
)
from .clearance import (
    path_clear,
)

__all__ = [
    "EARTH_RADIUS_NM",
    "LocalProjection",
    "geodesic_nm",
    "NFZ_QUAD_SEGMENTS",
    "MissionGeometry",
    "grow_no_fly_zone",
    "ObstacleIndex",
    "theta_star_route",
    "RouteMethod",
    "Routes",
    "polyline_length_nm",
    "shortest_routes",
    "MAX_GRID_NODES",
    "MAX_GRID_SPACING_NM",
    "TerrainModel",
    "grid_elevation_ft",
    "grid_line_of_sight",
    "HORIZON_AZIMUTHS",
    "HORIZON_DR_NM",
    "gcs_horizons",
    "horizon_envelope",
    "horizon_visible",
    "path_clear",
]
