"""The archive of a search: which valid plans a run keeps, and whether a generation (or a
coordinator's round) made progress (docs/MODEL.md, "Archives and stopping").

Two kinds:
  * `full`: every valid non-dominated plan, one per distinct objective vector (the paper's
    archive; progress = a plan entered it). Kept for reproducing the paper's rule.
  * `epsilon` (the default): an epsilon-dominance archive (`common.search.epsilon_archive`),
    at most one plan per box of `epsilon` per objective from fixed `anchors`; progress = a plan
    entered a box that was not occupied (epsilon-progress, as in the Borg MOEA).

`ArchiveSpec` is the plain description that travels in summaries, wire settings and
checkpoints; `PlanArchive` keeps the plans (genomes with objectives) of either kind.

An epsilon archive of an operator's size at any mission size: given `max_plans` (> 0), whenever
an offer leaves more than `max_plans` plans, every resolution is multiplied by `WIDEN_FACTOR`
and the archived plans are offered again, in their box order, to the coarser boxes, until at
most `max_plans` remain (epsilon adaptation; each `Widening` records the step and the new
resolutions). The offer's progress is judged on the boxes it was offered to; the widening
itself is no progress. Deterministic: the same offers give the same widenings.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from common.mission.encoding import PlanBatch
from common.search.bounds import BOUNDS
from common.search.epsilon_archive import EpsilonArchive
from common.search.pareto import dominance_update

__all__ = [
    "ArchiveKind", "ArchiveSpec", "ArchiveChange", "ArchiveLog", "PlanArchive", "Widening", "parse_epsilon",
    "nice_resolution", "WIDEN_FACTOR", "DEFAULT_ARCHIVE_MAX_PLANS", "MAX_ARCHIVE_MAX_PLANS",
]

N_OBJECTIVES = 7
#: Every resolution is multiplied by this when the archive outgrows its `max_plans`.
WIDEN_FACTOR = 2.0
#: An operator reads a few hundred plans, not thousands (0: never widen).
DEFAULT_ARCHIVE_MAX_PLANS = 400
MAX_ARCHIVE_MAX_PLANS = int(BOUNDS["archive_max_plans"].high)  # declared once, in bounds.py


class ArchiveKind(str, Enum):
    EPSILON = "epsilon"
    FULL = "full"


def nice_resolution(value: float) -> float:
    """The 1, 2 or 5 x 10^k nearest to `value` (> 0) in ratio: resolutions an operator reads at
    a glance (200 s, 20 kg, 5 NM)."""
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"a resolution must be a positive number, got {value}")
    exponent = math.floor(math.log10(value))
    candidates = [m * 10.0**e for e in (exponent - 1, exponent, exponent + 1) for m in (1.0, 2.0, 5.0)]
    best = min(candidates, key=lambda c: abs(math.log(c / value)))
    return float(f"{best:.12g}")


@dataclass(frozen=True, slots=True)
class ArchiveSpec:
    """kind; epsilon and anchors: (7,) per objective, in `names` order and the objectives'
    own units (epsilon only; the `full` archive ignores them)."""

    kind: ArchiveKind
    epsilon: tuple[float, ...]
    anchors: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.epsilon) != N_OBJECTIVES or len(self.anchors) != N_OBJECTIVES:
            raise ValueError(f"epsilon and anchors need {N_OBJECTIVES} values each")
        if any(not math.isfinite(e) or e <= 0 for e in self.epsilon):
            raise ValueError(f"every epsilon must be a positive number, got {list(self.epsilon)}")
        if any(not math.isfinite(a) for a in self.anchors):
            raise ValueError("every anchor must be finite")

    @classmethod
    def full(cls) -> "ArchiveSpec":
        return cls(ArchiveKind.FULL, (1.0,) * N_OBJECTIVES, (0.0,) * N_OBJECTIVES)

    def with_epsilon(self, overrides: Mapping[str, float], names: Sequence[str]) -> "ArchiveSpec":
        """This spec with some objectives' epsilon set by name (names as in front.csv)."""
        epsilon = list(self.epsilon)
        for name, value in overrides.items():
            epsilon[list(names).index(name)] = float(value)
        return ArchiveSpec(self.kind, tuple(epsilon), self.anchors)

    def as_summary(self, names: Sequence[str]) -> dict[str, object]:
        """summary.json's `archive`: {kind, epsilon: {name: value}, anchors: {name: value}}."""
        summary: dict[str, object] = {"kind": self.kind.value}
        if self.kind is ArchiveKind.EPSILON:
            summary["epsilon"] = dict(zip(names, self.epsilon))
            summary["anchors"] = dict(zip(names, self.anchors))
        return summary

    def to_plain(self) -> dict[str, object]:
        return {"kind": self.kind.value, "epsilon": list(self.epsilon), "anchors": list(self.anchors)}

    @classmethod
    def from_plain(cls, data: Mapping[str, object]) -> "ArchiveSpec":
        return cls(
            ArchiveKind(str(data["kind"])),
            tuple(float(v) for v in data["epsilon"]),  # type: ignore[union-attr,attr-defined]
            tuple(float(v) for v in data["anchors"]),  # type: ignore[union-attr,attr-defined]
        )


