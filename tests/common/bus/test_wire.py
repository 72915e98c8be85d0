"""The wire format: round trips, every drop reason, and fuzzing that only ever raises ProtocolError."""
from __future__ import annotations

import msgpack
import numpy as np
import pytest
from samples import DIMS, assert_same_plans, random_plans
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from common.mission.encoding import PlanBatch
from common.errors import ProtocolError
from common.search.strategies import StrategyMix, all_mixes
from common.bus.wire import (
    FORMAT_VERSION,
    MAX_PLANS,
    Assignment,
    Dims,
    DropCounter,
    DropReason,
    EpochMessage,
    FrontMessage,
    IslandProgress,
    IslandStatus,
    Kind,
    MigrantsMessage,
    MissionMessage,
    RunSettings,
    SeedingFigures,
    StopMessage,
    SyncBreak,
    TopologyKind,
    TopologyMessage,
    peek_kind,
)

RUN = "rtest"


def valid_messages() -> list[bytes]:
    plans = random_plans(4)
    progress = IslandProgress(generation=7, evaluations=2100, front_size=4, dropped={"garbage": 2})
    return [
        MissionMessage(RUN, "coordinator", {"format": "wrnsga-mission/1", "name": "m"}, DIMS, RunSettings(),
                       Assignment("i1", 0, StrategyMix.paper_best(), 42)).encode(),
        TopologyMessage(RUN, "coordinator", 3, TopologyKind.RING, ("i1", "i2")).encode(),
        MigrantsMessage(RUN, "i1", "i2", 10, plans).encode(),
        FrontMessage(RUN, "i1", 5, IslandStatus.RUNNING, StrategyMix.constant(), progress, plans).encode(),
        FrontMessage(RUN, "i1", 6, IslandStatus.RUNNING, StrategyMix.constant(), progress, None).encode(),
        StopMessage(RUN, "coordinator", "stalled").encode(),
        FrontMessage(RUN, "i1", 7, IslandStatus.RUNNING, StrategyMix.constant(), progress, plans, True, 3,
                     SyncBreak(2, "no migrants from i2")).encode(),
        EpochMessage(RUN, "coordinator", 4, 3, "stalled", False).encode(),
    ]


def decode_any(payload: bytes, dims: Dims | None = DIMS) -> object:
    """Every decoder in turn, as a receiver on each key would call it."""
    results: list[object] = []
    for decode in (
        lambda p: MissionMessage.decode(p, run=RUN),
        lambda p: TopologyMessage.decode(p, run=RUN),
        lambda p: MigrantsMessage.decode(p, run=RUN, dims=dims),
        lambda p: FrontMessage.decode(p, run=RUN, dims=dims),
        lambda p: StopMessage.decode(p, run=RUN),
        lambda p: EpochMessage.decode(p, run=RUN),
        peek_kind,
    ):
        try:
            results.append(decode(payload))
        except ProtocolError as error:
            assert error.reason in {r.value for r in DropReason}, error.reason
    return results


# --- round trips -----------------------------------------------------------------------------


def test_mission_round_trip() -> None:
    """A mission message comes back equal, assignment included."""
    settings_ = RunSettings(migration_interval=3, migrants=2, topology=TopologyKind.FULL, max_generations=50,
                            epsilon=(100.0, 60.0, 1.0, 1.0, 5.0, 60.0, 2.0))
    for mix in all_mixes()[:3]:
        message = MissionMessage(RUN, "coordinator", {"name": "x", "tasks": [{"id": "t1"}]}, DIMS, settings_,
                                 Assignment("island-1", 2, mix, 123))
        assert MissionMessage.decode(message.encode(), run=RUN) == message
    bare = MissionMessage(RUN, "coordinator", {"name": "x"}, DIMS, settings_)
    assert MissionMessage.decode(bare.encode(), run=RUN) == bare


