"""The epsilon archive's cap (common/search/plan_archive.py, `max_plans`): past it every
resolution doubles until the archive fits, deterministically, and the widenings are recorded."""
from __future__ import annotations

import numpy as np
import pytest
from samples import valid_plans

from common.mission.encoding import PlanBatch
from epsilon_oracle import epsilon_nondominated
from common.search.plan_archive import (
    WIDEN_FACTOR,
    ArchiveKind,
    ArchiveSpec,
    PlanArchive,
)

NAMES = ("cost", "makespan_s", "risk_pct", "uavs", "fuel_kg", "flight_time_s", "distance_nm")
FINE = ArchiveSpec(ArchiveKind.EPSILON, (0.02,) * 7, (0.0,) * 7)


def _fill(archive: PlanArchive, plans: PlanBatch, parts: int = 4) -> list[int]:
    widened = []
    for step, part in enumerate(np.array_split(np.arange(len(plans)), parts)):
        widened.append(archive.offer(plans.take(part), step).widened)
    return widened


def test_the_archive_widens_past_its_cap_and_records_each_widening() -> None:
    """400 random plans in 4 batches, capped at 20: the archive ends with at most 20 plans, each
    widening doubles every resolution, names its step and the sizes before and after, and the
    summary says so."""
    plans = valid_plans(400, 3)
    uncapped = PlanArchive(FINE)
    _fill(uncapped, plans)
    assert len(uncapped) > 20  # else the test proves nothing
    archive = PlanArchive(FINE, max_plans=20)
    widened = _fill(archive, plans)
    assert len(archive) <= 20 and sum(widened) == len(archive.widenings) >= 1
    for k, widening in enumerate(archive.widenings, start=1):
        assert widening.epsilon == pytest.approx((0.02 * WIDEN_FACTOR**k,) * 7)
        assert widening.plans_before > 20 >= widening.plans_after or k < len(archive.widenings)
    assert [w.step for w in archive.widenings] == sorted(w.step for w in archive.widenings)
    summary = archive.as_summary(NAMES)
    assert summary["max_plans"] == 20 and summary["epsilon"] == dict(zip(NAMES, FINE.epsilon))
    assert summary["final_epsilon"] == dict(zip(NAMES, archive.widenings[-1].epsilon))
    assert len(summary["widenings"]) == len(archive.widenings)  # type: ignore[arg-type]


def test_a_widened_archive_is_the_epsilon_archive_of_its_plans_at_the_wider_boxes() -> None:
    """After the widening the archive holds what the brute-force filter keeps of the plans it
    held, at the final resolutions: one plan per box, no box dominating another."""
    plans = valid_plans(300, 8)
    archive = PlanArchive(FINE, max_plans=15)
    archive.offer(plans, 0)
    front = archive.front()
    assert front is not None and archive.widenings
    epsilon = np.asarray(archive.current_spec.epsilon)
    kept = epsilon_nondominated(front.objectives, epsilon, np.zeros(7))
    assert len(kept) == len(front)


def test_widening_is_deterministic_and_a_cap_never_reached_changes_nothing() -> None:
    plans = valid_plans(300, 5)
    first, second = PlanArchive(FINE, max_plans=25), PlanArchive(FINE, max_plans=25)
    _fill(first, plans), _fill(second, plans)
    assert first.widenings == second.widenings
    np.testing.assert_array_equal(first.front().objectives, second.front().objectives)  # type: ignore[union-attr]
    never, uncapped = PlanArchive(FINE, max_plans=10_000), PlanArchive(FINE)
    _fill(never, plans), _fill(uncapped, plans)
    assert not never.widenings
    np.testing.assert_array_equal(never.front().objectives, uncapped.front().objectives)  # type: ignore[union-attr]


def test_restore_keeps_the_widened_resolutions() -> None:
    """A checkpoint's plans and widenings restore an archive that boxes new plans as the
    widened one does."""
    plans = valid_plans(300, 6)
    archive = PlanArchive(FINE, max_plans=20)
    archive.offer(plans.take(np.arange(200)), 0)
    restored = PlanArchive(FINE, max_plans=20)
    restored.restore(archive.front(), archive.widenings)
    assert restored.current_spec == archive.current_spec
    rest = plans.take(np.arange(200, 300))
    assert archive.offer(rest, 1) == restored.offer(rest, 1)
    np.testing.assert_array_equal(archive.front().objectives, restored.front().objectives)  # type: ignore[union-attr]


def test_a_bad_cap_is_refused() -> None:
    with pytest.raises(ValueError, match="archive_max_plans"):
        PlanArchive(FINE, max_plans=-1)