def parse_epsilon(text: str, names: Sequence[str]) -> dict[str, float]:
    """`makespan_s=300,fuel_kg=20` -> {"makespan_s": 300.0, "fuel_kg": 20.0}; ValueError naming
    the part that is wrong and the valid names."""
    values: dict[str, float] = {}
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        name, equals, number = part.partition("=")
        name = name.strip()
        if not equals or name not in names:
            raise ValueError(f"--epsilon {part!r}: expected NAME=VALUE with NAME one of {', '.join(names)}")
        try:
            value = float(number)
        except ValueError:
            raise ValueError(f"--epsilon {part!r}: {number.strip()!r} is not a number") from None
        if not math.isfinite(value) or value <= 0:
            raise ValueError(f"--epsilon {part!r}: a resolution must be a positive number")
        values[name] = value
    return values


@dataclass(frozen=True, slots=True)
class ArchiveChange:
    """What one offer did: plans that entered (0 if none), whether it was progress, and how
    many times the archive widened after it. A `full` archive also gives the plans that
    entered and the ones they pushed out (None: none), so that an archive of thousands of
    plans logs its change without comparing whole fronts (`ArchiveLog.record_change`)."""

    entered: int
    progress: bool
    widened: int = 0
    # Not compared: two changes are equal when they did the same (arrays have no single truth).
    entering: PlanBatch | None = field(default=None, compare=False)
    leaving: PlanBatch | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class Widening:
    """One widening: at `step` (the generation or coordinator round of the offer) the archive
    held `plans_before` plans; with resolutions `epsilon` (in `ArchiveSpec` order) it holds
    `plans_after`."""

    step: int
    epsilon: tuple[float, ...]
    plans_before: int
    plans_after: int

    def as_summary(self) -> dict[str, object]:
        return {"step": self.step, "epsilon": list(self.epsilon), "plans_before": self.plans_before,
                "plans_after": self.plans_after}

    @classmethod
    def from_summary(cls, data: Mapping[str, object]) -> Widening:
        epsilon = data["epsilon"]
        assert isinstance(epsilon, (list, tuple))
        return cls(int(data["step"]), tuple(float(e) for e in epsilon),  # type: ignore[call-overload]
                   int(data["plans_before"]), int(data["plans_after"]))  # type: ignore[call-overload]


