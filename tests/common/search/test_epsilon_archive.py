"""Tests of the epsilon-dominance archive (hand-worked cases and property tests)."""

from __future__ import annotations

import msgpack
import moocore
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.search.epsilon_archive import ArchiveUpdate, EpsilonArchive
from epsilon_oracle import epsilon_nondominated

UNIT_2D = (np.ones(2), np.zeros(2))


def unit_archive(*points: tuple[float, float], ids: list[int] | None = None) -> EpsilonArchive:
    """2-objective archive with epsilon 1 and anchors 0, filled by one batch."""
    archive = EpsilonArchive(*UNIT_2D)
    if points:
        archive.update(np.array(points, dtype=float), None if ids is None else np.array(ids))
    return archive


def box_set(boxes: np.ndarray) -> set[tuple[int, ...]]:
    return {tuple(int(value) for value in row) for row in boxes}


# ---------------------------------------------------------------- hand-worked


def test_dominating_point_replaces_incumbent_in_same_box() -> None:
    """A newcomer Pareto-dominating the incumbent of its box replaces it; no progress."""
    archive = unit_archive((0.8, 0.6), ids=[10])  # box (0, 0)
    result = archive.update(np.array([[0.5, 0.4]]), np.array([11]))  # box (0, 0), dominates
    assert result.accepted.tolist() == [True]
    assert result.removed_ids.tolist() == [10]
    assert result.progress is False and result.new_boxes == 0
    assert archive.ids.tolist() == [11]
    assert archive.objectives.tolist() == [[0.5, 0.4]]


def test_dominated_newcomer_in_same_box_is_rejected() -> None:
    """A newcomer Pareto-dominated by the incumbent of its box is rejected, even if nearer by no rule."""
    archive = unit_archive((0.3, 0.3), ids=[1])
    result = archive.update(np.array([[0.5, 0.4]]), np.array([2]))
    assert result.accepted.tolist() == [False]
    assert result.removed_ids.tolist() == []
    assert archive.ids.tolist() == [1]


def test_newcomer_in_better_box_removes_dominated_boxes() -> None:
    """A newcomer whose box dominates archived boxes removes exactly those boxes.

    Boxes (0,3) id 2, (1,1) id 0, (2,0) id 1; newcomer (0.5, 1.2) is in box (0,1),
    which dominates (0,3) and (1,1) but not (2,0).
    """
    archive = unit_archive((1.5, 1.5), (2.5, 0.5), (0.5, 3.5), ids=[0, 1, 2])
    assert archive.boxes.tolist() == [[0, 3], [1, 1], [2, 0]]
    result = archive.update(np.array([[0.5, 1.2]]), np.array([3]))
    assert result.accepted.tolist() == [True]
    assert result.removed_ids.tolist() == [2, 0]  # archive order before the update
    assert result.progress is True and result.new_boxes == 1
    assert archive.boxes.tolist() == [[0, 1], [2, 0]]
    assert archive.ids.tolist() == [3, 1]


def test_newcomer_in_dominated_box_is_rejected_even_if_not_pareto_dominated() -> None:
    """Box dominance, not Pareto dominance, decides: (1.1, 0.2) in box (1,0) loses to box (0,0).

    The archived (0.9, 0.9) does not Pareto-dominate (1.1, 0.2), but its box does.
    """
    archive = unit_archive((0.9, 0.9), ids=[7])
    result = archive.update(np.array([[1.1, 0.2]]), np.array([8]))
    assert result.accepted.tolist() == [False]
    assert result.progress is False and result.new_boxes == 0
    assert archive.ids.tolist() == [7]


