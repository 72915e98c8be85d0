"""The survival rule of the engine (`common.search.survival`): NSGA-II's as a `Survival`."""
from __future__ import annotations

import numpy as np

from common.search.nsga2 import rank_and_crowding, survive
from common.search.survival import nsga2_survival


def test_nsga2_survival_is_the_nsga2_survival_with_its_tournament_keys() -> None:
    """Worked by hand (2 objectives): valid plans 0-3, (1, 3) and (3, 1) non-dominated, (2, 3.5)
    dominated by (1, 3), (3, 4) by (2, 3.5): fronts {1, 3}, {0}, {2}; plan 4
    invalid (1 violation), plan 5 invalid (3). Keeping 4: front 0 (both extremes, crowding inf),
    then plan 0 (front 1) and plan 2 (front 2); the invalid ones never. The keys handed to the
    tournament are those plans' rank and crowding."""
    objectives = np.array([[2.0, 3.5], [1.0, 3.0], [3.0, 4.0], [3.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
    violations = np.array([0, 0, 0, 0, 1, 3])
    survivors = nsga2_survival(objectives, violations, 4)
    assert survivors.indices.tolist() == [1, 3, 0, 2]
    assert survivors.rank.tolist() == [0, 0, 1, 2]
    assert np.isinf(survivors.crowding[:2]).all()
    rank, crowding = rank_and_crowding(objectives, violations)
    np.testing.assert_array_equal(survivors.indices, survive(objectives, violations, 4))
    np.testing.assert_array_equal(survivors.rank, rank[survivors.indices])
    keep6 = nsga2_survival(objectives, violations, 6)
    assert keep6.indices.tolist()[4:] == [4, 5] and keep6.rank.tolist()[4:] == [3, 4]