def test_settings_carry_the_archive_and_older_ones_read_as_the_full_archive() -> None:
    """The archive kind and resolutions travel in the settings; settings from before the epsilon
    archive (an older checkpoint or peer, maybe with a `stall_tolerance`) read as the paper's
    full archive; an unknown kind or a bad resolution list is refused."""
    chosen = RunSettings(epsilon=(100.0, 60.0, 1.0, 1.0, 5.0, 60.0, 2.0))
    assert RunSettings.from_plain(chosen.to_wire()) == chosen
    plain = RunSettings().to_wire()
    del plain["archive"], plain["epsilon"]
    plain["stall_tolerance"] = 0.0
    assert RunSettings.from_plain(plain) == RunSettings(archive="full")
    with pytest.raises(ProtocolError, match="archive"):
        RunSettings.from_plain({**RunSettings().to_wire(), "archive": "boxes"})
    with pytest.raises(ProtocolError, match="epsilon"):
        RunSettings.from_plain({**RunSettings().to_wire(), "epsilon": [1.0, -2.0]})


def test_settings_carry_the_cp_seed_and_unseeded_ones_are_written_as_before() -> None:
    """cp_seed_s travels when seeding is on and reaches the engine's settings; an unseeded run's
    settings have no such key (as before the CP seed) and read back as off; a budget out of
    [0, 3600] is refused."""
    from island.worker import _engine_settings

    seeded = RunSettings(cp_seed_s=2.0)
    assert RunSettings.from_plain(seeded.to_wire()) == seeded
    assert _engine_settings(seeded).cp_seed_s == 2.0
    assert "cp_seed_s" not in RunSettings().to_wire()
    assert RunSettings.from_plain(RunSettings().to_wire()).cp_seed_s == 0.0
    with pytest.raises(ProtocolError, match="cp_seed_s"):
        RunSettings.from_plain({**RunSettings().to_wire(), "cp_seed_s": -1.0})


def test_settings_carry_sync_and_older_ones_read_as_asynchronous() -> None:
    """`sync` and its timeout travel in the settings; settings without them (a peer or a
    checkpoint from before sync mode) read as an asynchronous run with the default timeout."""
    chosen = RunSettings(sync=True, sync_timeout_s=2.5)
    assert RunSettings.from_plain(chosen.to_wire()) == chosen
    plain = chosen.to_wire()
    del plain["sync"], plain["sync_timeout_s"]
    assert RunSettings.from_plain(plain) == RunSettings()
    with pytest.raises(ProtocolError, match="sync"):
        RunSettings.from_plain({**chosen.to_wire(), "sync": "yes"})
    with pytest.raises(ProtocolError, match="sync_timeout_s"):
        RunSettings.from_plain({**chosen.to_wire(), "sync_timeout_s": 0.0})


def test_sync_reports_carry_their_epoch_and_fault_and_asynchronous_ones_do_not() -> None:
    """A sync report's epoch and fault come back; an asynchronous report has neither key on the
    wire (it is what it was before sync mode), and progress without `sync_wait_s` reads as 0."""
    progress = IslandProgress(generation=10, sync_wait_s=0.25)
    sync = FrontMessage(RUN, "i1", 3, IslandStatus.STOPPED, StrategyMix.paper_best(), progress, None, True, 2,
                        SyncBreak(1, "no word from the coordinator on epoch 1 within 30 s"))
    assert FrontMessage.decode(sync.encode(), run=RUN, dims=DIMS) == sync
    plain = FrontMessage(RUN, "i1", 3, IslandStatus.RUNNING, StrategyMix.paper_best(), progress)
    body = msgpack.unpackb(plain.encode(), raw=False)["body"]
    assert "epoch" not in body and "broken" not in body
    del body["progress"]["sync_wait_s"]
    older = msgpack.packb({"v": FORMAT_VERSION, "run": RUN, "from": "i1", "kind": "front", "body": body})
    assert FrontMessage.decode(older, run=RUN, dims=DIMS).progress.sync_wait_s == 0.0
    assert reason_of(lambda: FrontMessage.decode(with_body(sync.encode(), ["epoch"], -1), run=RUN, dims=DIMS)) == "field"
    assert reason_of(lambda: FrontMessage.decode(with_body(sync.encode(), ["broken", "epoch"], "x"), run=RUN, dims=DIMS)) == "field"


