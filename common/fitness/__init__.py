"""The CSP fitness: per-mission leg tables, the compiled kernel, the evaluator and a plan's
flight as timed trajectories, and the mission's default archive resolutions (docs/MODEL.md,
"Constraints", "The seven objectives", "Archives and stopping").
"""

# Each module's __all__ is its public part; the package re-exports them all, each on first use
# (common/lazy.py), so importing one submodule does not import the others.
from common.lazy import reexport

__getattr__, __dir__ = reexport(__name__, (
    "tables",
    "evaluator",
    "trajectory",
    "scales",
    "violations",
))
