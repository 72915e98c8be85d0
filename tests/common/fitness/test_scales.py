"""The epsilon archive's default resolutions (common/fitness/scales.py, docs/MODEL.md)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from common.files.mission_file import load_mission
from common.fitness.evaluator import OBJECTIVES, Fitness
from common.fitness.scales import (
    EPSILON_FRACTION,
    archive_spec_for,
    archive_spec_with,
    default_archive_spec,
    typical_objectives,
)
from common.search.plan_archive import ArchiveKind, ArchiveSpec, nice_resolution

MISSIONS = Path(__file__).resolve().parents[3] / "missions"


@pytest.fixture(scope="module")
def fitness() -> Fitness:
    return Fitness.of(load_mission(MISSIONS / "dataset-04.json"))


def _is_nice(value: float) -> bool:
    mantissa = value / 10 ** math.floor(math.log10(value))
    return any(math.isclose(mantissa, m) for m in (1.0, 2.0, 5.0))


def test_defaults_are_one_percent_of_a_typical_plan_rounded(fitness: Fitness) -> None:
    """Each default is the 1-2-5 rounding of 1 % of the sample's median (never below its floor),
    risk one point and UAVs one UAV, anchors 0; the sample is fixed, so a second Fitness of the
    same mission gets the same defaults."""
    spec = default_archive_spec(fitness)
    typical = typical_objectives(fitness)
    assert spec.kind is ArchiveKind.EPSILON and spec.anchors == (0.0,) * 7
    named = dict(zip(OBJECTIVES, spec.epsilon))
    assert named["risk_pct"] == 1.0 and named["uavs"] == 1.0
    floors = {"cost": 1.0, "makespan_s": 60.0, "fuel_kg": 1.0, "flight_time_s": 60.0, "distance_nm": 1.0}
    for name, floor in floors.items():
        value = typical[OBJECTIVES.index(name)]
        assert named[name] == max(floor, nice_resolution(max(EPSILON_FRACTION * value, floor))), name
        assert _is_nice(named[name])
    again = default_archive_spec(Fitness.of(load_mission(MISSIONS / "dataset-04.json")))
    assert again == spec


def test_a_spec_is_full_given_or_default(fitness: Fitness) -> None:
    """`full` ignores resolutions; given resolutions are kept; none gives the defaults, computed
    once per Fitness."""
    assert archive_spec_for(fitness, "full") == ArchiveSpec.full()
    given = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0)
    assert archive_spec_for(fitness, ArchiveKind.EPSILON, given).epsilon == given
    assert archive_spec_for(fitness, "epsilon") is archive_spec_for(fitness, "epsilon")
    assert np.all(np.asarray(archive_spec_for(fitness, "epsilon").epsilon) > 0)


def test_named_resolutions_replace_only_their_own_defaults(fitness: Fitness) -> None:
    """{"makespan_s": 300} changes makespan's resolution and no other; a full archive takes
    none, an unknown name or archive kind is refused with the valid names."""
    defaults = archive_spec_for(fitness, ArchiveKind.EPSILON)
    spec = archive_spec_with(fitness, "epsilon", {"makespan_s": 300})
    at = OBJECTIVES.index("makespan_s")
    assert spec.epsilon[at] == 300.0
    assert spec.epsilon[:at] + spec.epsilon[at + 1:] == defaults.epsilon[:at] + defaults.epsilon[at + 1:]
    assert archive_spec_with(fitness, "epsilon", None) == defaults
    assert archive_spec_with(fitness, "full", {}).kind is ArchiveKind.FULL
    with pytest.raises(ValueError, match="need the epsilon archive"):
        archive_spec_with(fitness, "full", {"fuel_kg": 5})
    with pytest.raises(ValueError, match="objectives are cost, makespan_s"):
        archive_spec_with(fitness, "epsilon", {"fuel": 5})
    with pytest.raises(ValueError, match="epsilon or full"):
        archive_spec_with(fitness, "boxes", None)