class PlanArchive:
    """The valid plans a run keeps, of either kind (see the module docstring).

    `offer(batch)` takes valid plans only (violations 0) and reports the change; `front()` is
    the archive as a PlanBatch: the `full` kind in the order plans entered, the `epsilon` kind
    in the lexicographic order of their boxes. Both are deterministic functions of what was
    offered, in order.
    """

    def __init__(self, spec: ArchiveSpec, max_plans: int = 0) -> None:
        if not 0 <= max_plans <= MAX_ARCHIVE_MAX_PLANS:
            raise ValueError(f"archive_max_plans must lie in [0, {MAX_ARCHIVE_MAX_PLANS}], got {max_plans}")
        self.spec = spec
        self.max_plans = int(max_plans)
        self.widenings: list[Widening] = []
        self._plans: PlanBatch | None = None
        self._boxes: EpsilonArchive | None = None
        if spec.kind is ArchiveKind.EPSILON:
            self._boxes = EpsilonArchive(np.asarray(spec.epsilon), np.asarray(spec.anchors))
        self._next_id = 0
        self._ids = np.zeros(0, dtype=np.int64)  # aligned with self._plans (epsilon kind)

    def __len__(self) -> int:
        return 0 if self._plans is None else len(self._plans)

    @property
    def current_spec(self) -> ArchiveSpec:
        """The spec with the resolutions in use now (the initial ones until a widening)."""
        if not self.widenings:
            return self.spec
        return ArchiveSpec(self.spec.kind, self.widenings[-1].epsilon, self.spec.anchors)

    def as_summary(self, names: Sequence[str]) -> dict[str, object]:
        """summary.json's `archive`: the spec's (the resolutions it began with), and for an
        epsilon archive `max_plans`, the final resolutions and every widening."""
        summary = self.spec.as_summary(names)
        if self.spec.kind is ArchiveKind.EPSILON:
            summary["max_plans"] = self.max_plans
            summary["final_epsilon"] = dict(zip(names, self.current_spec.epsilon))
            summary["widenings"] = [w.as_summary() for w in self.widenings]
        return summary

    def front(self) -> PlanBatch | None:
        """The archived plans (None before any valid plan)."""
        return self._plans if self._plans is not None and len(self._plans) else None

    def offer(self, batch: PlanBatch, step: int = -1) -> ArchiveChange:
        """Offer valid plans at `step` (a generation or round, recorded with any widening)."""
        if len(batch) == 0:
            return ArchiveChange(0, False)
        if bool((batch.violations != 0).any()):
            raise ValueError("only valid plans can be archived")
        if self._boxes is None:
            return self._offer_full(batch)
        change = self._offer_epsilon(batch)
        widened = 0
        while self.max_plans and len(self) > self.max_plans:
            self._widen(step)
            widened += 1
        return ArchiveChange(change.entered, change.progress, widened) if widened else change

    def _widen(self, step: int) -> None:
        """Every resolution times WIDEN_FACTOR; the archived plans offered again in box order."""
        assert self._plans is not None
        plans, before = self._plans, len(self._plans)
        epsilon = tuple(float(e) * WIDEN_FACTOR for e in self.current_spec.epsilon)
        self._boxes = EpsilonArchive(np.asarray(epsilon), np.asarray(self.spec.anchors))
        self._plans, self._ids = None, np.zeros(0, dtype=np.int64)
        self._offer_epsilon(plans)
        self.widenings.append(Widening(step, epsilon, before, len(self)))

    def would_enter(self, batch: PlanBatch) -> np.ndarray:
        """(n,) bool: which valid plans of `batch` would be kept if offered now (a dry run)."""
        if len(batch) == 0:
            return np.zeros(0, dtype=bool)
        if self._boxes is None:
            current = self._plans.objectives if self._plans is not None else np.zeros((0, batch.objectives.shape[1]))
            enter, _ = dominance_update(current, batch.objectives)
            return enter
        trial = self._boxes.copy()
        return trial.update(batch.objectives, self._next_id + np.arange(len(batch), dtype=np.int64)).accepted

    def _offer_full(self, batch: PlanBatch) -> ArchiveChange:
        current = self._plans.objectives if self._plans is not None else np.zeros((0, batch.objectives.shape[1]))
        enter, leave = dominance_update(current, batch.objectives)
        if not enter.any():
            return ArchiveChange(0, False)
        entering = batch.take(np.flatnonzero(enter))
        leaving = None
        if self._plans is None:
            self._plans = entering
        else:
            if leave.any():
                leaving = self._plans.take(np.flatnonzero(leave))
            self._plans = PlanBatch.concat([self._plans.take(np.flatnonzero(~leave)), entering])
        return ArchiveChange(len(entering), True, entering=entering, leaving=leaving)

    def _offer_epsilon(self, batch: PlanBatch) -> ArchiveChange:
        assert self._boxes is not None
        ids = self._next_id + np.arange(len(batch), dtype=np.int64)
        self._next_id += len(batch)
        update = self._boxes.update(batch.objectives, ids)
        if not update.accepted.any() and not len(update.removed_ids):
            return ArchiveChange(0, False)
        pool = batch.take(np.flatnonzero(update.accepted))
        pool_ids = ids[update.accepted]
        if self._plans is not None and len(self._plans):
            pool = PlanBatch.concat([self._plans, pool])
            pool_ids = np.concatenate([self._ids, pool_ids])
        position = {int(i): k for k, i in enumerate(pool_ids)}
        order = np.asarray([position[int(i)] for i in self._boxes.ids], dtype=np.int64)
        self._plans = pool.take(order)
        self._ids = self._boxes.ids.copy()
        return ArchiveChange(int(update.accepted.sum()), bool(update.progress))

    def restore(self, plans: PlanBatch | None, widenings: Sequence[Widening] = ()) -> None:
        """Refill an empty archive with the plans of an earlier `front()` (a checkpoint) and the
        widenings it had made (its resolutions are the last one's)."""
        if len(self):
            raise ValueError("restore needs an empty archive")
        self.widenings = list(widenings)
        if self.widenings and self.spec.kind is ArchiveKind.EPSILON:
            self._boxes = EpsilonArchive(np.asarray(self.widenings[-1].epsilon), np.asarray(self.spec.anchors))
        if plans is not None and len(plans):
            self.offer(plans)


