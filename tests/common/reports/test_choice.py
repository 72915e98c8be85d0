"""Tests of `common.reports.choice`: scalarisations on hand-made fronts, profiles and explanations."""
from __future__ import annotations

import numpy as np
import pytest

from common.reports.choice import (
    ChoiceMethod,
    ChoiceProfile,
    explain,
    normalise_front,
    parse_weights,
    pick_plans,
    profile_weights,
    scores,
)
from common.fitness.evaluator import OBJECTIVES
from common.search.pareto import non_dominated

# cost, makespan_s, risk_pct, uavs, fuel_kg, flight_time_s, distance_nm
CHEAP = [1000.0, 9000.0, 5.0, 1, 40.0, 9000.0, 200.0]
FAST = [4000.0, 3000.0, 5.0, 3, 120.0, 9000.0, 400.0]
SAFE = [3000.0, 6000.0, 0.0, 2, 90.0, 12000.0, 300.0]
MIDDLE = [2000.0, 5000.0, 2.0, 2, 70.0, 9500.0, 280.0]
DOMINATED = [4500.0, 9500.0, 6.0, 3, 130.0, 13000.0, 450.0]
FRONT = np.array([CHEAP, FAST, SAFE, MIDDLE, DOMINATED])


def test_normalise_front_maps_best_to_zero_and_worst_to_one() -> None:
    """Each objective goes to [0, 1] over the plans; a constant objective maps to 0."""
    z = normalise_front(np.array([[1.0, 5.0], [3.0, 5.0], [2.0, 5.0]]))
    assert z.tolist() == [[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]]


def test_asf_by_hand() -> None:
    """ASF = max_m w_m z_m + rho sum_m w_m z_m with weights summed to 1: for z = (0.5, 0) and
    (0, 1) with w = (1, 1) the scores are 0.25 + rho 0.25 and 0.5 + rho 0.5."""
    s = scores(np.array([[0.5, 0.0], [0.0, 1.0], [1.0, 0.0]]), np.array([1.0, 1.0]), ChoiceMethod.ASF)
    assert s[0] == pytest.approx(0.25 + 1e-4 * 0.25)
    assert s[1] == pytest.approx(0.5 + 1e-4 * 0.5)


def test_topsis_by_hand() -> None:
    """TOPSIS closeness d- / (d+ + d-): z = (0.5, 0.5) with equal weights is halfway: 0.5."""
    s = scores(np.array([[0.5, 0.5], [0.0, 0.0], [1.0, 1.0]]), np.array([1.0, 1.0]), ChoiceMethod.TOPSIS)
    assert s.tolist() == pytest.approx([0.5, 0.0, 1.0])


@pytest.mark.parametrize("method", list(ChoiceMethod))
@pytest.mark.parametrize("profile", list(ChoiceProfile))
def test_picks_are_non_dominated_and_distinct(method: ChoiceMethod, profile: ChoiceProfile) -> None:
    """Every pick is a non-dominated plan, no two picks share an objective vector, best first."""
    front = np.vstack([FRONT, FRONT[:2]])  # duplicates must be offered once
    picks = pick_plans(front, profile_weights(profile), k=10, method=method)
    mask = non_dominated(front)
    assert all(mask[p.position] for p in picks)
    assert len({p.objectives for p in picks}) == len(picks) == 4
    assert [p.score for p in picks] == sorted(p.score for p in picks)


@pytest.mark.parametrize("method", list(ChoiceMethod))
def test_profiles_are_respected(method: ChoiceMethod) -> None:
    """cheap picks the cheapest plan, fast the shortest makespan, safe the lowest risk, lean
    the fewest UAVs, and cheap's pick costs less than fast's."""
    best = {p: pick_plans(FRONT, profile_weights(p), k=1, method=method)[0] for p in ChoiceProfile}
    assert best[ChoiceProfile.CHEAP].position == 0
    assert best[ChoiceProfile.FAST].position == 1
    assert best[ChoiceProfile.SAFE].position == 2
    assert best[ChoiceProfile.LEAN].position == 0
    assert best[ChoiceProfile.CHEAP].objectives[0] < best[ChoiceProfile.FAST].objectives[0]


def test_balanced_prefers_the_compromise() -> None:
    """With equal weights the middle plan, never worst in any objective, wins under ASF."""
    assert pick_plans(FRONT, profile_weights(ChoiceProfile.BALANCED), k=1)[0].position == 3


def test_parse_weights() -> None:
    """Names (full or short) map to their objective; others get 0; bad input is refused."""
    w = parse_weights("cost=2, makespan=1,risk_pct=0.5")
    assert w[OBJECTIVES.index("cost")] == 2 and w[OBJECTIVES.index("makespan_s")] == 1
    assert w[OBJECTIVES.index("risk_pct")] == 0.5 and w.sum() == 3.5
    for bad in ("speed=1", "cost", "cost=-1", "cost=0"):
        with pytest.raises(ValueError):
            parse_weights(bad)


def test_explanation_names_gain_and_loss() -> None:
    """A plan 12 % cheaper and 40 min longer than the median is described in those words."""
    median = np.array([1000.0, 6000.0, 1.0, 2, 50.0, 9000.0, 300.0])
    plan = median.copy()
    plan[0], plan[1] = 880.0, 6000.0 + 2400.0
    text = explain(plan, median, profile_weights(ChoiceProfile.CHEAP))
    assert text == "12 % cheaper than the median plan, 40 min longer"
    assert explain(median, median, np.ones(7)) == "the median plan on every objective"
