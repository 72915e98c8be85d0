"""Tests of the one stopping rule `common.search.stall.StallRule` (engine, coordinator, sync)."""
from __future__ import annotations

from common.search.stall import StallRule
from coordinator.sync import EpochSync
from island.engine import StallRule as EngineStallRule


def test_stall_rule_fires_exactly_after_s_steps_without_progress() -> None:
    """Fed steps: nothing valid for 3 steps (never counts), a front at step 3 (progress),
    progress again at 5, then none: converged first at step 5 + S, not before."""
    s = 3
    rule = StallRule(s)
    has_front = [False, False, False, True, True, True, True, True, True, True]
    progressed = [False, False, False, True, False, True, False, False, False, False]
    seen = []
    for step, (front, progress) in enumerate(zip(has_front, progressed)):
        rule.update(step, front, progress)
        seen.append((rule.changed, rule.stalled, rule.converged))
    assert rule.first_valid_step == 3
    assert [c for c, _, _ in seen] == progressed
    assert [n for _, n, _ in seen] == [0, 0, 0, 0, 1, 0, 1, 2, 3, 4]
    assert [v for _, _, v in seen] == [False] * 8 + [True, True]


def test_stall_rule_never_converges_without_valid_plans() -> None:
    """No valid plan forever never stalls: a run without valid plans runs to its limit."""
    rule = StallRule(2)
    for step in range(20):
        rule.update(step, False, False)
    assert not rule.converged and not rule.exhausted and rule.stalled == 0


def test_a_step_counts_for_the_intervals_it_covered_and_progress_resets() -> None:
    """A coordinator's round that covered 3 report intervals adds 3; a restored count exhausts
    the rule without a valid plan seen since (the coordinator's stop), not the engine's."""
    rule = StallRule(5)
    rule.update(1, True, False, 3)
    rule.update(2, True, False, 1)
    assert rule.stalled == 4 and not rule.exhausted
    rule.update(3, True, False, 2)
    assert rule.stalled == 6 and rule.exhausted and rule.converged
    rule.update(4, True, True, 4)
    assert rule.stalled == 0 and not rule.exhausted
    restored = StallRule(5, stalled=5)
    assert restored.exhausted and not restored.converged


def test_engine_and_sync_use_the_same_rule() -> None:
    """The engine re-exports the rule; a sync run's stall is the rule's count (0 without a
    valid plan, +1 per merged epoch without progress, 0 after progress)."""
    assert EngineStallRule is StallRule
    sync = EpochSync(stall_epochs=2, timeout_s=5.0, lost_grace_s=1.0)
    counts = []
    for epoch, (progressed, valid) in enumerate([(False, False), (True, True), (False, True), (False, True)], 1):
        sync.epoch_merged(epoch, progressed, valid, float(epoch))
        counts.append(sync.stalled)
    assert counts == [0, 0, 1, 2]
    assert sync.stop_epoch == 4
