"""When an asynchronous island reports (island/reporting.py), tick by tick, worked out by hand."""
from __future__ import annotations

import pytest

from island.reporting import ReportSchedule


def _run(schedule: ReportSchedule, changes: list[bool]) -> str:
    """One letter per tick: s(kip), h(eartbeat), n(ew plans), a(ll)."""
    letters = {"skip": "s", "none": "h", "new": "n", "all": "a"}
    return "".join(letters[schedule.tick(changed)] for changed in changes)


def test_a_front_that_never_changes_sends_only_heartbeats() -> None:
    """First tick reports; then a heartbeat every 5th tick; never the whole front (unchanged)."""
    assert _run(ReportSchedule(), [False] * 26) == "h" + "ssssh" * 5


def test_a_front_that_changes_every_tick_sends_new_plans_every_4th_and_the_whole_front_every_20th() -> None:
    """Ticks 1-3 none due (the first is a heartbeat), new plans at ticks 4, 8, ... 16, the whole
    front at tick 20 (changed since it was last sent, never), then new plans again 4 ticks later."""
    assert _run(ReportSchedule(), [True] * 24) == "hssn" + "sssn" * 3 + "sssa" + "sssn"


def test_a_change_after_a_quiet_spell_goes_out_at_once_and_heartbeats_fill_the_gaps() -> None:
    """Quiet for 7 ticks (heartbeat at 1 and 6), a change at tick 8: 7 ticks since plans were
    last sent, so its new plans go out at once; the next heartbeat 5 ticks after that."""
    changes = [False] * 7 + [True] + [False] * 5
    assert _run(ReportSchedule(), changes) == "hsssshs" + "n" + "ssssh"


def test_a_whole_front_waits_for_a_change_and_the_coordinator_can_ask_for_it() -> None:
    """Past 20 ticks without a whole front, the first change sends the whole front rather than
    the new plans; the coordinator's request sends it at once, changed or not."""
    schedule = ReportSchedule()
    assert _run(schedule, [False] * 25) == "h" + "ssssh" * 4 + "ssss"
    assert schedule.tick(True) == "all"
    assert schedule.tick(False, resend=True) == "all"
    assert schedule.tick(False) == "skip"


def test_adaptive_runs_report_at_every_tick() -> None:
    """every_tick: a heartbeat where a fixed-mix island would skip; plans as before."""
    assert _run(ReportSchedule(every_tick=True), [True] * 8) == "hhhnhhhn"


def test_counts_are_checked() -> None:
    with pytest.raises(ValueError, match="heartbeat_every must be at least 1"):
        ReportSchedule(heartbeat_every=0)
