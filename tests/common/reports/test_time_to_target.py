"""Time to target from an archive log (common/reports/time_to_target.py)."""
from __future__ import annotations

import numpy as np

from common.reports.time_to_target import ArchiveHistory
from common.search.hypervolume import Normalisation, hv_approx


def _log() -> dict[str, object]:
    """One plan per step moving towards the ideal: at step 0 all objectives 0.8 of the box,
    step 3: 0.5, step 7: 0.2, step 9: 0.0 (the reference front), each replacing the last."""
    levels = [0.8, 0.5, 0.2, 0.0]
    steps = [0, 3, 7, 9]
    return {
        "objectives": [[level] * 7 for level in levels],
        "entered": steps,
        "left": steps[1:] + [-1],
        "evaluations": {str(s): 100 * (s + 1) for s in steps},
    }


def test_the_archive_at_a_step_is_what_had_entered_and_not_left() -> None:
    """Between logged steps the archive is the last logged one; after the last, the final."""
    history = ArchiveHistory.of(_log())
    assert history.archive_at(0).tolist() == [[0.8] * 7]
    assert history.archive_at(5).tolist() == [[0.5] * 7]
    assert history.archive_at(9).tolist() == [[0.0] * 7]


def test_targets_are_reached_at_the_first_step_that_passes_them() -> None:
    """Bounds [0, 1] per objective, reference 1.1: a plan at level x dominates ((1.1 - x)/1.1)^7
    of the box: 0.8 -> 1.1e-4, 0.5 -> 0.0144, 0.2 -> 0.2454, 0.0 -> 1. Against the final value
    1, 90 %, 95 % and 99 % are first reached at step 9; against a reference of 0.26, 90 %
    (0.234) is reached at step 7 and 95 % (0.247) only at step 9."""
    history = ArchiveHistory.of(_log())
    bounds = Normalisation(np.zeros(7), np.ones(7))
    final = hv_approx(np.zeros((1, 7)), bounds, n_samples=1 << 14)
    figures = history.time_to_target(bounds, final)
    assert figures["ttt_90_generation"] == figures["ttt_95_generation"] == figures["ttt_99_generation"] == 9
    assert figures["ttt_99_evaluations"] == 1000
    lower = history.time_to_target(bounds, 0.26)
    assert lower["ttt_90_generation"] == 7 and lower["ttt_90_evaluations"] == 800
    assert lower["ttt_95_generation"] == 9
    assert history.time_to_target(bounds, 2.0)["ttt_90_generation"] is None  # never reached
    assert history.time_to_target(None, 1.0)["ttt_90_generation"] is None


def test_the_archive_within_a_budget_is_the_last_step_that_fits_it() -> None:
    """Steps 0, 3, 7, 9 used 100, 400, 800, 1000 evaluations: 799 evaluations buy step 3's
    archive, 800 step 7's, 99 nothing yet."""
    history = ArchiveHistory.of(_log())
    assert history.archive_within(799).tolist() == [[0.5] * 7]
    assert history.archive_within(800).tolist() == [[0.2] * 7]
    assert history.archive_within(10**6).tolist() == [[0.0] * 7]
    assert history.archive_within(99).shape == (0, 7)


def test_targets_in_seconds_come_from_the_logs_clock() -> None:
    """A log that timed its steps at 1, 2, 4 and 8 s reaches 90 % of 0.26 at step 7, 4 s in; a
    log written before steps were timed has no seconds to give."""
    timed = {**_log(), "seconds": {"0": 1.0, "3": 2.0, "7": 4.0, "9": 8.0}}
    bounds = Normalisation(np.zeros(7), np.ones(7))
    figures = ArchiveHistory.of(timed).time_to_target(bounds, 0.26, units=("seconds", "evaluations"))
    assert figures["ttt_90_seconds"] == 4.0 and figures["ttt_90_evaluations"] == 800
    assert figures["ttt_95_seconds"] == 8.0
    untimed = ArchiveHistory.of(_log()).time_to_target(bounds, 0.26, units=("seconds",))
    assert untimed["ttt_90_seconds"] is None
    assert ArchiveHistory.of(timed).first_reaching([0.01, 0.5, 5.0], bounds) == [1, 3, None]
