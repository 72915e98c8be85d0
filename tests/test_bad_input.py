"""Bad input on the bus (issue 6, item 3): whatever a peer sends, receivers drop, count and log it,
and a malicious plan never crashes an island nor enters a front. No Zenoh needed: these drive the
decoders, the island engine and the coordinator's message handler directly."""
from __future__ import annotations

import logging

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from common.mission.encoding import PlanBatch
from common.errors import ProtocolError
from common.fitness.evaluator import Fitness
from common.files.mission_file import load_mission
from common.search.pareto import plan_keys
from common.search.strategies import StrategyMix
from common.bus.wire import (
    Dims,
    EpochMessage,
    FrontMessage,
    IslandProgress,
    IslandStatus,
    MigrantsMessage,
    MissionMessage,
    RunSettings,
    StopMessage,
    TopologyKind,
    TopologyMessage,
)
from common.bus.zenoh_config import ZenohSettings
from coordinator.service import Coordinator, CoordinatorOptions
from coordinator.state import StopRule
from island.engine import Engine, EngineSettings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUN = "rbad"
MISSION = load_mission(ROOT / "tests" / "data" / "tiny.json")
FITNESS = Fitness.of(MISSION)
DIMS = Dims.of_mission(MISSION)
ENGINE = EngineSettings(population_size=8, offspring_size=16, max_generations=1000)
GENOME_ARRAYS = ("assign", "path_profile", "sensor", "order", "gcs", "return_profile")


def honest_plans(n: int = 4, seed: int = 0) -> PlanBatch:
    """Plans evaluated on the mission's own fitness (what an honest island sends)."""
    engine = Engine(FITNESS, StrategyMix.paper_best(), ENGINE, seed=seed)
    engine.step()
    front = engine.front()
    return front.take(np.arange(min(n, len(front))))


def messages_of_every_kind() -> list[bytes]:
    plans = honest_plans(3)
    progress = IslandProgress(generation=3, evaluations=30, front_size=len(plans))
    return [
        MissionMessage(RUN, "coordinator", {"name": "m"}, DIMS, RunSettings()).encode(),
        TopologyMessage(RUN, "coordinator", 1, TopologyKind.RING, ("a", "b"), True).encode(),
        MigrantsMessage(RUN, "a", "b", 2, plans).encode(),
        FrontMessage(RUN, "a", 1, IslandStatus.RUNNING, StrategyMix.paper_best(), progress, plans, True).encode(),
        StopMessage(RUN, "coordinator", "done").encode(),
        EpochMessage(RUN, "coordinator", 3, None, "", True).encode(),
    ]


DECODERS = (
    lambda p, **kw: MissionMessage.decode(p, run=RUN, **kw),
    lambda p, **kw: TopologyMessage.decode(p, run=RUN, **kw),
    lambda p, **kw: MigrantsMessage.decode(p, run=RUN, dims=DIMS, **kw),
    lambda p, **kw: FrontMessage.decode(p, run=RUN, dims=DIMS, **kw),
    lambda p, **kw: StopMessage.decode(p, run=RUN, **kw),
    lambda p, **kw: EpochMessage.decode(p, run=RUN, **kw),
)


def reason(call: object) -> str:
    with pytest.raises(ProtocolError) as info:
        call()  # type: ignore[operator]
    return info.value.reason


