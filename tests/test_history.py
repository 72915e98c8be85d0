"""history.json (docs/FORMATS.md): the per-generation record `wrnsga solve` writes, single
island and island model, its running-bounds hypervolume and the coordinator's rows."""
from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import matplotlib.image as mpimg
import msgpack
import numpy as np
import pytest
from samples import DIMS, random_plans
from typer.testing import CliRunner

from common.mission.encoding import PlanBatch
from common.reports.outputs import HISTORY_FORMAT, RunningHypervolume
from common.search.strategies import StrategyMix
from common.bus.wire import FrontMessage, IslandProgress, IslandStatus
from coordinator.state import RunState, StopRule
from wrnsga.cli import app

DATA = Path(__file__).resolve().parent / "data"


def test_running_hypervolume_keeps_the_widest_bounds_by_hand() -> None:
    """2 objectives, points (0,2), (1,1), (2,0): bounds [0,2]^2, normalised (0,1), (.5,.5),
    (1,0); against the reference (1.1, 1.1) the dominated area is .5*.1 + .5*.6 + .1*1.1 = .46,
    over the box 1.21 -> .46/1.21. A later front of the single point (1,1) keeps those bounds
    (running): (.5,.5) -> .6*.6/1.21; on its own bounds (ideal == nadir, mapped to 0) it would
    fill the box: 1."""
    running = RunningHypervolume()
    assert running.reference == 1.1
    assert running.measure(np.zeros((0, 2))) == 0.0
    assert running.measure(np.array([[0.0, 2.0], [1.0, 1.0], [2.0, 0.0]])) == pytest.approx(0.46 / 1.21)
    assert running.measure(np.array([[1.0, 1.0]])) == pytest.approx(0.36 / 1.21)
    assert RunningHypervolume().measure(np.array([[1.0, 1.0]])) == pytest.approx(1.0)


def _report(island: str, seq: int, front_size: int) -> FrontMessage:
    progress = IslandProgress(generation=seq, evaluations=10 * seq, front_size=front_size)
    return FrontMessage("r", island, seq, IslandStatus.RUNNING, StrategyMix.paper_best(), progress, None)


def test_run_state_records_island_reports_rounds_and_survives_a_checkpoint() -> None:
    """One row per accepted island report (a stale seq adds none), one "global" row per round
    with the global front's size at the most generations reported, a measured hypervolume every
    `hv_every_rounds` rounds and in the final row; the rows survive snapshot and restore."""
    state = RunState(StopRule(expected_islands=2, stall_rounds=50, grace_s=100.0), 1, None, began_at=0.0)
    state.history.hv_every_rounds = 2
    for k in range(2):
        state.assign(f"i{k}", 0.0)
        state.island_up(f"i{k}", 0.0)
    plans = random_plans(5, DIMS, 0)
    plans = PlanBatch(plans.genomes, plans.objectives, np.zeros(5, np.int32))
    for seq in (1, 2, 3):
        state.accept_report(_report("i0", seq, 3 * seq), plans if seq == 1 else None, 1.0)
        state.accept_report(_report("i0", seq, 99), None, 1.0)  # same seq again: ignored
        state.accept_report(_report("i1", seq + 4, seq), None, 1.0)
    rows = state.history.rows
    assert [(r["island"], r["generation"], r["front_size"]) for r in rows if r["island"] != "global"] == [
        ("i0", 1, 3), ("i1", 5, 1), ("i0", 2, 6), ("i1", 6, 2), ("i0", 3, 9), ("i1", 7, 3)]
    size = len(state.front)  # type: ignore[arg-type]
    globals_ = [r for r in rows if r["island"] == "global"]
    assert [(r["round"], r["generation"], r["front_size"]) for r in globals_] == [(1, 5, size), (2, 6, size), (3, 7, size)]
    assert [r["hypervolume"] is not None for r in globals_] == [False, True, False]
    data = msgpack.unpackb(msgpack.packb(state.snapshot(2.0)), raw=False, strict_map_key=False)
    fresh = RunState(StopRule(expected_islands=2), 1, None, began_at=0.0)
    fresh.restore(data, DIMS, 10.0)
    document = fresh.finish_history()
    assert document["format"] == HISTORY_FORMAT and document["hypervolume"]["exact"] is False
    assert document["generations"][:-1] == rows
    final = document["generations"][-1]
    assert final["island"] == "global" and final["final"] and final["front_size"] == size
    assert final["hypervolume"] is not None and 0.0 <= final["hypervolume"] <= 1.0
    # The global archive's log came through the checkpoint: the front entered in round 1.
    log = document["archive_log"]
    assert log["unit"].startswith("rounds") and log["entered"] == [1] * size and log["left"] == [-1] * size
    np.testing.assert_allclose(np.sort(np.asarray(log["objectives"]), axis=0), np.sort(state.front.objectives, axis=0))  # type: ignore[union-attr]


@pytest.mark.timeout(60)
def test_island_model_writes_history_with_both_islands_and_global(tmp_path: Path) -> None:
    """`wrnsga solve --islands 2 --in-process` writes history.json with rows of island-0,
    island-1 and "global"; each island's last row is its last reported generation (summary.json's
    count minus one) and front size, the last global row is the final front, hypervolume measured;
    `wrnsga plot` on the run draws a non-blank convergence figure."""
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["solve", str(DATA / "tiny.json"), "--out", str(out), "--islands", "2",
                                      "--in-process", "--max-generations", "12", "--offspring-size", "60",
                                      "--migration-interval", "3", "--seed", "2"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    history = json.loads((out / "history.json").read_text())
    assert history["format"] == HISTORY_FORMAT
    rows = history["generations"]
    assert set(Counter(r["island"] for r in rows)) == {"island-0", "island-1", "global"}
    for island in summary["islands"]:
        mine = [r for r in rows if r["island"] == island["id"]]
        assert len(mine) == island["reports"]
        assert mine[-1]["generation"] == island["generations"] - 1
        assert mine[-1]["front_size"] == island["front_size"]
        assert all(r["hypervolume"] is None for r in mine)
        generations = [r["generation"] for r in mine]
        assert generations == sorted(generations)
    final = rows[-1]
    assert final["island"] == "global" and final["final"] and final["front_size"] == summary["front_size"]
    assert final["valid_plans"] == summary["valid_plans"] and final["hypervolume"] is not None
    assert final["generation"] == summary["generations"] - 1
    figures = tmp_path / "fig"
    result = CliRunner().invoke(app, ["plot", str(out), "--out", str(figures)])
    assert result.exit_code == 0, result.output
    assert "convergence curves skipped" not in result.output
    image = mpimg.imread(figures / "convergence.png")[..., :3]
    coloured = ((image.max(axis=-1) - image.min(axis=-1)) > 0.2).mean()
    assert float(image.var()) > 1e-3 and coloured > 0.003, "the convergence figure is blank"


def test_coordinator_history_stays_bounded():
    """On a long run the coordinator's history keeps at most `max_rows` rows (thinned by
    halves, so still spread over the whole run) and always the latest row."""
    from coordinator.state import RunHistory

    history = RunHistory(hv_every_rounds=5, max_rows=100)
    for r in range(1, 1001):
        history.round_ended(r, None, generation=r)
    assert len(history.rows) <= 100
    assert history.rows[-1]["round"] == 1000
    rounds = [row["round"] for row in history.rows]
    assert rounds == sorted(rounds) and rounds[0] == 1
    assert any(row["hypervolume"] is not None for row in history.rows)
