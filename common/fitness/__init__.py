"""The CSP fitness: per-mission leg tables, the compiled kernel, the evaluator and a plan's
flight as timed trajectories, and the mission's default archive resolutions (docs/MODEL.md,
"Constraints", "The seven objectives", "Archives and stopping").
"""

# Each module's __all__ is its public part; the package re-exports them all.
from . import tables as _tables
from . import evaluator as _evaluator
from . import trajectory as _trajectory
from . import scales as _scales
from . import violations as _violations
from .tables import *  # noqa: F403
from .evaluator import *  # noqa: F403
from .trajectory import *  # noqa: F403
from .scales import *  # noqa: F403
from .violations import *  # noqa: F403

__all__ = [
    *_tables.__all__,
    *_evaluator.__all__,
    *_trajectory.__all__,
    *_scales.__all__,
    *_violations.__all__,
]