def test_reports_carry_restarts_and_seeding_only_when_the_island_has_them() -> None:
    """An island's restarts and CP-SAT seeding figures come back; a report without them has
    neither key on the wire (what it was before them) and reads back as not reported (None)."""
    seeding = SeedingFigures(5, 4, 1, ("OPTIMAL", "FEASIBLE", "UNKNOWN"), 0.5, 0.25)
    progress = IslandProgress(generation=10, restarts=2, seeding=seeding)
    full = FrontMessage(RUN, "i1", 3, IslandStatus.RUNNING, StrategyMix.paper_best(), progress)
    decoded = FrontMessage.decode(full.encode(), run=RUN, dims=DIMS)
    assert decoded.progress.restarts == 2 and decoded.progress.seeding == seeding
    plain = FrontMessage(RUN, "i1", 3, IslandStatus.RUNNING, StrategyMix.paper_best(), IslandProgress(generation=10))
    body = msgpack.unpackb(plain.encode(), raw=False)["body"]
    assert "restarts" not in body["progress"] and "seeding" not in body["progress"]
    back = FrontMessage.decode(plain.encode(), run=RUN, dims=DIMS).progress
    assert back.restarts is None and back.seeding is None
    assert reason_of(lambda: FrontMessage.decode(with_body(full.encode(), ["progress", "restarts"], -1), run=RUN, dims=DIMS)) == "field"
    bad = with_body(full.encode(), ["progress", "seeding", "cp_statuses"], ["no spaces allowed"])
    assert reason_of(lambda: FrontMessage.decode(bad, run=RUN, dims=DIMS)) == "field"


def test_epoch_word_round_trips_and_checks_its_fields() -> None:
    going = EpochMessage(RUN, "coordinator", 5)
    assert EpochMessage.decode(going.encode(), run=RUN) == going and going.reproducible and going.stop_epoch is None
    stopping = EpochMessage(RUN, "coordinator", 7, 7, "global archive without epsilon-progress for 10 epochs", False)
    assert EpochMessage.decode(stopping.encode(), run=RUN) == stopping
    assert peek_kind(stopping.encode()) is Kind.EPOCH
    assert reason_of(lambda: EpochMessage.decode(with_body(going.encode(), ["closed"], -2), run=RUN)) == "field"
    assert reason_of(lambda: EpochMessage.decode(with_body(going.encode(), ["reproducible"], 1), run=RUN)) == "field"
    assert reason_of(lambda: StopMessage.decode(going.encode(), run=RUN)) == "kind"


def test_topology_and_stop_round_trip() -> None:
    topo = TopologyMessage(RUN, "coordinator", 9, TopologyKind.RANDOM, ("a", "b", "c"))
    assert TopologyMessage.decode(topo.encode(), run=RUN) == topo
    stop = StopMessage(RUN, "coordinator", "front unchanged for 10 rounds")
    assert StopMessage.decode(stop.encode(), run=RUN) == stop


def test_migrants_round_trip_keeps_dtypes_and_values() -> None:
    """Plans come back with the canonical dtypes and identical values."""
    plans = random_plans(6)
    got = MigrantsMessage.decode(MigrantsMessage(RUN, "a", "b", 4, plans).encode(), run=RUN, dims=DIMS)
    assert (got.sender, got.to, got.generation) == ("a", "b", 4)
    assert_same_plans(plans, got.plans)
    got.plans.genomes.order[0, 0] = 0  # decoded arrays are owned and writable


