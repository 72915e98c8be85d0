"""Time to target (docs/MODEL.md, "Time to target"): when a run's archive first reaches a share
of a reference hypervolume, read off its archive log (every plan that entered the archive, with
the generation or round it entered and left).

The hypervolume is the deterministic quasi-Monte-Carlo estimate (`hv_approx`) on given bounds:
exact 7-D hypervolumes of a few hundred plans take about a second each, and a run has hundreds
of steps. The first step reaching a target is found by bisection over the steps at which the
archive changed; an epsilon archive's hypervolume rises but for small dips (a box's plan
replaced by one nearer the corner), so this is the first crossing but for such dips.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from common.search.hypervolume import Normalisation, hv_approx

__all__ = ["TARGETS", "TTT_SAMPLES", "ArchiveHistory", "target_key"]

TARGETS = (0.90, 0.95, 0.99)
TTT_SAMPLES = 1 << 14
"""Directions of the estimate: about 7 ms for 200 plans in 7-D, within 0.1 % of the exact value."""


def target_key(target: float, unit: str, name: str = "ttt") -> str:
    """`ttt_95_generation` for target 0.95 and unit "generation"; `name` tells the figures of
    one reference from another's (`ttt_median_95_generation`)."""
    return f"{name}_{round(target * 100)}_{unit}"


@dataclass(frozen=True, slots=True)
class ArchiveHistory:
    """An archive log as arrays: objectives (n, 7), entered (n,) and left (n,) steps (-1: still
    in), and at each step in which the archive changed (ascending) the evaluation count and,
    when the log has them (logs written before they were kept do not), the seconds since the
    run began."""

    objectives: np.ndarray
    entered: np.ndarray
    left: np.ndarray
    steps: np.ndarray
    evaluations: np.ndarray
    seconds: np.ndarray | None = None

    @classmethod
    def of(cls, log: Mapping[str, object]) -> "ArchiveHistory":
        """From an archive log as history.json and study run files keep it."""
        counts = {int(step): int(n) for step, n in log["evaluations"].items()}  # type: ignore[union-attr,attr-defined]
        steps = np.asarray(sorted(counts), dtype=np.int64)
        clock = log.get("seconds")
        seconds = None
        if isinstance(clock, Mapping) and clock:
            times = {int(step): float(t) for step, t in clock.items()}
            seconds = np.asarray([times[int(s)] for s in steps], dtype=np.float64)
        return cls(
            np.asarray(log["objectives"], dtype=np.float64).reshape(-1, 7),
            np.asarray(log["entered"], dtype=np.int64),
            np.asarray(log["left"], dtype=np.int64),
            steps,
            np.asarray([counts[int(s)] for s in steps], dtype=np.int64),
            seconds,
        )

    def archive_at(self, step: int) -> np.ndarray:
        """(k, 7) the objectives of the archive after `step`."""
        alive = (self.entered <= step) & ((self.left < 0) | (self.left > step))
        return self.objectives[alive]

    def archive_within(self, evaluations: int) -> np.ndarray:
        """(k, 7) the archive as it stood once `evaluations` plans had been evaluated: after the
        last logged step that had not used more (empty if even the first step used more)."""
        k = int(np.searchsorted(self.evaluations, evaluations, side="right")) - 1
        return self.archive_at(int(self.steps[k])) if k >= 0 else self.objectives[:0]

    def hypervolume_curve(self, bounds: Normalisation, n_samples: int = TTT_SAMPLES) -> np.ndarray:
        """(len(steps),) the archive's hypervolume after each logged step."""
        return np.asarray([hv_approx(self.archive_at(int(s)), bounds, n_samples=n_samples) for s in self.steps])

    def first_reaching(self, goals: Sequence[float], bounds: Normalisation,
                       n_samples: int = TTT_SAMPLES) -> list[int | None]:
        """For each hypervolume goal, the index into `steps` of the first logged step whose
        archive reaches it (None: never reached), by bisection; estimates are shared across goals."""
        cache: dict[int, float] = {}

        def hv_at(k: int) -> float:
            if k not in cache:
                cache[k] = hv_approx(self.archive_at(int(self.steps[k])), bounds, n_samples=n_samples)
            return cache[k]

        last = len(self.steps) - 1
        found: list[int | None] = []
        for goal in goals:
            if last < 0 or hv_at(last) < goal:
                found.append(None)
                continue
            low, high = -1, last  # the archive after steps[high] reaches the goal
            while high - low > 1:
                middle = (low + high) // 2
                if hv_at(middle) >= goal:
                    high = middle
                else:
                    low = middle
            found.append(high)
        return found

    def time_to_target(self, bounds: Normalisation | None, reference_hv: float | None,
                       targets: Sequence[float] = TARGETS, n_samples: int = TTT_SAMPLES,
                       units: Sequence[str] = ("generation", "evaluations"),
                       name: str = "ttt") -> dict[str, int | float | None]:
        """{ttt_90_generation, ttt_90_evaluations, ...}: the first logged step whose archive
        reaches target x reference_hv, its evaluation count and (unit "seconds", when the log
        has them) the seconds since the run began (None: never reached); keys named by `name`."""
        figures: dict[str, int | float | None] = {target_key(t, unit, name): None for t in targets for unit in units}
        if bounds is None or not reference_hv or not len(self.steps):
            return figures
        columns: dict[str, np.ndarray | None] = {"generation": self.steps, "evaluations": self.evaluations,
                                                 "seconds": self.seconds}
        hits = self.first_reaching([t * reference_hv for t in targets], bounds, n_samples)
        for target, hit in zip(targets, hits):
            for unit in units:
                column = columns[unit]
                if hit is not None and column is not None:
                    figures[target_key(target, unit, name)] = column[hit].item()
        return figures
