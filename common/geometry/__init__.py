"""The mission in its local plane: projection, grown no-fly zones, exact shortest routes
(visibility graph, Theta* for comparison), terrain and the GCS viewsheds (docs/MODEL.md, "How a plan flies").
"""

# Each module's __all__ is its public part; the package re-exports them all, each on first use
# (common/lazy.py), so importing one submodule does not import the others.
from common.lazy import reexport

__getattr__, __dir__ = reexport(__name__, (
    "projection",
    "plane",
    "obstacles",
    "thetastar",
    "routes",
    "terrain",
    "horizon",
    "clearance",
))
