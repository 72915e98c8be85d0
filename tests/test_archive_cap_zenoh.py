"""The archive's cap in the island model over real loopback Zenoh: the islands learn it from the
run settings, and the coordinator's global archive widens past it and says so in summary.json."""
from __future__ import annotations

from pathlib import Path

import wrnsga

MISSION = Path(__file__).resolve().parents[1] / "missions" / "dataset-01.json"


def test_the_global_archive_widens_past_the_cap_in_a_sync_run() -> None:
    result = wrnsga.solve(MISSION, islands=2, in_process=True, seed=3, max_generations=25, archive_max_plans=6,
                          sync=True)
    archive = result.summary["archive"]
    assert result.summary["settings"]["archive_max_plans"] == 6 and archive["max_plans"] == 6
    assert archive["widenings"], "the cap was never reached: the test proves nothing"
    assert 0 < len(result.front) <= 6
    widened = archive["widenings"][-1]
    assert widened["plans_before"] > 6 >= widened["plans_after"]
    assert list(archive["final_epsilon"].values()) == widened["epsilon"]