def test_in_box_tie_broken_by_distance_to_corner_in_epsilon_units() -> None:
    """Incomparable points of one box: the nearer to the corner in epsilon units wins.

    epsilon = (2, 0.5), anchors 0, box (0,0) = [0,2) x [0,0.5), corner (0,0).
    p = (1.0, 0.1): offsets (0.5, 0.2), squared distance 0.25 + 0.04 = 0.29.
    q = (0.2, 0.4): offsets (0.1, 0.8), squared distance 0.01 + 0.64 = 0.65.
    In raw objective units q is nearer (0.2 vs 1.01), so this also checks the units.
    """
    epsilon, anchors = np.array([2.0, 0.5]), np.zeros(2)
    p, q = [1.0, 0.1], [0.2, 0.4]

    p_first = EpsilonArchive(epsilon, anchors)
    p_first.update(np.array([p]), np.array([0]))
    assert p_first.update(np.array([q]), np.array([1])).accepted.tolist() == [False]
    assert p_first.ids.tolist() == [0]

    q_first = EpsilonArchive(epsilon, anchors)
    q_first.update(np.array([q]), np.array([1]))
    result = q_first.update(np.array([p]), np.array([0]))
    assert result.accepted.tolist() == [True]
    assert result.removed_ids.tolist() == [1]
    assert result.progress is False
    assert q_first.ids.tolist() == [0]


def test_exact_distance_tie_keeps_incumbent() -> None:
    """Equal corner distance (0.5,0) vs (0,0.5), and identical points: the incumbent stays."""
    archive = unit_archive((0.5, 0.0), ids=[1])
    result = archive.update(np.array([[0.0, 0.5], [0.5, 0.0]]), np.array([2, 3]))
    assert result.accepted.tolist() == [False, False]
    assert archive.ids.tolist() == [1]

    reverse = unit_archive((0.0, 0.5), ids=[2])
    reverse.update(np.array([[0.5, 0.0]]), np.array([1]))
    assert reverse.ids.tolist() == [2]


def test_in_batch_earlier_newcomer_is_the_incumbent() -> None:
    """Within one batch, of two equally near incomparable newcomers the earlier one is kept."""
    archive = unit_archive()
    result = archive.update(np.array([[0.0, 0.5], [0.5, 0.0], [0.0, 0.5]]), np.array([5, 6, 7]))
    assert result.accepted.tolist() == [True, False, False]
    assert archive.ids.tolist() == [5]


def test_dominance_beats_a_rounded_distance_tie() -> None:
    """A dominating newcomer replaces the incumbent even when rounding equalises distances.

    (0.5, 1e-20) and (0.5, 0) both have computed squared distance 0.25.
    """
    archive = unit_archive((0.5, 1e-20), ids=[1])
    result = archive.update(np.array([[0.5, 0.0]]), np.array([2]))
    assert result.accepted.tolist() == [True]
    assert archive.ids.tolist() == [2]


def test_rounded_ties_follow_the_sequential_dominance_chain() -> None:
    """With equal computed distances the box ends with the sequential holder, not the first non-dominated.

    In box (0,0,0), all at squared distance 0.25: m1 = (0.5, 2t, 2t), m2 = (0.5, 0, 3t)
    incomparable to both others, m3 = (0.5, t, t) dominating m1.  One by one:
    m1 holds, m2 does not dominate m1, m3 dominates m1, so m3 holds.
    """
    t = 1e-20
    points = np.array([[0.5, 2 * t, 2 * t], [0.5, 0.0, 3 * t], [0.5, t, t]])
    archive = EpsilonArchive(np.ones(3), np.zeros(3))
    result = archive.update(points, np.array([1, 2, 3]))
    assert result.accepted.tolist() == [False, False, True]
    assert archive.ids.tolist() == [3]
    assert epsilon_nondominated(points, np.ones(3), np.zeros(3)).tolist() == [2]


@pytest.mark.parametrize("span", [255, 256, 65535, 65536, 2**32 - 1, 2**32, 2**40])
def test_box_comparisons_exact_at_compact_type_boundaries(span: int) -> None:
    """Boxes `span` apart compare exactly whatever integer width the comparisons use.

    Box (0, 0) dominates box (0, span): offered after it, it removes it; offered
    before it, it makes it rejected.
    """
    near, far = [0.7, 0.7], [0.5, span + 0.5]
    archive = unit_archive(tuple(far), ids=[1])
    result = archive.update(np.array([near]), np.array([2]))
    assert result.removed_ids.tolist() == [1] and result.new_boxes == 1
    assert archive.ids.tolist() == [2]
    assert archive.update(np.array([far]), np.array([3])).accepted.tolist() == [False]
    assert archive.boxes.tolist() == [[0, 0]]