def test_each_kind_of_bad_message_has_its_reason_on_every_topic() -> None:
    """Oversized, truncated, wrong-version, wrong-run and wrongly shaped copies of a valid message
    of every kind are refused by that kind's decoder with the documented reason."""
    for payload, decode in zip(messages_of_every_kind(), DECODERS):
        decode(payload)  # the original is fine
        data = msgpack.unpackb(payload, raw=False)
        assert reason(lambda: decode(payload, max_bytes=len(payload) - 1)) == "oversize"
        assert reason(lambda: decode(payload[: len(payload) // 2])) == "garbage"
        assert reason(lambda: decode(msgpack.packb({**data, "v": 2}))) == "version"
        assert reason(lambda: decode(msgpack.packb({**data, "run": "someone-else"}))) == "run"
        assert reason(lambda: decode(msgpack.packb({**data, "body": [1, 2, 3]}))) == "field"
        assert reason(lambda: decode(msgpack.packb({**data, "body": {}}))) == "field"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(GENOME_ARRAYS), st.data())
def test_a_malicious_migrant_never_crashes_the_island_nor_enters_its_front(name: str, data: st.DataObject) -> None:
    """A migrants message whose plan arrays have the right shape but arbitrary bytes (GCS or
    sensor indices out of range, orders that are no permutation, booleans other than 0/1) is
    either dropped as `plan`/`shape`, or accepted and then re-evaluated by the island: its front
    only ever holds plans whose figures are the mission's own evaluation."""
    payload = MigrantsMessage(RUN, "a", "b", 2, honest_plans(2)).encode()
    message = msgpack.unpackb(payload, raw=False)
    array = message["body"]["plans"][name]
    array["data"] = data.draw(st.binary(min_size=len(array["data"]), max_size=len(array["data"])))
    try:
        got = MigrantsMessage.decode(msgpack.packb(message), run=RUN, dims=DIMS)
    except ProtocolError as error:
        assert error.reason in ("plan", "shape")
        return
    engine = Engine(FITNESS, StrategyMix.paper_best(), ENGINE, seed=1)
    engine.step()
    engine.immigrate(got.plans.genomes)
    engine.step()
    front = engine.front()
    evaluation = FITNESS.evaluate(front.genomes)
    assert np.array_equal(np.asarray(evaluation.total, dtype=np.int32), front.violations)
    assert np.allclose(np.asarray(evaluation.objectives)[front.violations == 0], front.objectives[front.violations == 0])


def coordinator() -> Coordinator:
    """A coordinator whose message handler is driven directly (no session is opened)."""
    options = CoordinatorOptions(run_id=RUN, zenoh=ZenohSettings(), rule=StopRule(expected_islands=1))
    return Coordinator(MISSION, options, FITNESS)


def test_a_front_with_lied_figures_or_bad_plans_never_enters_the_global_front(caplog: pytest.LogCaptureFixture) -> None:
    """The coordinator re-evaluates the plans that would enter the global front: better-than-true
    objectives or hidden violations are `mismatch`; out-of-range ids are `plan`; another
    island's key is `key`; every drop is counted and logged, and the global front holds only the
    honest plans."""
    c = coordinator()
    honest = honest_plans(3)
    progress = IslandProgress(generation=1, evaluations=10, front_size=len(honest))

    def front(plans: PlanBatch, seq: int, sender: str = "a") -> bytes:
        return FrontMessage(RUN, sender, seq, IslandStatus.RUNNING, StrategyMix.paper_best(), progress, plans, True).encode()

    better = PlanBatch(honest.genomes.copy(), honest.objectives * 0.5 - 1.0, np.zeros(len(honest), np.int32))
    hidden = PlanBatch(honest.genomes.copy(), honest.objectives.copy(), honest.violations.copy())
    hidden.violations[0] += 1
    bad_ids = PlanBatch(honest.genomes.copy(), honest.objectives.copy(), honest.violations.copy())
    bad_ids.genomes.gcs[0, 0] = DIMS.n_gcs + 5
    with caplog.at_level(logging.WARNING, logger="common.bus.wire"):
        c._on_front(c.keys.front("a"), front(better, 1), 0.0)
        c._on_front(c.keys.front("a"), front(hidden, 2), 0.0)
        c._on_front(c.keys.front("a"), front(bad_ids, 3), 0.0)
        c._on_front(c.keys.front("b"), front(honest, 4), 0.0)
        c._on_front(c.keys.front("a"), b"\x00" * 100, 0.0)
    assert c.drops.as_dict() == {"garbage": 1, "key": 1, "mismatch": 2, "plan": 1}
    assert c.state.front is None
    assert sum("event=message_dropped" in r.getMessage() for r in caplog.records) == 5
    c._on_front(c.keys.front("a"), front(honest, 5), 0.0)
    assert c.state.front is not None and len(c.state.front) > 0
    keys = {bytes(k) for k in plan_keys(c.state.front.genomes)}
    assert keys <= {bytes(k) for k in plan_keys(honest.genomes)}


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=4096))
def test_random_bytes_on_the_front_topic_are_dropped(payload: bytes) -> None:
    """Random bytes on `front/<island>` never raise out of the coordinator's handler."""
    c = _SHARED
    before = c.drops.total
    c._on_front(c.keys.front("a"), payload, 0.0)
    assert c.drops.total == before + 1


_SHARED = coordinator()


def test_a_backlog_is_drained_only_until_the_deadline() -> None:
    """Five garbage fronts queued: a pump whose deadline has passed handles one and leaves the
    rest for the next turn of the loop (which first checks the stopping rule); a pump with time
    to spare drains them all and returns as soon as the queue is empty."""
    import time

    c = coordinator()
    for _ in range(5):
        c._events.put(("front", (c.keys.front("g0"), b"not msgpack")))
    c._pump(time.monotonic() - 1.0)
    assert c.drops.total == 1 and c._events.qsize() == 4
    c._pump(time.monotonic() + 60.0)
    assert c.drops.total == 5 and c._events.qsize() == 0