def test_front_round_trip_with_and_without_plans() -> None:
    plans = random_plans(3)
    progress = IslandProgress(12, 3600, 3, 40, 2, 1, False, 6, 9, 20, 12345, 1.5, 0.01, 1.4, 0.009, {"run": 1})
    message = FrontMessage(RUN, "i9", 11, IslandStatus.FINISHED, StrategyMix.paper_best(), progress, plans)
    got = FrontMessage.decode(message.encode(), run=RUN, dims=DIMS)
    assert got.progress == progress and got.status is IslandStatus.FINISHED and got.seq == 11
    assert got.front is not None
    assert_same_plans(plans, got.front)
    beat = FrontMessage(RUN, "i9", 12, IslandStatus.RUNNING, StrategyMix.paper_best(), progress)
    assert FrontMessage.decode(beat.encode(), run=RUN, dims=DIMS) == beat


def test_empty_plan_batch_round_trips() -> None:
    plans = random_plans(0)
    got = MigrantsMessage.decode(MigrantsMessage(RUN, "a", "b", 0, plans).encode(), run=RUN, dims=DIMS)
    assert len(got.plans) == 0 and got.plans.objectives.shape == (0, 7)


# --- every reason ----------------------------------------------------------------------------


def reason_of(call: object) -> str:
    with pytest.raises(ProtocolError) as info:
        call()  # type: ignore[operator]
    return info.value.reason


def reenvelope(payload: bytes, **changes: object) -> bytes:
    data = msgpack.unpackb(payload, raw=False)
    data.update(changes)
    return msgpack.packb(data)


def with_body(payload: bytes, path: list[str], value: object) -> bytes:
    data = msgpack.unpackb(payload, raw=False)
    node = data["body"]
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return msgpack.packb(data)


def test_garbage_and_oversize() -> None:
    assert reason_of(lambda: StopMessage.decode(b"\xc1\xff", run=RUN)) == "garbage"
    assert reason_of(lambda: StopMessage.decode(msgpack.packb([1, 2]), run=RUN)) == "garbage"
    assert reason_of(lambda: StopMessage.decode(b"", run=RUN)) == "garbage"
    stop = StopMessage(RUN, "c", "x").encode()
    assert reason_of(lambda: StopMessage.decode(stop, run=RUN, max_bytes=len(stop) - 1)) == "oversize"
    assert reason_of(lambda: StopMessage.decode(stop[:-2], run=RUN)) == "garbage"


def test_version_run_kind() -> None:
    stop = StopMessage(RUN, "c", "x").encode()
    assert reason_of(lambda: StopMessage.decode(reenvelope(stop, v=FORMAT_VERSION + 1), run=RUN)) == "version"
    assert reason_of(lambda: StopMessage.decode(reenvelope(stop, v=True), run=RUN)) == "version"
    assert reason_of(lambda: StopMessage.decode(stop, run="other")) == "run"
    assert reason_of(lambda: TopologyMessage.decode(stop, run=RUN)) == "kind"
    assert peek_kind(stop) is Kind.STOP
    assert reason_of(lambda: peek_kind(reenvelope(stop, kind="nope"))) == "kind"


def test_field_errors() -> None:
    stop = StopMessage(RUN, "c", "x").encode()
    assert reason_of(lambda: StopMessage.decode(reenvelope(stop, **{"from": "a/b"}), run=RUN)) == "field"
    assert reason_of(lambda: StopMessage.decode(with_body(stop, ["reason"], 5), run=RUN)) == "field"
    topo = TopologyMessage(RUN, "c", 1, TopologyKind.RING, ("a",)).encode()
    assert reason_of(lambda: TopologyMessage.decode(with_body(topo, ["islands"], ["a", "*"]), run=RUN)) == "field"
    assert reason_of(lambda: TopologyMessage.decode(with_body(topo, ["epoch"], -1), run=RUN)) == "field"
    assert reason_of(lambda: TopologyMessage.decode(with_body(topo, ["topology"], "star"), run=RUN)) == "field"
    mission = valid_messages()[0]
    assert reason_of(lambda: MissionMessage.decode(with_body(mission, ["assignment", "mix"], "a,b"), run=RUN)) == "field"
    assert reason_of(lambda: MissionMessage.decode(with_body(mission, ["settings", "mutation_rate"], float("nan")), run=RUN)) == "field"
    assert reason_of(lambda: MissionMessage.decode(with_body(mission, ["mission"], [1]), run=RUN)) == "mission"


