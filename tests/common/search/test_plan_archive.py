"""The archive of a search (common/search/plan_archive.py): both kinds keep plans with their
genomes, report progress as docs/MODEL.md defines it, and read back from plain data."""
from __future__ import annotations

import msgpack
import numpy as np
import pytest
from samples import valid_plans

from common.mission.encoding import PlanBatch
from epsilon_oracle import epsilon_nondominated
from common.search.pareto import non_dominated, plan_keys
from common.search.plan_archive import (
    ArchiveKind,
    ArchiveLog,
    ArchiveSpec,
    PlanArchive,
    nice_resolution,
    parse_epsilon,
)

NAMES = ("cost", "makespan_s", "risk_pct", "uavs", "fuel_kg", "flight_time_s", "distance_nm")
COARSE = ArchiveSpec(ArchiveKind.EPSILON, (0.25,) * 7, (0.0,) * 7)


def test_the_epsilon_kind_keeps_the_brute_force_set_with_its_genomes() -> None:
    """Offered in three batches, the epsilon archive holds exactly the plans the brute-force
    sequential epsilon-non-dominated filter picks, each with its own genomes, in box order."""
    plans = valid_plans(120, 4)
    archive = PlanArchive(COARSE)
    for part in (slice(0, 40), slice(40, 80), slice(80, 120)):
        archive.offer(plans.take(np.arange(120)[part]))
    front = archive.front()
    assert front is not None
    expected = epsilon_nondominated(plans.objectives, np.asarray(COARSE.epsilon), np.zeros(7))
    np.testing.assert_array_equal(np.sort(front.objectives, axis=0), np.sort(plans.objectives[expected], axis=0))
    by_key = {bytes(k): i for i, k in enumerate(plan_keys(plans.genomes))}
    for row, key in enumerate(plan_keys(front.genomes)):
        np.testing.assert_array_equal(front.objectives[row], plans.objectives[by_key[bytes(key)]])
    boxes = np.floor(front.objectives / 0.25).astype(np.int64)
    assert [tuple(b) for b in boxes] == sorted(tuple(b) for b in boxes)


def test_progress_is_a_new_box_and_a_replacement_is_not() -> None:
    """A plan in a new box is progress; a plan dominating the incumbent of its box replaces it
    (entered 1) without progress; a dominated plan is refused; invalid plans are refused."""
    archive = PlanArchive(COARSE)
    first = valid_plans(1, 0)
    first = PlanBatch(first.genomes, np.full((1, 7), 0.6), first.violations)
    assert archive.offer(first).progress
    better = PlanBatch(valid_plans(1, 1).genomes, np.full((1, 7), 0.55), np.zeros(1, np.int32))
    change = archive.offer(better)
    assert change.entered == 1 and not change.progress
    np.testing.assert_array_equal(archive.front().objectives, better.objectives)  # type: ignore[union-attr]
    worse = PlanBatch(valid_plans(1, 2).genomes, np.full((1, 7), 0.9), np.zeros(1, np.int32))
    assert archive.would_enter(worse).tolist() == [False] and archive.offer(worse).entered == 0
    with pytest.raises(ValueError, match="valid"):
        archive.offer(PlanBatch(worse.genomes, worse.objectives, np.ones(1, np.int32)))


def test_the_full_kind_is_the_non_dominated_set_and_would_enter_is_a_dry_run() -> None:
    """The full archive holds the non-dominated plans of all offered; `would_enter` predicts
    `offer` without changing the archive."""
    plans = valid_plans(80, 7)
    archive = PlanArchive(ArchiveSpec.full())
    archive.offer(plans.take(np.arange(40)))
    rest = plans.take(np.arange(40, 80))
    predicted = archive.would_enter(rest)
    assert len(archive) == int(non_dominated(plans.objectives[:40]).sum())
    assert archive.offer(rest).entered == int(predicted.sum())
    assert len(archive) == int(non_dominated(plans.objectives).sum())


def test_restore_refills_the_same_archive() -> None:
    """An archive refilled from another's front (a checkpoint) has the same plans, in the same
    order, and answers newcomers the same way."""
    plans = valid_plans(100, 3)
    original = PlanArchive(COARSE)
    original.offer(plans.take(np.arange(60)))
    copy = PlanArchive(COARSE)
    copy.restore(original.front())
    np.testing.assert_array_equal(copy.front().objectives, original.front().objectives)  # type: ignore[union-attr]
    rest = plans.take(np.arange(60, 100))
    assert copy.offer(rest) == original.offer(rest)
    np.testing.assert_array_equal(copy.front().objectives, original.front().objectives)  # type: ignore[union-attr]


@pytest.mark.parametrize(("value", "nice"), [(195.17, 200.0), (358.1, 500.0), (20.86, 20.0), (0.7, 0.5),
                                             (1.0, 1.0), (3.1, 2.0), (3.2, 5.0), (7000.0, 5000.0)])
def test_nice_resolutions_by_hand(value: float, nice: float) -> None:
    """The 1, 2 or 5 x 10^k nearest in ratio: 358 is 1.40x from 500 and 1.79x from 200, so 500;
    between 2 and 5 the boundary is sqrt(10) = 3.162 (3.1 is 1.55x from 2, 3.2 is 1.5625x from 5)."""
    assert nice_resolution(value) == nice


def test_epsilon_options_parse_by_name_and_refuse_with_the_reason() -> None:
    """`NAME=VALUE,...` with front.csv's names; a wrong name, a non-number or a resolution that
    is not positive is refused naming the part."""
    assert parse_epsilon("makespan_s=300, fuel_kg=20", NAMES) == {"makespan_s": 300.0, "fuel_kg": 20.0}
    for bad, reason in (("fuel=20", "NAME=VALUE"), ("fuel_kg=lots", "not a number"), ("uavs=0", "positive")):
        with pytest.raises(ValueError, match=reason):
            parse_epsilon(bad, NAMES)