def test_progress_only_for_new_boxes() -> None:
    """Progress: new box -> True; in-box replacement -> False; rejection -> False."""
    archive = unit_archive()
    first = archive.update(np.array([[0.9, 0.9]]))
    assert first.progress is True and first.new_boxes == 1
    replacement = archive.update(np.array([[0.2, 0.2]]))
    assert replacement.n_accepted == 1 and replacement.progress is False
    rejection = archive.update(np.array([[1.5, 1.5], [0.3, 0.3]]))
    assert rejection.n_accepted == 0 and rejection.progress is False
    assert rejection.new_boxes == 0


def test_transient_box_in_batch_is_not_counted_but_progress_agrees() -> None:
    """A box entered then dominated away within one batch does not count in new_boxes.

    Archive: (0.5, 3.5) in box (0,3).  Batch: (2.5, 1.5) in box (2,1), then
    (1.5, 0.5) in box (1,0) which dominates (2,1).  One by one: two new boxes entered;
    as a batch: one new box survives, the first newcomer is not accepted.
    """
    batch = np.array([[2.5, 1.5], [1.5, 0.5]])
    as_batch = unit_archive((0.5, 3.5), ids=[0])
    result = as_batch.update(batch, np.array([1, 2]))
    assert result.accepted.tolist() == [False, True]
    assert result.progress is True and result.new_boxes == 1
    assert result.removed_ids.tolist() == []

    one_by_one = unit_archive((0.5, 3.5), ids=[0])
    steps = [one_by_one.update(batch[j : j + 1], np.array([j + 1])) for j in range(2)]
    assert [step.new_boxes for step in steps] == [1, 1]
    assert steps[1].removed_ids.tolist() == [1]
    assert one_by_one.ids.tolist() == as_batch.ids.tolist() == [0, 2]


def test_default_ids_are_a_running_offer_counter() -> None:
    """Without ids, newcomers get n_offered + position in batch, unique across updates."""
    archive = unit_archive()
    archive.update(np.array([[0.5, 3.5], [3.5, 0.5]]))
    archive.update(np.array([[1.5, 1.5]]))
    assert archive.n_offered == 3
    assert archive.ids.tolist() == [0, 2, 1]


def test_empty_batch_changes_nothing() -> None:
    """An empty (0, k) batch returns empty results and keeps the state."""
    archive = unit_archive((0.5, 0.5))
    result = archive.update(np.empty((0, 2)))
    assert isinstance(result, ArchiveUpdate)
    assert result.accepted.shape == (0,) and result.removed_ids.shape == (0,)
    assert result.progress is False and len(archive) == 1


def test_returned_arrays_are_read_only_and_stay_valid() -> None:
    """Property arrays are read-only and keep describing the state they were read from."""
    archive = unit_archive((0.8, 0.8), ids=[1])
    old_ids, old_objectives = archive.ids, archive.objectives
    with pytest.raises(ValueError):
        old_ids[0] = 5
    archive.update(np.array([[0.1, 0.1]]), np.array([2]))
    assert old_ids.tolist() == [1] and old_objectives.tolist() == [[0.8, 0.8]]
    assert archive.ids.tolist() == [2]


@pytest.mark.parametrize(
    ("objectives", "ids", "error"),
    [
        (np.zeros((2, 3)), None, ValueError),
        (np.zeros(2), None, ValueError),
        (np.array([[np.nan, 0.0]]), None, ValueError),
        (np.array([[np.inf, 0.0]]), None, ValueError),
        (np.array([[1e300, 0.0]]), None, ValueError),
        (np.zeros((2, 2)), np.array([4, 4]), ValueError),
        (np.zeros((1, 2)), np.array([1]), ValueError),
        (np.zeros((1, 2)), np.array([1.5]), TypeError),
        (np.zeros((2, 2)), np.array([4]), ValueError),
    ],
)
def test_invalid_updates_raise_and_leave_state(objectives, ids, error) -> None:
    """Malformed objectives or ids (duplicated, already archived, non-integer) raise; state unchanged."""
    archive = unit_archive((0.5, 0.5), ids=[1])
    before = archive.snapshot()
    with pytest.raises(error):
        archive.update(objectives, ids)
    assert archive.snapshot() == before