def test_shape_errors_against_the_mission() -> None:
    """Plans of another mission's sizes, or arrays whose bytes do not fit their shape, are `shape`."""
    other = Dims(n_tasks=6, n_uavs=3, n_gcs=2, n_sensor_types=2)
    payload = MigrantsMessage(RUN, "a", "b", 1, random_plans(2, other)).encode()
    assert reason_of(lambda: MigrantsMessage.decode(payload, run=RUN, dims=DIMS)) == "shape"
    MigrantsMessage.decode(payload, run=RUN, dims=other)
    good = MigrantsMessage(RUN, "a", "b", 1, random_plans(2)).encode()
    assert reason_of(lambda: MigrantsMessage.decode(with_body(good, ["plans", "order", "data"], b"\0" * 3), run=RUN, dims=DIMS)) == "shape"
    assert reason_of(lambda: MigrantsMessage.decode(with_body(good, ["plans", "order", "dtype"], "<i8"), run=RUN, dims=DIMS)) == "shape"
    assert reason_of(lambda: MigrantsMessage.decode(with_body(good, ["plans", "objectives", "shape"], [2, 6]), run=RUN, dims=DIMS)) == "shape"
    assert reason_of(lambda: MigrantsMessage.decode(with_body(good, ["plans", "gcs", "shape"], [2, -3]), run=RUN, dims=DIMS)) == "shape"


def test_plan_errors() -> None:
    """Arrays of the right shape that are not plans (a repeated task in the order, a GCS index out
    of range, a task without a UAV, a non-boolean assign byte) are `plan`."""
    for field, fix in (
        ("order", lambda g: g.order.__setitem__((0, 0), g.order[0, 1])),
        ("gcs", lambda g: g.gcs.__setitem__((1, 0), DIMS.n_gcs)),
        ("assign", lambda g: g.assign.__setitem__((0, 2), False)),
    ):
        plans = random_plans(2)
        fix(plans.genomes)
        payload = MigrantsMessage(RUN, "a", "b", 1, plans).encode()
        assert reason_of(lambda: MigrantsMessage.decode(payload, run=RUN, dims=DIMS)) == "plan", field
    good = MigrantsMessage(RUN, "a", "b", 1, random_plans(1)).encode()
    data = msgpack.unpackb(good, raw=False)
    data["body"]["plans"]["assign"]["data"] = b"\x02" * len(data["body"]["plans"]["assign"]["data"])
    assert reason_of(lambda: MigrantsMessage.decode(msgpack.packb(data), run=RUN, dims=DIMS)) == "plan"


def test_too_many_plans_is_oversize() -> None:
    plans = random_plans(1)
    many = PlanBatch.concat([plans] * (MAX_PLANS + 1))
    payload = MigrantsMessage(RUN, "a", "b", 1, many).encode()
    assert reason_of(lambda: MigrantsMessage.decode(payload, run=RUN, dims=DIMS)) == "oversize"


def test_drop_counter_counts_by_reason() -> None:
    counter = DropCounter()
    counter.record(ProtocolError("garbage", "x"))
    counter.record(ProtocolError("garbage"))
    counter.record(DropReason.RUN, key="wrnsga/x/front/a")
    assert counter.as_dict() == {"garbage": 2, "run": 1} and counter.total == 3


# --- fuzzing ---------------------------------------------------------------------------------

