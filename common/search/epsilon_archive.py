"""Epsilon-dominance archive for many-objective minimisation (pure numpy).

The archive follows the epsilon-box dominance archive of

    M. Laumanns, L. Thiele, K. Deb and E. Zitzler (2002), "Combining
    convergence and diversity in evolutionary multiobjective optimization",
    Evolutionary Computation 10(3), 263-282,

in the form used by the Borg MOEA of

    D. Hadka and P. Reed (2013), "Borg: An auto-adaptive many-objective
    evolutionary computing framework", Evolutionary Computation 21(2), 231-259.

Model (all objectives minimised)
--------------------------------
* Objective ``i`` has a resolution ``epsilon[i] > 0`` and a fixed
  ``anchors[i]``.  The box of a point ``f`` is the integer vector
  ``b = floor((f - anchors) / epsilon)``.
* The archive holds at most one point per box, and only boxes that no other
  archived box dominates (``b <= b'`` componentwise and ``b != b'``).
* Inside one box, a newcomer that Pareto-dominates the incumbent replaces it;
  when neither dominates the other, the one nearer to the box's best corner
  ``anchors + b * epsilon`` wins, distance being Euclidean in units of
  epsilon; the incumbent wins exact ties (equal distance, identical points).
* A newcomer whose box is dominated by an archived box is rejected; a
  newcomer entering a box that dominates archived boxes removes them.

Numerical detail: the offset from the corner is computed as
``s - floor(s)`` with ``s = (f - anchors) / epsilon``, i.e. from the very
value that defines the box, instead of as ``(f - corner) / epsilon``.  It is
the same quantity in exact arithmetic, but it guarantees that the offset is
in ``[0, 1]`` and monotone in ``f`` within a box, so a point that dominates
another one of its box is never farther from the corner.  Distances are
compared squared (no ``sqrt``), which orders the computed offsets exactly.

Design decisions
----------------
* Batch semantics.  ``EpsilonArchive.update`` takes a batch of newcomers and
  leaves the archive exactly as offering them one by one, in batch order,
  would; an earlier newcomer of the batch is the incumbent of a later one.
  This holds because the set of occupied boxes after any sequence of offers
  is the box-non-dominated subset of (archived boxes + offered boxes),
  whatever the order, and each surviving box ends holding the result of the
  in-box contest folded over its candidates in arrival order (the previous
  incumbent first).  The vectorised update computes exactly that.
* Ordering.  The archive's arrays are sorted by box, lexicographically
  ascending (objective 0 is the primary key).  Boxes are unique, so the order
  is a function of the archive's content only: it does not depend on how the
  newcomers were split into batches, nor on the history.
* Progress (epsilon-progress, Borg's restart trigger).  An update makes
  progress when the set of occupied boxes after it contains a box that was not
  occupied before it; ``new_boxes`` counts such boxes.  Within one batch a
  newcomer may enter a new box that a later newcomer dominates away; that
  transient box is not counted.  The boolean is nevertheless the same as
  "some newcomer, offered one by one, entered an unoccupied box": a transient
  box can only be removed by a box that dominates it, and the final archive
  then holds a box dominating it that was not occupied before the update.
  Only the count can be smaller than the number of one-by-one entries.
* Payloads.  The archive does not store plans; each archived point carries an
  int64 id chosen by the caller (or a running offer counter), so the caller
  keeps its genomes in parallel storage keyed by id.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

__all__ = ["ArchiveUpdate", "EpsilonArchive"]

_SNAPSHOT_FORMAT = "wrnsga.epsilon_archive"
_SNAPSHOT_VERSION = 1
# Box indices are int64; beyond this the float -> int conversion is not exact.
_MAX_BOX_MAGNITUDE = float(2**62)


@dataclass(frozen=True)
class ArchiveUpdate:
    """Outcome of one `EpsilonArchive.update` with ``m`` newcomers.

    Attributes
    ----------
    accepted : (m,) bool
        ``accepted[j]`` is True iff newcomer ``j`` is in the archive after the
        update.  A newcomer that, offered alone, would have entered but that a
        later newcomer of the same batch displaced is False.
    removed_ids : (r,) int64
        Ids of points that were archived before the update and are not after
        it (dominated away or replaced inside their box), in the archive's
        order before the update.  After the update the archived ids are
        exactly ``(ids_before - removed_ids) | batch_ids[accepted]``.
    progress : bool
        True iff the occupied boxes after the update include a box that was
        not occupied before it (epsilon-progress).
    new_boxes : int
        Number of occupied boxes after the update that were not occupied
        before it; ``progress == (new_boxes > 0)``.
    """

    accepted: np.ndarray
    removed_ids: np.ndarray
    progress: bool
    new_boxes: int

    @property
    def n_accepted(self) -> int:
        """Number of newcomers in the archive after the update."""
        return int(np.count_nonzero(self.accepted))


def _validated_parameter(values: Any, name: str, positive: bool) -> np.ndarray:
    array = np.array(values, dtype=np.float64)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    if positive and not np.all(array > 0.0):
        raise ValueError(f"{name} must be > 0")
    array.flags.writeable = False
    return array


def _read_only(array: np.ndarray) -> np.ndarray:
    view = array.view()
    view.flags.writeable = False
    return view


def _lexicographic_order(rows: np.ndarray) -> np.ndarray:
    """Stable permutation sorting (p, k) rows lexicographically, column 0 first."""
    # np.lexsort takes its primary key last.
    return np.lexsort(rows.T[::-1])


def _weakly_dominates(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(p, q) bool: ``out[i, j] = all(left[i] <= right[j])`` for (p, k), (q, k) inputs."""
    return _all_columns(np.less_equal, left.T, right.T)


