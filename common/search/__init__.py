"""WRNSGA-II's search: the search space, weighted strategies and generator, variation operators,
NSGA-II survival (and the survival step as a swappable rule), Pareto filtering, the archives
(full and epsilon) and hypervolume (paper section 3; docs/MODEL.md).
"""

# Each module's __all__ is its public part; the package re-exports them all, each on first use
# (common/lazy.py), so importing one submodule does not import the others.
from common.lazy import reexport

__getattr__, __dir__ = reexport(__name__, (
    "strategies",
    "space",
    "weighted",
    "uniform",
    "operators",
    "variation",
    "nsga2",
    "pareto",
    "hypervolume",
    "epsilon_archive",
    "plan_archive",
    "survival",
))