VALID = valid_messages()


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=2048))
def test_random_bytes_only_raise_protocol_error(payload: bytes) -> None:
    """Random bytes never make a decoder raise anything but ProtocolError."""
    decode_any(payload)


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(range(len(VALID))), st.lists(st.tuples(st.integers(0, 1 << 20), st.integers(0, 255)), min_size=1, max_size=8),
       st.integers(0, 1 << 20))
def test_mutated_bytes_only_raise_protocol_error(which: int, flips: list[tuple[int, int]], cut: int) -> None:
    """Valid messages with bytes overwritten and tails cut off never raise anything but ProtocolError."""
    payload = bytearray(VALID[which])
    for position, value in flips:
        payload[position % len(payload)] = value
    decode_any(bytes(payload[: max(1, len(payload) - cut % 8)]))


msgpack_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(1 << 63), (1 << 64) - 1) | st.floats() | st.text(max_size=8) | st.binary(max_size=16),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children, max_size=4),
    max_leaves=12,
)


def _paths(node: object, prefix: tuple[object, ...] = ()) -> list[tuple[object, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            out += _paths(value, prefix + (index,))
    return out


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(range(len(VALID))), st.integers(0, 10_000), msgpack_values, st.booleans())
def test_structurally_mutated_messages_only_raise_protocol_error(which: int, pick: int, value: object, delete: bool) -> None:
    """Valid messages with any one field replaced by any msgpack value (or removed) never raise
    anything but ProtocolError, and whatever decodes keeps the plans' invariants."""
    data = msgpack.unpackb(VALID[which], raw=False)
    paths = [p for p in _paths(data) if p]
    path = paths[pick % len(paths)]
    node = data
    for key in path[:-1]:
        node = node[key]  # type: ignore[index]
    if delete and isinstance(node, dict):
        del node[path[-1]]
    else:
        node[path[-1]] = value  # type: ignore[index]
    for result in decode_any(msgpack.packb(data)):
        plans = getattr(result, "plans", None) or getattr(result, "front", None)
        if isinstance(plans, PlanBatch):
            assert plans.genomes.shape_problems(DIMS.n_tasks, DIMS.n_uavs, DIMS.n_gcs, DIMS.n_sensor_types) == []


def test_adaptive_settings_orders_and_mix_since_travel_and_a_fixed_run_is_as_before() -> None:
    """`mixes`/`adapt_every`, the mix orders of the topology and epoch messages and a report's
    `mix_since` come back; a fixed run's settings, topology, epoch word and reports carry none of
    these keys (their bytes are what they were before adaptive mixes), and reading them gives
    fixed, no orders, mix since 0. A malformed order is a `field` drop."""
    from common.bus.wire import MixMode, MixOrder

    adaptive = RunSettings(mixes=MixMode.ADAPTIVE, adapt_every=3)
    assert RunSettings.from_plain(adaptive.to_wire()) == adaptive
    assert "mixes" not in RunSettings().to_wire() and "adapt_every" not in RunSettings().to_wire()
    assert RunSettings.from_plain(RunSettings().to_wire()).mixes is MixMode.FIXED
    orders = (MixOrder("a", 1, 0, StrategyMix.parse("constant,harmonic,geometric")), MixOrder("b", 2, 4, StrategyMix.paper_best()))
    topo = TopologyMessage(RUN, "coordinator", 3, TopologyKind.RING, ("a", "b"), True, orders)
    assert TopologyMessage.decode(topo.encode(), run=RUN) == topo
    word = EpochMessage(RUN, "coordinator", 4, None, "", True, orders)
    assert EpochMessage.decode(word.encode(), run=RUN) == word
    for plain in (TopologyMessage(RUN, "coordinator", 3, TopologyKind.RING, ("a", "b")), EpochMessage(RUN, "coordinator", 4)):
        assert "orders" not in msgpack.unpackb(plain.encode(), raw=False)["body"]
        assert type(plain).decode(plain.encode(), run=RUN).orders == ()
    report = FrontMessage(RUN, "a", 2, IslandStatus.RUNNING, StrategyMix.paper_best(), IslandProgress(generation=9), mix_since=6)
    assert FrontMessage.decode(report.encode(), run=RUN, dims=DIMS).mix_since == 6
    started = FrontMessage(RUN, "a", 2, IslandStatus.RUNNING, StrategyMix.paper_best(), IslandProgress(generation=9))
    assert "mix_since" not in msgpack.unpackb(started.encode(), raw=False)["body"]
    assert reason_of(lambda: TopologyMessage.decode(with_body(topo.encode(), ["orders"], [["a", 1, 0, "x,y,z"]]), run=RUN)) == "field"
    assert reason_of(lambda: EpochMessage.decode(with_body(word.encode(), ["orders"], [["a", -1, 0, "constant,constant,constant"]]), run=RUN)) == "field"
    assert reason_of(lambda: RunSettings.from_plain({**adaptive.to_wire(), "mixes": "sometimes"})) == "field"


def test_plans_carry_their_cv_and_older_ones_read_as_the_count() -> None:
    """cv travels with the plans; plans from before graded violations (no `cv`) read with
    their count as cv; a negative or non-finite cv is `plan`."""
    plans = random_plans(5, seed=3)
    assert (plans.cv[plans.violations > 0] != plans.violations[plans.violations > 0]).any()
    got = MigrantsMessage.decode(MigrantsMessage(RUN, "a", "b", 1, plans).encode(), run=RUN, dims=DIMS)
    assert_same_plans(plans, got.plans)
    data = msgpack.unpackb(MigrantsMessage(RUN, "a", "b", 1, plans).encode(), raw=False)
    del data["body"]["plans"]["cv"]
    old = MigrantsMessage.decode(msgpack.packb(data), run=RUN, dims=DIMS).plans
    assert old.cv.dtype == np.float64 and np.array_equal(old.cv, plans.violations.astype(np.float64))
    invalid = int(np.flatnonzero(plans.violations > 0)[0])
    for bad in (-1.0, float("nan"), float("inf")):
        cv = plans.cv.copy()
        cv[invalid] = bad
        payload = MigrantsMessage(RUN, "a", "b", 1, PlanBatch(plans.genomes, plans.objectives, plans.violations,
                                                              cv)).encode()
        assert reason_of(lambda p=payload: MigrantsMessage.decode(p, run=RUN, dims=DIMS)) == "plan", bad


def test_settings_carry_the_ranking_and_restarts_and_a_default_run_is_as_before() -> None:
    """constraints and restart_after travel in the settings when not the defaults; a default
    run's settings are written without them (as before), and settings without them read as
    count and no restarts; an unknown rule or a negative restart_after is refused."""
    chosen = RunSettings(constraints="cv", restart_after=10)
    assert RunSettings.from_plain(chosen.to_wire()) == chosen
    assert {"constraints", "restart_after"}.isdisjoint(RunSettings().to_wire())
    plain = chosen.to_wire()
    del plain["constraints"], plain["restart_after"]
    assert RunSettings.from_plain(plain) == RunSettings()
    with pytest.raises(ProtocolError, match="constraints"):
        RunSettings.from_plain({**chosen.to_wire(), "constraints": "fewest"})
    with pytest.raises(ProtocolError, match="restart_after"):
        RunSettings.from_plain({**chosen.to_wire(), "restart_after": -1})


def test_settings_carry_the_archive_cap_and_older_ones_never_widen() -> None:
    """`archive_max_plans` travels in the settings; settings from before the cap read as 0 (no
    widening, as those runs had); a negative cap is refused."""
    chosen = RunSettings(archive_max_plans=25)
    assert RunSettings.from_plain(chosen.to_wire()) == chosen
    plain = RunSettings().to_wire()
    del plain["archive_max_plans"]
    assert RunSettings.from_plain(plain).archive_max_plans == 0
    with pytest.raises(ProtocolError, match="archive_max_plans"):
        RunSettings.from_plain({**RunSettings().to_wire(), "archive_max_plans": -1})