@pytest.mark.parametrize(
    ("epsilon", "anchors"),
    [([1.0, 0.0], [0.0, 0.0]), ([1.0, -1.0], [0.0, 0.0]), ([1.0], [0.0, 0.0]), ([np.nan], [0.0])],
)
def test_invalid_parameters_raise(epsilon, anchors) -> None:
    """Epsilon must be finite and > 0 and match the anchors' shape."""
    with pytest.raises(ValueError):
        EpsilonArchive(np.array(epsilon), np.array(anchors))


def test_snapshot_round_trips_through_msgpack() -> None:
    """from_snapshot(msgpack(snapshot())) restores the exact state and behaves identically."""
    rng = np.random.default_rng(3)
    epsilon, anchors = np.full(7, 0.1), np.full(7, -0.03)
    archive = EpsilonArchive(epsilon, anchors)
    archive.update(rng.random((200, 7)))
    packed = msgpack.packb(archive.snapshot(), use_bin_type=True)
    restored = EpsilonArchive.from_snapshot(msgpack.unpackb(packed, raw=False))
    for name in ("objectives", "ids", "boxes", "epsilon", "anchors"):
        assert np.array_equal(getattr(restored, name), getattr(archive, name))
    assert restored.n_offered == archive.n_offered
    batch = rng.random((100, 7))
    a, b = archive.update(batch), restored.update(batch)
    assert np.array_equal(a.accepted, b.accepted) and np.array_equal(archive.ids, restored.ids)


def test_corrupt_snapshot_is_rejected() -> None:
    """A snapshot whose points are not a valid archive (dominated box) raises ValueError."""
    archive = unit_archive((0.5, 0.5), (2.5, 0.2), ids=[1, 2])
    snapshot = archive.snapshot()
    assert len(archive) == 1
    snapshot["objectives"] = np.array([[0.5, 0.5], [2.5, 0.2]]).tobytes()
    snapshot["ids"] = np.array([1, 2]).tobytes()
    snapshot["size"] = 2
    with pytest.raises(ValueError):
        EpsilonArchive.from_snapshot(snapshot)


# ------------------------------------------------------------------ properties

GRID_VALUES = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0]
# Tiny values make squared distances collide by rounding while dominance still holds.
ROUNDING_VALUES = [0.0, 1e-20, 2e-20, 3e-20, 0.5, 1.0, 1.5]
# Far-apart values make box spans exceed 8, 16 and 32 bits (compact comparison types).
WIDE_VALUES = [0.0, 0.5, 1.0, 1.5, 256.0, 300.0, 70000.0, 2.0**16, 2.0**32, 5e9, -5e9]