def test_spec_summary_and_plain_round_trip() -> None:
    """summary.json's `archive` names every objective; the plain form round-trips through
    msgpack; resolutions set by name replace only those."""
    spec = ArchiveSpec(ArchiveKind.EPSILON, (500.0, 200.0, 1.0, 1.0, 20.0, 500.0, 20.0), (0.0,) * 7)
    summary = spec.as_summary(NAMES)
    assert summary["kind"] == "epsilon" and summary["epsilon"]["makespan_s"] == 200.0  # type: ignore[index]
    plain = msgpack.unpackb(msgpack.packb(spec.to_plain()), raw=False)
    assert ArchiveSpec.from_plain(plain) == spec
    assert spec.with_epsilon({"fuel_kg": 5.0}, NAMES).epsilon == (500.0, 200.0, 1.0, 1.0, 5.0, 500.0, 20.0)
    assert ArchiveSpec.full().as_summary(NAMES) == {"kind": "full"}
    with pytest.raises(ValueError, match="positive"):
        ArchiveSpec(ArchiveKind.EPSILON, (0.0,) * 7, (0.0,) * 7)


def test_the_log_knows_the_archive_at_every_step() -> None:
    """Recorded after steps 0, 2 and 5: a plan that left at step 2 is in the archive at 0 and 1
    only; the document and the plain form (checkpoints) say the same."""
    log = ArchiveLog()
    a, b, c = np.full(7, 1.0), np.full(7, 2.0), np.full(7, 0.5)
    log.record(0, 300, np.stack([a, b]), [b"a", b"b"])
    log.record(2, 900, np.stack([a, c]), [b"a", b"c"])
    log.record(5, 1800, np.stack([c]), [b"c"])
    document = log.document()
    assert document["entered"] == [0, 0, 2] and document["left"] == [5, 2, -1]
    assert document["evaluations"] == {"0": 300, "2": 900, "5": 1800}
    again = ArchiveLog.from_plain(msgpack.unpackb(msgpack.packb(log.to_plain()), raw=False))
    assert again.document() == document


def test_the_log_times_its_steps_and_a_restored_log_keeps_counting() -> None:
    """With a clock that reads 10, 12.5 and 14 s: steps are timed from the log's creation, and a
    log restored from its plain form (a resumed run) times its next step after the last one."""
    readings = iter([10.0, 12.5, 14.0])
    log = ArchiveLog(clock=lambda: next(readings))
    log.record(0, 300, np.full((1, 7), 1.0), [b"a"])
    log.record(3, 1200, np.full((1, 7), 0.5), [b"b"])
    assert log.document()["seconds"] == {"0": 2.5, "3": 4.0}
    later = iter([100.0, 101.0])
    again = ArchiveLog.from_plain(log.to_plain(), clock=lambda: next(later))
    again.record(4, 1500, np.full((1, 7), 0.25), [b"c"])
    assert again.document()["seconds"] == {"0": 2.5, "3": 4.0, "4": 5.0}


def test_a_log_of_changes_equals_a_log_of_whole_archives() -> None:
    """30 steps of a random archive (plans come and go): recording each change, as the full
    archive does, gives the very document that recording each whole archive gives."""
    rng = np.random.default_rng(11)
    whole, changes = ArchiveLog(clock=lambda: 0.0), ArchiveLog(clock=lambda: 0.0)
    archive: dict[bytes, np.ndarray] = {}
    for step in range(30):
        leaving = [k for k in archive if rng.random() < 0.3]
        for key in leaving:
            del archive[key]
        entering = {f"p{step}-{i}".encode(): rng.random(7) for i in range(int(rng.integers(0, 5)))}
        archive.update(entering)
        evaluations = 300 * (step + 1)
        whole.record(step, evaluations, np.asarray(list(archive.values())).reshape(-1, 7), list(archive))
        changes.record_change(step, evaluations, np.asarray(list(entering.values())).reshape(-1, 7), list(entering),
                              leaving)
    assert changes.document() == whole.document()
    assert len(whole.document()["entered"]) > 30 and -1 in whole.document()["left"]


def test_the_full_kind_reports_the_plans_that_entered_and_left() -> None:
    """Each offer to a full archive names the plans it let in and those they pushed out:
    the front before, less those that left, plus those that entered (last, in offer order),
    is the front after; an offer that changes nothing reports neither."""
    plans = valid_plans(120, 5)
    archive = PlanArchive(ArchiveSpec.full())
    left_total = 0
    for part in range(6):
        before = archive.front()
        offered = plans.take(np.arange(20 * part, 20 * part + 20))
        change = archive.offer(offered)
        after = archive.front()
        assert after is not None
        if not change.entered:
            assert change.entering is None and change.leaving is None
            continue
        assert change.entering is not None and change.entered == len(change.entering)
        gone = set() if change.leaving is None else set(plan_keys(change.leaving.genomes))
        left_total += len(gone)
        kept = [] if before is None else [k for k in plan_keys(before.genomes) if k not in gone]
        assert plan_keys(after.genomes) == kept + plan_keys(change.entering.genomes)
    assert left_total > 0
    again = archive.offer(archive.front())  # type: ignore[arg-type]
    assert again.entered == 0 and again.entering is None and again.leaving is None


def test_full_changes_compare_by_what_they_did() -> None:
    """Two full archives fed the same plans report equal changes (the plans they carry are
    not compared: arrays have no single truth value)."""
    plans = valid_plans(40, 9)
    a, b = PlanArchive(ArchiveSpec.full()), PlanArchive(ArchiveSpec.full())
    assert a.offer(plans) == b.offer(plans)