class ArchiveLog:
    """Every plan that entered an archive, identified by its plan key: its objectives, the
    generation (or coordinator round) it entered and the one it left (-1 while it stays), and
    the evaluation count and the seconds since the log began at each step in which the archive
    changed. The archive at step t is the rows with entered <= t and (left == -1 or left > t).

    Seconds are wall-clock measurements, so they differ between otherwise identical runs; they
    let time to target be read in seconds (bench/islands.py) as well as in evaluations."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        self._began = clock()
        self._open: dict[bytes, int] = {}  # plan key -> row, for plans in the archive now
        self._objectives: list[np.ndarray] = []
        self._entered: list[int] = []
        self._left: list[int] = []
        self._evaluations: dict[int, int] = {}
        self._seconds: dict[int, float] = {}

    def record(self, generation: int, evaluations: int, objectives: np.ndarray, keys: list[bytes]) -> None:
        """The archive after `generation` is `objectives` (n, 7) with plan `keys` (n,)."""
        current = set(keys)
        entering = [i for i, key in enumerate(keys) if key not in self._open]
        self.record_change(generation, evaluations, objectives[entering], [keys[i] for i in entering],
                           [k for k in self._open if k not in current])

    def record_change(self, generation: int, evaluations: int, entered: np.ndarray, entered_keys: list[bytes],
                      left_keys: list[bytes]) -> None:
        """The archive changed after `generation`: plans `entered_keys` with objectives
        `entered` (k, 7) came in, plans `left_keys` went. For an archive of thousands of plans
        that knows its change (the full archive), cheaper than `record` with the whole archive."""
        for key in left_keys:
            self._left[self._open.pop(key)] = generation
        for i, key in enumerate(entered_keys):
            if key not in self._open:
                self._open[key] = len(self._entered)
                self._objectives.append(np.asarray(entered[i], dtype=np.float64))
                self._entered.append(generation)
                self._left.append(-1)
        self._evaluations[generation] = evaluations
        self._seconds[generation] = round(self._clock() - self._began, 3)

    def document(self) -> dict[str, object]:
        objectives = np.asarray(self._objectives, dtype=np.float64).reshape(-1, N_OBJECTIVES)
        return {
            "objectives": objectives.tolist(),
            "entered": list(self._entered),
            "left": list(self._left),
            "evaluations": {str(g): e for g, e in sorted(self._evaluations.items())},
            "seconds": {str(g): t for g, t in sorted(self._seconds.items())},
        }

    def to_plain(self) -> dict[str, object]:
        return {
            "objectives": np.asarray(self._objectives, dtype="<f8").reshape(-1, N_OBJECTIVES).tobytes(),
            "entered": list(self._entered),
            "left": list(self._left),
            "open": [[key, row] for key, row in self._open.items()],
            "evaluations": [[g, e] for g, e in self._evaluations.items()],
            "seconds": [[g, t] for g, t in self._seconds.items()],
        }

    @classmethod
    def from_plain(cls, data: dict[str, object], clock: Callable[[], float] = time.monotonic) -> "ArchiveLog":
        log = cls(clock)
        log._objectives = list(np.frombuffer(bytes(data["objectives"]), dtype="<f8").reshape(-1, N_OBJECTIVES).copy())  # type: ignore[arg-type,call-overload]
        log._entered = [int(g) for g in data["entered"]]  # type: ignore[union-attr,attr-defined]
        log._left = [int(g) for g in data["left"]]  # type: ignore[union-attr,attr-defined]
        log._open = {bytes(key): int(row) for key, row in data["open"]}  # type: ignore[union-attr,misc,attr-defined]
        log._evaluations = {int(g): int(e) for g, e in data["evaluations"]}  # type: ignore[union-attr,misc,attr-defined]
        log._seconds = {int(g): float(t) for g, t in data.get("seconds", [])}  # type: ignore[union-attr,misc,attr-defined]
        # A resumed run's clock goes on from its last logged step, not from zero.
        log._began -= max(log._seconds.values(), default=0.0)
        return log
