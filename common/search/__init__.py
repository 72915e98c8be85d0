"""WRNSGA-II's search: the search space, weighted strategies and generator, variation operators,
NSGA-II survival (and the survival step as a swappable rule), Pareto filtering, the archives
(full and epsilon) and hypervolume (paper section 3; docs/MODEL.md).
"""

# Each module's __all__ is its public part; the package re-exports them all.
from . import strategies as _strategies
from . import space as _space
from . import weighted as _weighted
from . import uniform as _uniform
from . import operators as _operators
from . import variation as _variation
from . import nsga2 as _nsga2
from . import pareto as _pareto
from . import hypervolume as _hypervolume
from . import epsilon_archive as _epsilon_archive
from . import plan_archive as _plan_archive
from . import survival as _survival
from .strategies import *  # noqa: F403
from .space import *  # noqa: F403
from .weighted import *  # noqa: F403
from .uniform import *  # noqa: F403
from .operators import *  # noqa: F403
from .variation import *  # noqa: F403
from .nsga2 import *  # noqa: F403
from .pareto import *  # noqa: F403
from .hypervolume import *  # noqa: F403
from .epsilon_archive import *  # noqa: F403
from .plan_archive import *  # noqa: F403
from .survival import *  # noqa: F403

__all__ = [
    *_strategies.__all__,
    *_space.__all__,
    *_weighted.__all__,
    *_uniform.__all__,
    *_operators.__all__,
    *_variation.__all__,
    *_nsga2.__all__,
    *_pareto.__all__,
    *_hypervolume.__all__,
    *_epsilon_archive.__all__,
    *_plan_archive.__all__,
    *_survival.__all__,
]
