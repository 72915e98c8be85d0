"""When an island of an asynchronous run reports, and with which plans (docs/PROTOCOL.md,
"Reports"): only when its archive changed, else a heartbeat now and then, so that a coordinator
of many islands receives a few messages per island and second instead of one per generation.

At every report tick (every `report_interval` generations) `ReportSchedule.tick` says:
  * "all", the whole front: when the coordinator asks for it, or when `resend_every` ticks
    have passed since the last whole front and the front has changed since (it repairs what
    lost reports of new plans left out);
  * "new", the plans new to the front since plans were last sent: when the front changed and
    `front_every` ticks have passed since plans were last sent;
  * "none", a heartbeat (progress only): when `heartbeat_every` ticks have passed since the last
    report, or at every tick when `every_tick` (adaptive runs: the coordinator credits and
    switches mixes per round, and rounds wait for every island's report);
  * "skip": nothing this tick.
The first tick always reports (the coordinator counts an island as running from its first
report). Sync runs do not use this: they report every epoch (island/worker.py `_loop_sync`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

__all__ = ["ReportKind", "ReportSchedule"]

ReportKind = Literal["skip", "none", "new", "all"]


@dataclass(slots=True)
class ReportSchedule:
    """The choice above, fed once per report tick; counts are in ticks."""

    front_every: int = 4
    resend_every: int = 20
    heartbeat_every: int = 5
    every_tick: bool = False
    _changed: bool = field(default=False, init=False)  # since plans were last sent
    _changed_since_full: bool = field(default=False, init=False)
    _since_plans: int = field(default=0, init=False)
    _since_full: int = field(default=0, init=False)
    _since_report: int = field(default=-1, init=False)  # -1: nothing sent yet

    def __post_init__(self) -> None:
        for name in ("front_every", "resend_every", "heartbeat_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")

    def tick(self, front_changed: bool, resend: bool = False) -> ReportKind:
        """What to send at this tick; `front_changed`: the front changed since the last tick,
        `resend`: the coordinator asked for the whole front."""
        self._changed = self._changed or front_changed
        self._changed_since_full = self._changed_since_full or front_changed
        self._since_plans += 1
        self._since_full += 1
        first = self._since_report < 0
        self._since_report += 1
        kind: ReportKind
        if resend or (self._since_full >= self.resend_every and self._changed_since_full):
            kind = "all"
            self._changed = self._changed_since_full = False
            self._since_plans = self._since_full = 0
        elif self._changed and self._since_plans >= self.front_every:
            kind = "new"
            self._changed = False
            self._since_plans = 0
        elif first or self.every_tick or self._since_report >= self.heartbeat_every:
            kind = "none"
        else:
            return "skip"
        self._since_report = 0
        return kind