@st.composite
def offers(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """(objectives (m,k), epsilon (k,), anchors (k,), batch split points) with many ties."""
    k = draw(st.integers(2, 7))
    m = draw(st.integers(1, 40))
    kind = draw(st.sampled_from(["grid", "rounding", "wide", "continuous"]))
    if kind == "continuous":
        values = st.floats(-2.0, 2.0, allow_nan=False, width=64)
        epsilon = np.array(draw(st.lists(st.floats(0.05, 1.0), min_size=k, max_size=k)))
        anchors = np.array(draw(st.lists(st.floats(-3.0, 0.0), min_size=k, max_size=k)))
    else:
        values = st.sampled_from(
            {"grid": GRID_VALUES, "rounding": ROUNDING_VALUES, "wide": WIDE_VALUES}[kind]
        )
        epsilon = np.array(draw(st.lists(st.sampled_from([0.5, 1.0]), min_size=k, max_size=k)))
        anchors = np.array(draw(st.lists(st.sampled_from([0.0, -0.25]), min_size=k, max_size=k)))
    objectives = np.array(
        draw(st.lists(st.lists(values, min_size=k, max_size=k), min_size=m, max_size=m))
    )
    splits = sorted(draw(st.lists(st.integers(0, m), max_size=4)))
    return objectives, epsilon, anchors, splits


def offer_in_batches(
    objectives: np.ndarray, epsilon: np.ndarray, anchors: np.ndarray, splits: list[int]
) -> tuple[EpsilonArchive, list[ArchiveUpdate]]:
    archive = EpsilonArchive(epsilon, anchors)
    bounds = [0, *splits, len(objectives)]
    results = [
        archive.update(objectives[start:stop], np.arange(start, stop))
        for start, stop in zip(bounds[:-1], bounds[1:])
    ]
    return archive, results


def assert_same_state(left: EpsilonArchive, right: EpsilonArchive) -> None:
    assert np.array_equal(left.ids, right.ids)
    assert np.array_equal(left.boxes, right.boxes)
    assert np.array_equal(left.objectives, right.objectives)


@settings(max_examples=300, deadline=None)
@given(offers())
def test_archive_equals_bruteforce_reference(case) -> None:
    """Offering everything, in one batch or in several, keeps exactly the reference's ids."""
    objectives, epsilon, anchors, splits = case
    expected = epsilon_nondominated(objectives, epsilon, anchors).tolist()
    one_batch, _ = offer_in_batches(objectives, epsilon, anchors, [])
    several, _ = offer_in_batches(objectives, epsilon, anchors, splits)
    assert sorted(one_batch.ids.tolist()) == expected
    assert_same_state(one_batch, several)


@settings(max_examples=300, deadline=None)
@given(offers())
def test_batch_equals_one_by_one(case) -> None:
    """A batch update leaves the same arrays as one-by-one updates; progress agrees, counts bound."""
    objectives, epsilon, anchors, _ = case
    batch, (batch_result,) = offer_in_batches(objectives, epsilon, anchors, [])
    sequential, steps = offer_in_batches(objectives, epsilon, anchors, list(range(1, len(objectives))))
    assert_same_state(batch, sequential)
    assert batch_result.progress == any(step.progress for step in steps)
    assert batch_result.new_boxes <= sum(step.new_boxes for step in steps)
    assert batch_result.new_boxes == len(batch)  # empty start: every box is new
    # A newcomer in the final archive was accepted when it was offered.
    entered = np.concatenate([step.accepted for step in steps])
    assert not np.any(batch_result.accepted & ~entered)


@settings(max_examples=300, deadline=None)
@given(offers())
def test_update_bookkeeping_and_invariants(case) -> None:
    """Per update: ids_after = (ids_before - removed) | accepted ids; new_boxes = |boxes_after - boxes_before|.

    And always: boxes strictly increasing lexicographically, mutually non-dominated
    (checked with moocore), and every offered point's box weakly dominated by an archived box.
    """
    objectives, epsilon, anchors, splits = case
    archive = EpsilonArchive(epsilon, anchors)
    bounds = [0, *splits, len(objectives)]
    for start, stop in zip(bounds[:-1], bounds[1:]):
        ids_before, boxes_before = set(archive.ids.tolist()), box_set(archive.boxes)
        batch_ids = np.arange(start, stop) * 3 + 1  # caller-chosen ids, not positions
        result = archive.update(objectives[start:stop], batch_ids)
        assert set(result.removed_ids.tolist()) <= ids_before
        assert set(archive.ids.tolist()) == (ids_before - set(result.removed_ids.tolist())) | set(
            batch_ids[result.accepted].tolist()
        )
        assert result.new_boxes == len(box_set(archive.boxes) - boxes_before)
        assert result.progress == (result.new_boxes > 0)

        boxes = archive.boxes
        assert all(tuple(a) < tuple(b) for a, b in zip(boxes[:-1].tolist(), boxes[1:].tolist()))
        assert moocore.is_nondominated(boxes).all()
        assert np.array_equal(archive.boxes_of(archive.objectives), boxes)
        seen = archive.boxes_of(objectives[:stop])
        covered = np.all(boxes[None, :, :] <= seen[:, None, :], axis=2).any(axis=1)
        assert covered.all()
        positions = (archive.ids - 1) // 3
        assert np.array_equal(archive.objectives, objectives[positions])
