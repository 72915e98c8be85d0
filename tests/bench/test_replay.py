"""Replay islands (bench/replay.py) against a real coordinator over loopback Zenoh: they join as
islands do, their reports all arrive, and the global archive is the merge of what they sent."""
from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import replace
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from bench.coordinator_scale import merge_check
from bench.replay import NEW, NONE, Report, ReplayIsland, ReplayOptions, TraceFile, record_traces, report_stream
from common.bus.wire import Dims, RunSettings
from common.bus.zenoh_config import ZenohSettings
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from coordinator.service import Coordinator, CoordinatorOptions
from coordinator.state import StopRule

TINY = Path(__file__).resolve().parents[1] / "data" / "tiny.json"
SETTINGS = RunSettings(population_size=12, offspring_size=40)


@pytest.fixture(scope="module")
def traces(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, TraceFile, Fitness]:
    fitness = Fitness.of(load_mission(TINY))
    path = tmp_path_factory.mktemp("traces") / "tiny.msgpack"
    record_traces(fitness, TINY.name, SETTINGS, traces=2, generations=40).save(path)
    return path, TraceFile.load(path, Dims.of_mission(fitness.mission)), fitness


def test_the_report_stream_follows_the_worker(traces: tuple[Path, TraceFile, Fitness]) -> None:
    """The islands' own schedule (island.reporting) at the recorded pace: the first generation
    reports, never more than 5 ticks go by without a report, new plans at most every 4th tick;
    past the recording (a converged tail, front unchanged) heartbeats every 5th tick only."""
    _, trace_file, _ = traces
    trace = trace_file.traces[0]
    stream = report_stream(trace, duration_s=float(trace.step_cpu_s.sum()) * 2)
    generations = [r.progress.generation for r in stream]
    assert generations[0] == 0 and all(0 < b - a <= 5 for a, b in pairwise(generations))
    news = [r.progress.generation for r in stream if r.kind == NEW]
    assert news and news[0] == 3 and all(b - a >= 4 for a, b in pairwise(news))
    tail = [r for r in stream if r.progress.generation >= trace.generations + 20]
    assert len(tail) > 2 and {r.kind for r in tail} == {NONE}
    assert {b.progress.generation - a.progress.generation for a, b in pairwise(tail)} == {5}
    assert len(stream) < trace.generations  # fewer reports than generations
    assert np.all(np.diff([r.at_s for r in stream]) > 0)
    every_5 = report_stream(trace, duration_s=float(trace.step_cpu_s.sum()), report_interval=5)
    assert every_5[0].progress.generation == 0 and all(r.progress.generation % 5 == 0 for r in every_5)


@pytest.mark.slow
def test_replay_islands_join_a_coordinator_and_every_report_arrives(
    traces: tuple[Path, TraceFile, Fitness], free_port: int, run_id: str
) -> None:
    """Three replay islands join a real coordinator (mission query, token, start), replay for
    two seconds and send their last reports on stop: the coordinator counts every report they
    put, drops none, and its archive holds the boxes of the offline merge of what they sent."""
    path, trace_file, fitness = traces
    endpoint = f"tcp/127.0.0.1:{free_port}"
    options = CoordinatorOptions(run_id=run_id, zenoh=ZenohSettings(listen=(endpoint,)), settings=SETTINGS,
                                 rule=StopRule(expected_islands=3, stall_rounds=10**6, time_limit_s=2.0))
    template = ReplayOptions(endpoint, run_id, "", duration_s=2.0, margin_s=5.0, join_timeout_s=20.0)
    with Coordinator(fitness.mission, options, fitness) as coordinator:
        results = {}
        replayers = [ReplayIsland(replace(template, island=f"replay-{k}"), trace_file) for k in range(3)]
        threads = [threading.Thread(target=lambda r=r: results.setdefault(r.options.island, r.run())) for r in replayers]
        for thread in threads:
            thread.start()
        result = coordinator.run()
        for thread in threads:
            thread.join(30.0)
    assert set(results) == {"replay-0", "replay-1", "replay-2"}
    islands = list(results.values())
    assert sorted(r.slot for r in islands) == [0, 1, 2] and [r.trace for r in islands if r.slot == 2] == [0]
    assert all(r.final_sent and r.steps > 10 and r.stop_reason == "coordinator: time limit" for r in islands)
    assert result.messages_received == sum(r.messages_sent for r in islands)
    assert result.dropped == {}
    assert {i["status"] for i in result.islands} == {"stopped"}
    check = merge_check(trace_file, islands, result.front, coordinator.archive_spec, template)
    assert check["boxes_equal"] and check["archived_plans_were_sent"] and check["global_front"] > 0


class _Lossy:
    """A publisher that loses every `every`-th report on the way (it never reaches Zenoh)."""

    def __init__(self, inner: object, every: int) -> None:
        self.inner, self.every, self.puts, self.lost = inner, every, 0, 0

    def put(self, payload: bytes) -> None:
        self.puts += 1
        if self.puts % self.every == 0:
            self.lost += 1
            return
        self.inner.put(payload)  # type: ignore[attr-defined]


class _LossyReplayIsland(ReplayIsland):
    def _replay(self, keys: object, publisher: object, payloads: Sequence[bytes], stream: Sequence[Report],
                on_event: Callable[[str, dict[str, object]], None] | None) -> None:
        self.lossy = _Lossy(publisher, 3)
        super()._replay(keys, self.lossy, payloads, stream, on_event)  # type: ignore[arg-type]


@pytest.mark.slow
def test_reports_lost_on_the_way_are_counted_from_the_seq_gaps(
    traces: tuple[Path, TraceFile, Fitness], free_port: int, run_id: str
) -> None:
    """Two replay islands lose every third report on purpose: the coordinator receives the rest,
    drops nothing, and counts exactly the lost ones, per island and in all (summary.json's
    `lost_reports`)."""
    _, trace_file, fitness = traces
    endpoint = f"tcp/127.0.0.1:{free_port}"
    options = CoordinatorOptions(run_id=run_id, zenoh=ZenohSettings(listen=(endpoint,)), settings=SETTINGS,
                                 rule=StopRule(expected_islands=2, stall_rounds=10**6, time_limit_s=2.0))
    template = ReplayOptions(endpoint, run_id, "", duration_s=2.0, margin_s=5.0, join_timeout_s=20.0)
    with Coordinator(fitness.mission, options, fitness) as coordinator:
        replayers = [_LossyReplayIsland(replace(template, island=f"lossy-{k}"), trace_file) for k in range(2)]
        threads = [threading.Thread(target=r.run) for r in replayers]
        for thread in threads:
            thread.start()
        result = coordinator.run()
        for thread in threads:
            thread.join(30.0)
    lost = {r.options.island: r.lossy.lost for r in replayers}
    assert all(n >= 3 for n in lost.values()), lost
    assert result.dropped == {}
    assert result.messages_received == sum(r.result.messages_sent - r.lossy.lost for r in replayers)
    assert {i["id"]: i["lost_reports"] for i in result.islands} == lost
    assert result.lost_reports == sum(lost.values())
