"""The coordinator's global epsilon archive widens past the run's cap as an island's does
(coordinator/state.py with `archive_max_plans`), and a checkpoint keeps its widened boxes."""
from __future__ import annotations

import numpy as np
from samples import DIMS, valid_plans

from common.search.plan_archive import ArchiveKind, ArchiveSpec, PlanArchive
from coordinator.state import RunState, StopRule

NAMES = ("cost", "makespan_s", "risk_pct", "uavs", "fuel_kg", "flight_time_s", "distance_nm")
SPEC = ArchiveSpec(ArchiveKind.EPSILON, (0.02,) * 7, (0.0,) * 7)


def test_the_global_archive_widens_like_a_plan_archive_and_a_checkpoint_keeps_it() -> None:
    plans = valid_plans(300, 11)
    state = RunState(StopRule(), 1, None, 0.0, SPEC, archive_max_plans=20)
    alone = PlanArchive(SPEC, 20)
    for part in np.array_split(np.arange(300), 3):
        state.merge(plans.take(part))
        alone.offer(plans.take(part), 1)  # the round in progress: none has ended
    assert state.front is not None and len(state.front) <= 20
    summary = state.archive_summary(NAMES)
    assert summary["widenings"] == alone.as_summary(NAMES)["widenings"] != []
    np.testing.assert_array_equal(state.front.objectives, alone.front().objectives)  # type: ignore[union-attr]
    restored = RunState(StopRule(), 1, None, 0.0, SPEC, archive_max_plans=20)
    restored.restore(state.snapshot(1.0), DIMS, 1.0)
    assert restored.archive_summary(NAMES) == summary
    more = valid_plans(100, 12)
    state.merge(more)
    restored.merge(more)
    np.testing.assert_array_equal(state.front.objectives, restored.front.objectives)  # type: ignore[union-attr]


def test_without_a_cap_the_global_archive_never_widens() -> None:
    state = RunState(StopRule(), 1, None, 0.0, SPEC)
    state.merge(valid_plans(300, 11))
    assert state.archive_summary(NAMES)["widenings"] == [] and len(state.front) > 20  # type: ignore[arg-type]