def _pareto_dominates(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(p, q) bool: ``out[i, j]`` is True iff ``left[i]`` Pareto-dominates ``right[j]``."""
    left_columns, right_columns = left.T, right.T
    strictly_better = left_columns[0][:, None] < right_columns[0][None, :]
    for left_column, right_column in zip(left_columns[1:], right_columns[1:]):
        strictly_better |= left_column[:, None] < right_column[None, :]
    return _all_columns(np.less_equal, left_columns, right_columns) & strictly_better


def _all_columns(compare: np.ufunc, left_columns: np.ndarray, right_columns: np.ndarray) -> np.ndarray:
    """(p, q) bool: ``out[i, j] = all_c compare(left_columns[c, i], right_columns[c, j])``.

    Inputs are column-major, (k, p) and (k, q).  One broadcast per objective keeps
    temporaries at (p, q) instead of (p, q, k); contiguous rows let numpy use SIMD.
    """
    result = compare(left_columns[0][:, None], right_columns[0][None, :])
    for left_column, right_column in zip(left_columns[1:], right_columns[1:]):
        result &= compare(left_column[:, None], right_column[None, :])
    return result


def _compact_columns(*box_arrays: np.ndarray) -> list[np.ndarray]:
    """The (p_i, k) int64 box arrays as contiguous (k, p_i) arrays of the narrowest unsigned type.

    Boxes are shifted by their common per-objective minimum, which preserves
    every comparison; with narrow types the pairwise comparisons, the bulk of
    an update, run several times faster.
    """
    stacked = np.concatenate(box_arrays)
    lowest = stacked.min(axis=0)
    span = int((stacked.max(axis=0) - lowest).max())
    dtype: type[np.integer] = np.int64
    for narrow in (np.uint8, np.uint16, np.uint32):
        if span <= np.iinfo(narrow).max:
            dtype = narrow
            break
    return [np.ascontiguousarray((boxes - lowest).T.astype(dtype)) for boxes in box_arrays]


def _group_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of an (m, k) int array, sorted lexicographically.

    Returns ``(distinct (g, k), group_of (m,) int64)`` with
    ``distinct[group_of[j]] == rows[j]``.
    """
    order = _lexicographic_order(rows)
    sorted_rows = rows[order]
    starts = np.ones(len(rows), dtype=bool)
    starts[1:] = np.any(sorted_rows[1:] != sorted_rows[:-1], axis=1)
    group_of = np.empty(len(rows), dtype=np.int64)
    group_of[order] = np.cumsum(starts) - 1
    return sorted_rows[starts], group_of


def _box_winners(
    n_groups: int,
    candidate_group: np.ndarray,
    candidate_rank: np.ndarray,
    candidate_sq_distance: np.ndarray,
    candidate_objectives: np.ndarray,
) -> np.ndarray:
    """Index of the candidate holding each box after the in-box contests.

    Parameters
    ----------
    n_groups : number of boxes ``G``; every box has at least one candidate.
    candidate_group : (c,) int64 box of each candidate, in ``0..G-1``.
    candidate_rank : (c,) int64 arrival order inside the box (lower = earlier,
        i.e. incumbent of the later ones); distinct within a box.
    candidate_sq_distance : (c,) float64 squared distance to the box corner.
    candidate_objectives : (c, k) float64.

    Returns
    -------
    (G,) int64 candidate index of each box's winner.

    The sequential rule "a challenger replaces the incumbent iff it dominates
    it, or neither dominates and it is strictly nearer" reduces, because a
    dominating point of the same box is never farther, to "strictly nearer,
    or equally near and dominating".  So the winner has the minimum distance;
    among the candidates at that distance the first one to arrive holds the
    box until a later one dominates it.  Without rounding, equal distances
    exclude dominance and the earliest nearest candidate wins; the dominance
    chain below only matters when rounding makes distances collide.
    """
    if n_groups == 0:
        return np.empty(0, dtype=np.int64)
    order = np.lexsort((candidate_rank, candidate_sq_distance, candidate_group))
    sorted_group = candidate_group[order]
    sorted_distance = candidate_sq_distance[order]
    starts = np.flatnonzero(np.r_[True, sorted_group[1:] != sorted_group[:-1]])
    winner_position = starts.copy()

    nearest = sorted_distance == sorted_distance[starts][sorted_group]
    nearest_count = np.bincount(sorted_group[nearest], minlength=n_groups)
    contested = nearest_count > 1
    if contested.any():
        # Positions of the equally-near candidates of contested boxes: contiguous
        # per box and in arrival order, because the sort's last key is the rank.
        tied_position = np.flatnonzero(nearest & contested[sorted_group])
        tied_group = sorted_group[tied_position]
        tied_objectives = candidate_objectives[order[tied_position]]
        arrival = np.arange(len(tied_position))
        # overtakes[i, j]: j arrives after i in the same box and dominates it.
        overtakes = (
            (tied_group[:, None] == tied_group[None, :])
            & (arrival[:, None] < arrival[None, :])
            & _pareto_dominates(tied_objectives, tied_objectives).T
        )
        if overtakes.any():
            contested_groups = np.flatnonzero(contested)
            holder = np.searchsorted(tied_group, contested_groups)
            # As one by one: the box passes to the first later candidate that
            # dominates its holder; candidates skipped on the way never return.
            # Each step moves strictly later, so the loop ends.
            while True:
                next_holder_exists = overtakes[holder].any(axis=1)
                if not next_holder_exists.any():
                    break
                holder = np.where(next_holder_exists, overtakes[holder].argmax(axis=1), holder)
            winner_position[contested_groups] = tied_position[holder]
    return order[winner_position]


class EpsilonArchive:
    """Epsilon-box dominance archive over ``k`` minimised objectives.

    See the module docstring for the model and the design decisions.  The
    arrays returned by the properties are read-only views sorted by box
    lexicographically; an update replaces them rather than writing into them,
    so an array obtained earlier keeps describing the earlier state.
    """

    def __init__(self, epsilon: np.ndarray, anchors: np.ndarray) -> None:
        """Create an empty archive.

        Parameters
        ----------
        epsilon : (k,) float, > 0, box resolution of each objective.
        anchors : (k,) float, origin of the box grid of each objective.
        """
        self._epsilon = _validated_parameter(epsilon, "epsilon", positive=True)
        self._anchors = _validated_parameter(anchors, "anchors", positive=False)
        if self._anchors.shape != self._epsilon.shape:
            raise ValueError(
                f"anchors shape {self._anchors.shape} != epsilon shape {self._epsilon.shape}"
            )
        n_objectives = len(self._epsilon)
        self._objectives = np.empty((0, n_objectives), dtype=np.float64)
        self._ids = np.empty(0, dtype=np.int64)
        self._boxes = np.empty((0, n_objectives), dtype=np.int64)
        self._n_offered = 0

    # ------------------------------------------------------------------ state
    @property
    def n_objectives(self) -> int:
        """Number of objectives ``k``."""
        return len(self._epsilon)

    @property
    def epsilon(self) -> np.ndarray:
        """(k,) float64 box resolutions (read-only)."""
        return self._epsilon

    @property
    def anchors(self) -> np.ndarray:
        """(k,) float64 grid origins (read-only)."""
        return self._anchors

    @property
    def objectives(self) -> np.ndarray:
        """(n, k) float64 archived objective vectors, sorted by box."""
        return _read_only(self._objectives)

    @property
    def ids(self) -> np.ndarray:
        """(n,) int64 ids of the archived points, aligned with `objectives`."""
        return _read_only(self._ids)

    @property
    def boxes(self) -> np.ndarray:
        """(n, k) int64 boxes of the archived points, strictly increasing lexicographically."""
        return _read_only(self._boxes)

    @property
    def n_offered(self) -> int:
        """Number of newcomers offered so far; the next default id."""
        return self._n_offered

    def __len__(self) -> int:
        return len(self._ids)

    def __repr__(self) -> str:
        return (
            f"EpsilonArchive(n={len(self)}, k={self.n_objectives}, "
            f"n_offered={self._n_offered})"
        )

    def copy(self) -> EpsilonArchive:
        """Independent archive with the same state (arrays are never mutated, so shared)."""
        clone = EpsilonArchive.__new__(EpsilonArchive)
        clone.__dict__.update(self.__dict__)
        return clone

    # ---------------------------------------------------------------- geometry
    def boxes_of(self, objectives: np.ndarray) -> np.ndarray:
        """(m, k) int64 boxes of an (m, k) array of objective vectors."""
        return self._locate(self._validated_objectives(objectives))[0]

    def _locate(self, objectives: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Boxes (m, k) int64 and squared corner distances (m,) float64 in epsilon units."""
        scaled = (objectives - self._anchors) / self._epsilon
        floors = np.floor(scaled)
        if np.any(np.abs(floors) >= _MAX_BOX_MAGNITUDE):
            raise ValueError("objectives too far from the anchors for int64 box indices")
        offsets = scaled - floors
        # Fixed left-to-right summation so that the brute-force reference,
        # which sums the same way, sees bit-identical distances.
        sq_distance = offsets[:, 0] * offsets[:, 0]
        for column in range(1, offsets.shape[1]):
            sq_distance = sq_distance + offsets[:, column] * offsets[:, column]
        return floors.astype(np.int64), sq_distance

    def _validated_objectives(self, objectives: np.ndarray) -> np.ndarray:
        array = np.asarray(objectives, dtype=np.float64)
        if array.ndim != 2 or array.shape[1] != self.n_objectives:
            raise ValueError(
                f"objectives must have shape (m, {self.n_objectives}), got {array.shape}"
            )
        if not np.all(np.isfinite(array)):
            raise ValueError("objectives must be finite")
        return array

    def _validated_ids(self, ids: np.ndarray | None, n_newcomers: int) -> np.ndarray:
        if ids is None:
            return np.arange(self._n_offered, self._n_offered + n_newcomers, dtype=np.int64)
        raw = np.asarray(ids)
        if raw.shape != (n_newcomers,):
            raise ValueError(f"ids must have shape ({n_newcomers},), got {raw.shape}")
        if n_newcomers and raw.dtype.kind not in "iu":
            raise TypeError(f"ids must be integers, got dtype {raw.dtype}")
        batch_ids = raw.astype(np.int64)
        if not np.array_equal(batch_ids, raw):
            raise ValueError("ids do not fit in int64")
        if len(np.unique(batch_ids)) != n_newcomers:
            raise ValueError("ids must be distinct within a batch")
        # An id shared with an archived point would make removed_ids ambiguous.
        if np.isin(batch_ids, self._ids).any():
            raise ValueError("ids must differ from the ids already archived")
        return batch_ids

    # ------------------------------------------------------------------ update
    def update(self, objectives: np.ndarray, ids: np.ndarray | None = None) -> ArchiveUpdate:
        """Offer a batch of newcomers; same result as offering them one by one in order.

        Parameters
        ----------
        objectives : (m, k) float, finite; ``m`` may be 0.
        ids : (m,) int, distinct and not already archived; default
            ``n_offered + arange(m)`` (a running offer counter, which is the
            position in the batch for the first batch).

        Returns
        -------
        ArchiveUpdate with ``accepted`` (m,), ``removed_ids``, ``progress`` and
        ``new_boxes``.

        Raises
        ------
        ValueError, TypeError
            On a wrong shape, non-finite objectives, objectives beyond int64
            box indices, or invalid ids; the archive is then left unchanged.

        Cost is O((m + n) * k) plus O(g * n * k) box comparisons for ``g``
        distinct newcomer boxes and ``n`` archived points, done as ``k``
        broadcast comparisons of narrow integers.
        """
        newcomers = self._validated_objectives(objectives)
        n_newcomers = len(newcomers)
        batch_ids = self._validated_ids(ids, n_newcomers)
        newcomer_boxes, newcomer_sq_distance = self._locate(newcomers)
        self._n_offered += n_newcomers
        accepted = np.zeros(n_newcomers, dtype=bool)
        if n_newcomers == 0:
            return ArchiveUpdate(accepted, np.empty(0, dtype=np.int64), False, 0)

        distinct_boxes, group_of = _group_rows(newcomer_boxes)
        archived_boxes = self._boxes
        n_archived = len(archived_boxes)

        distinct_columns, archived_columns = _compact_columns(distinct_boxes, archived_boxes)
        n_distinct = len(distinct_boxes)

        # A newcomer box survives the archive when no archived box weakly dominates
        # it, or exactly one does and is equal to it (two cannot: they would be a
        # dominated pair inside the archive).
        archived_le_newcomer = _all_columns(np.greater_equal, distinct_columns, archived_columns)
        n_weak_dominators = np.count_nonzero(archived_le_newcomer, axis=1)
        if n_archived:
            only_dominator = archived_le_newcomer.argmax(axis=1)
            has_incumbent = (n_weak_dominators == 1) & np.all(
                distinct_boxes == archived_boxes[only_dominator], axis=1
            )
        else:
            only_dominator = np.zeros(n_distinct, dtype=np.int64)
            has_incumbent = np.zeros(n_distinct, dtype=bool)
        box_survives = (n_weak_dominators == 0) | has_incumbent

        # Only surviving boxes can dominate archived boxes (a box the archive dominates
        # dominating an archived box would make a dominated pair inside the
        # archive), and only they can dominate other surviving newcomer boxes.
        candidate_boxes = np.flatnonzero(box_survives)
        candidate_columns = distinct_columns[:, candidate_boxes]
        newcomer_le_archived = _all_columns(np.less_equal, candidate_columns, archived_columns)
        incumbent_rows = np.flatnonzero(has_incumbent[candidate_boxes])
        newcomer_le_archived[incumbent_rows, only_dominator[candidate_boxes[incumbent_rows]]] = False
        archived_dominated = np.asarray(newcomer_le_archived.any(axis=0))
        within = _all_columns(np.less_equal, candidate_columns, candidate_columns)
        np.fill_diagonal(within, False)  # distinct rows: weak dominance off-diagonal is strict
        box_survives[candidate_boxes[within.any(axis=0)]] = False

        surviving_boxes = np.flatnonzero(box_survives)
        n_surviving = len(surviving_boxes)
        incumbent_of = only_dominator[surviving_boxes]
        has_incumbent = has_incumbent[surviving_boxes]

        # In-box contests: newcomers of surviving boxes in batch order, each box's
        # incumbent before them (rank -1).
        local_box = np.full(len(distinct_boxes), -1, dtype=np.int64)
        local_box[surviving_boxes] = np.arange(n_surviving)
        contenders = np.flatnonzero(local_box[group_of] >= 0)
        boxes_with_incumbent = np.flatnonzero(has_incumbent)
        incumbents = incumbent_of[has_incumbent]
        incumbent_sq_distance = self._locate(self._objectives[incumbents])[1]
        candidate_rank = np.concatenate(
            [contenders, np.full(len(incumbents), -1, dtype=np.int64)]
        )
        winners = _box_winners(
            n_surviving,
            np.concatenate([local_box[group_of[contenders]], boxes_with_incumbent]),
            candidate_rank,
            np.concatenate([newcomer_sq_distance[contenders], incumbent_sq_distance]),
            np.concatenate([newcomers[contenders], self._objectives[incumbents]]),
        )
        winner_rank = candidate_rank[winners]
        newcomer_wins = winner_rank >= 0
        accepted[winner_rank[newcomer_wins]] = True

        removed = archived_dominated
        removed[incumbent_of[has_incumbent & newcomer_wins]] = True
        removed_ids = self._ids[removed]
        new_boxes = int(n_surviving - np.count_nonzero(has_incumbent))

        kept = ~removed
        entering = np.flatnonzero(accepted)
        objectives_after = np.concatenate([self._objectives[kept], newcomers[entering]])
        ids_after = np.concatenate([self._ids[kept], batch_ids[entering]])
        boxes_after = np.concatenate([archived_boxes[kept], newcomer_boxes[entering]])
        order = _lexicographic_order(boxes_after)
        self._objectives = objectives_after[order]
        self._ids = ids_after[order]
        self._boxes = boxes_after[order]
        return ArchiveUpdate(accepted, removed_ids, new_boxes > 0, new_boxes)

    # -------------------------------------------------------------- checkpoint
    def snapshot(self) -> dict[str, Any]:
        """Plain, msgpack-able state: str, int, lists of float and little-endian bytes.

        ``objectives`` is the row-major (n, k) float64 array as ``<f8`` bytes,
        ``ids`` the (n,) int64 array as ``<i8`` bytes; boxes are recomputed on
        restore.
        """
        return {
            "format": _SNAPSHOT_FORMAT,
            "version": _SNAPSHOT_VERSION,
            "epsilon": self._epsilon.tolist(),
            "anchors": self._anchors.tolist(),
            "size": len(self),
            "objectives": self._objectives.astype("<f8").tobytes(),
            "ids": self._ids.astype("<i8").tobytes(),
            "n_offered": self._n_offered,
        }

    @classmethod
    def from_snapshot(cls, snapshot: Mapping[str, Any]) -> EpsilonArchive:
        """Rebuild an archive from `snapshot` output; raises ValueError if inconsistent."""
        if snapshot.get("format") != _SNAPSHOT_FORMAT or snapshot.get("version") != _SNAPSHOT_VERSION:
            raise ValueError("not an epsilon archive snapshot of a supported version")
        archive = cls(np.asarray(snapshot["epsilon"]), np.asarray(snapshot["anchors"]))
        size = int(snapshot["size"])
        objectives = np.frombuffer(snapshot["objectives"], dtype="<f8").astype(np.float64)
        ids = np.frombuffer(snapshot["ids"], dtype="<i8").astype(np.int64)
        if objectives.size != size * archive.n_objectives or ids.size != size:
            raise ValueError("snapshot arrays do not match its size")
        objectives = archive._validated_objectives(objectives.reshape(size, archive.n_objectives))
        boxes = archive._locate(objectives)[0]
        order = _lexicographic_order(boxes)
        mutually_dominated = _weakly_dominates(boxes, boxes)
        np.fill_diagonal(mutually_dominated, False)
        if (
            not np.array_equal(order, np.arange(size))
            or mutually_dominated.any()
            or len(np.unique(ids)) != size
        ):
            raise ValueError("snapshot is not a valid archive state")
        archive._objectives = objectives
        archive._ids = ids
        archive._boxes = boxes
        archive._n_offered = int(snapshot["n_offered"])
        return archive
