"""The stopping rule of a search (docs/MODEL.md, "Archives and stopping"): steps in a row
without progress of the archive, counted only once it holds a valid plan. One rule for an
island's generations (`island.engine`), a coordinator's rounds (`coordinator.state`) and a
sync run's epochs (`coordinator.sync`)."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["StallRule"]


@dataclass(slots=True)
class StallRule:
    """Fed once per step (generation, round or epoch) with whether the archive holds a valid
    plan and whether the step made progress. `stalled` counts the steps without progress up to
    and including the latest; a step may count for several (`steps`: a coordinator's round
    that covered several report intervals). A run without a valid plan never stalls: it runs
    to its step limit (the paper's datasets 15-16)."""

    stall_limit: int
    stalled: int = 0
    first_valid_step: int | None = None
    changed: bool = False

    def update(self, step: int, has_front: bool, progressed: bool, steps: int = 1) -> None:
        self.changed = progressed
        if has_front and self.first_valid_step is None:
            self.first_valid_step = step
        if progressed or not has_front:
            self.stalled = 0
        else:
            self.stalled += steps

    @property
    def exhausted(self) -> bool:
        """The stall count reached the limit (a count restored from a checkpoint included)."""
        return self.stalled >= self.stall_limit

    @property
    def converged(self) -> bool:
        """Exhausted after a valid plan was seen: the engine's stop."""
        return self.first_valid_step is not None and self.exhausted
