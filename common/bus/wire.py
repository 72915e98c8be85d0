"""The wire format of the island model (docs/PROTOCOL.md): msgpack messages with a version.

Every message is a msgpack map `{"v": FORMAT_VERSION, "run": <run id>, "from": <sender id>,
"kind": <Kind>, "body": {...}}`. Plans travel as their compact arrays (`common.mission.encoding`), each
array as `{"dtype": <numpy dtype str>, "shape": [...], "data": <bytes>}` (docs/ZENOH.md: arrays as
bytes decode about 25x faster than float lists).

Each message is a frozen dataclass with `encode() -> bytes` and `decode(payload, run=..., ...)`.
`decode` trusts nothing: size, msgpack structure, version, run, kind, every field's type and
range, every array's dtype, shape and byte count, and (given the mission's `Dims`) the shapes
and contents of plans. Anything wrong raises `ProtocolError` with one of `DropReason`; nothing
else escapes a decoder. Receivers count what they drop in a `DropCounter`.
"""
from __future__ import annotations

import logging
import math
import threading
from collections import Counter
from dataclasses import dataclass, field
from enum import Enum
from typing import ClassVar, Self, TypeAlias

import msgpack
import numpy as np

from common.mission.encoding import Genomes, PlanBatch
from common.errors import ProtocolError
from common.bus.keys import is_valid_id
from common.mission.model import Mission
from common.search.bounds import BOUNDS, field_problems
from common.search.plan_archive import DEFAULT_ARCHIVE_MAX_PLANS, ArchiveKind
from common.search.strategies import StrategyMix
from common.search.survival import ConstraintRule

__all__ = [
    "DEFAULT_CP_SEED_S",
    "FORMAT_VERSION",
    "ENCODING",
    "MAX_MESSAGE_BYTES",
    "MAX_PLANS",
    "N_OBJECTIVES",
    "Kind",
    "SeedingFigures",
    "DropReason",
    "TopologyKind",
    "MixMode",
    "MixOrder",
    "DEFAULT_ADAPT_EVERY",
    "IslandStatus",
    "Dims",
    "DropCounter",
    "RunSettings",
    "Assignment",
    "IslandProgress",
    "MissionMessage",
    "TopologyMessage",
    "MigrantsMessage",
    "FrontMessage",
    "StopMessage",
    "SyncBreak",
    "EpochMessage",
    "DEFAULT_SYNC_TIMEOUT_S",
    "Message",
    "peek_kind",
    "pack_plans",
    "unpack_plans",
    "unpack_progress",
]

log = logging.getLogger(__name__)

FORMAT_VERSION = 1
#: The Zenoh encoding announced on every put (there is no msgpack constant in zenoh-python).
ENCODING = "application/msgpack"
#: Messages larger than this are dropped unread (`oversize`); a 300-plan batch of a 40-task,
#: 12-UAV mission is about 0.5 MB.
MAX_MESSAGE_BYTES = 64 * 1024 * 1024
#: Most plans one message may carry (`oversize`).
MAX_PLANS = 10_000
#: Objectives per plan (docs/MODEL.md, "The seven objectives").
N_OBJECTIVES = 7
_MAX_DIM = 1 << 20

#: How long a sync run waits at one epoch (for migrants, reports or the coordinator's word)
#: before it goes on without them and stops being reproducible.
DEFAULT_SYNC_TIMEOUT_S = 30.0
#: Adaptive runs: rounds (sync: epochs) between two mix switches.
DEFAULT_ADAPT_EVERY = 10
#: Deterministic CP-SAT seconds of the feasibility check and the seed plans that `wrnsga solve`,
#: `wrnsga coordinator` and `wrnsga.solve` spend by default (RunSettings itself defaults to off,
#: as EngineSettings: the paper's engine).
DEFAULT_CP_SEED_S = 2.0

JsonValue: TypeAlias = "None | bool | int | float | str | list[JsonValue] | dict[str, JsonValue]"


class Kind(str, Enum):
    MISSION = "mission"
    TOPOLOGY = "topology"
    MIGRANTS = "migrants"
    FRONT = "front"
    STOP = "stop"
    EPOCH = "epoch"


class DropReason(str, Enum):
    """Why a received message was dropped (the keys of `dropped_messages`)."""

    GARBAGE = "garbage"  # not msgpack, or not a map with the envelope's keys
    OVERSIZE = "oversize"  # more bytes or plans than allowed
    VERSION = "version"  # another format version
    RUN = "run"  # another run's message on our keys
    KIND = "kind"  # a kind that does not belong on this key
    FIELD = "field"  # a missing field, or one of the wrong type or range
    SHAPE = "shape"  # an array of the wrong dtype, shape or byte count for the mission
    PLAN = "plan"  # arrays of the right shape that are not plans (bad permutation, ids...)
    KEY = "key"  # sender or addressee disagrees with the key it came on
    MISSION = "mission"  # a mission body that is not a valid mission
    MISMATCH = "mismatch"  # objectives that the receiver's own evaluation contradicts
    OVERFLOW = "overflow"  # the receiver's inbox was full


class TopologyKind(str, Enum):
    """Whom an island sends migrants to (issue 4): its successor on a ring, every other island,
    or one island drawn at random each migration."""

    RING = "ring"
    FULL = "full"
    RANDOM = "random"


class MixMode(str, Enum):
    """How islands get their strategy mixes: `fixed` (a slot's mix for the whole run) or
    `adaptive` (the coordinator switches the least-credited island's mix every few rounds;
    docs/MODEL.md, "Adaptive mixes")."""

    FIXED = "fixed"
    ADAPTIVE = "adaptive"


class IslandStatus(str, Enum):
    RUNNING = "running"
    FINISHED = "finished"  # reached its own generation limit
    STOPPED = "stopped"  # stopped on the coordinator's word, a signal, or its absence


def _fail(reason: DropReason, detail: str) -> ProtocolError:
    return ProtocolError(reason.value, detail)


# ---------------------------------------------------------------------------------------------
# Reading untrusted msgpack values


class _Fields:
    """Typed access to one untrusted msgpack map; every failure is a ProtocolError(`field`)."""

    __slots__ = ("_data", "_where")

    def __init__(self, data: object, where: str) -> None:
        if not isinstance(data, dict):
            raise _fail(DropReason.FIELD, f"{where}: expected a map, got {type(data).__name__}")
        self._data = data
        self._where = where

    def _get(self, key: str) -> object:
        if key not in self._data:
            raise _fail(DropReason.FIELD, f"{self._where}.{key}: missing")
        return self._data[key]

    def _bad(self, key: str, expected: str, value: object) -> ProtocolError:
        return _fail(DropReason.FIELD, f"{self._where}.{key}: expected {expected}, got {_describe(value)}")

    def has(self, key: str) -> bool:
        return key in self._data and self._data[key] is not None

    def raw(self, key: str) -> object:
        return self._get(key)

    def sub(self, key: str) -> "_Fields":
        return _Fields(self._get(key), f"{self._where}.{key}")

    def text(self, key: str, max_len: int = 256) -> str:
        value = self._get(key)
        if not isinstance(value, str) or len(value) > max_len:
            raise self._bad(key, f"a string of at most {max_len} characters", value)
        return value

    def ident(self, key: str) -> str:
        value = self._get(key)
        if not is_valid_id(value):  # type: ignore[arg-type]
            raise self._bad(key, "an id of [A-Za-z0-9_.-]", value)
        return str(value)

    def integer(self, key: str, low: int = 0, high: int = 1 << 62) -> int:
        value = self._get(key)
        if type(value) is not int or not low <= value <= high:
            raise self._bad(key, f"an integer in [{low}, {high}]", value)
        return value

    def optional_integer(self, key: str, low: int = 0, high: int = 1 << 62) -> int | None:
        return None if self._get(key) is None else self.integer(key, low, high)

    def number(self, key: str, low: float = 0.0, high: float = math.inf) -> float:
        value = self._get(key)
        if (not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value)
                or not low <= value <= high):
            raise self._bad(key, f"a finite number in [{low}, {high}]", value)
        return float(value)

    def count_setting(self, key: str) -> int:
        """An integer run setting within its bound (common/search/bounds.py: the one the
        command line, the API and the settings objects check too)."""
        bound = BOUNDS[key]
        assert bound.integer, key
        return self.integer(key, int(bound.low), int(bound.high))

    def real_setting(self, key: str) -> float:
        """A real run setting within its bound (as `count_setting`)."""
        bound = BOUNDS[key]
        value = self._get(key)
        if not isinstance(value, int | float) or isinstance(value, bool) or not bound.holds(value):
            raise self._bad(key, bound.describe(), value)
        return float(value)

    def resolutions(self, key: str, count: int) -> tuple[float, ...] | None:
        """None, or a list of `count` resolutions, each within the epsilon bound (positive)."""
        value = self._get(key)
        if value is None:
            return None
        bound = BOUNDS["epsilon"]
        if (not isinstance(value, list) or len(value) != count
                or not all(type(v) in (int, float) and bound.holds(v) for v in value)):
            raise self._bad(key, f"null or a list of {count} positive numbers", value)
        return tuple(float(v) for v in value)

    def flag(self, key: str) -> bool:
        value = self._get(key)
        if type(value) is not bool:
            raise self._bad(key, "true or false", value)
        return value

    def enum(self, key: str, enum: type[Enum]) -> Enum:
        value = self._get(key)
        try:
            return enum(value)
        except (ValueError, TypeError):
            raise self._bad(key, "one of " + ", ".join(str(m.value) for m in enum), value) from None

    def ids(self, key: str, max_items: int = 4096) -> tuple[str, ...]:
        value = self._get(key)
        if not isinstance(value, list) or len(value) > max_items or not all(is_valid_id(v) for v in value):
            raise self._bad(key, f"a list of at most {max_items} ids", value)
        return tuple(value)

    def orders(self, key: str, max_items: int = 4096) -> tuple["MixOrder", ...]:
        """A list of [island, seq, epoch, "nus,dus,dgs"] (`MixOrder.to_wire`)."""
        value = self._get(key)
        if not isinstance(value, list) or len(value) > max_items:
            raise self._bad(key, f"a list of at most {max_items} mix orders", value)
        out: list[MixOrder] = []
        for item in value:
            if (not isinstance(item, list) or len(item) != 4 or not is_valid_id(item[0])
                    or any(type(n) is not int or not 0 <= n <= 1 << 62 for n in item[1:3]) or not isinstance(item[3], str)):
                raise self._bad(key, "[island, seq, epoch, mix] items", item)
            try:
                mix = StrategyMix.parse(item[3])
            except ValueError:
                raise self._bad(key, "nus,dus,dgs strategy names", item[3]) from None
            out.append(MixOrder(str(item[0]), item[1], item[2], mix))
        return tuple(out)

    def counts(self, key: str) -> dict[str, int]:
        value = self._get(key)
        if not isinstance(value, dict) or len(value) > 64:
            raise self._bad(key, "a map of at most 64 counts", value)
        out: dict[str, int] = {}
        for name, count in value.items():
            if not isinstance(name, str) or len(name) > 32 or type(count) is not int or count < 0:
                raise self._bad(key, "names mapped to non-negative integers", value)
            out[name] = count
        return out


def _describe(value: object) -> str:
    text = repr(value)
    return f"{type(value).__name__} {text[:40]}{'...' if len(text) > 40 else ''}"


# ---------------------------------------------------------------------------------------------
# Arrays and plans


def _pack_array(array: np.ndarray, dtype: np.dtype) -> dict[str, object]:
    data = np.ascontiguousarray(array, dtype=dtype.newbyteorder("<") if dtype.byteorder not in "|" else dtype)
    return {"dtype": data.dtype.str, "shape": list(data.shape), "data": data.tobytes()}


def _unpack_array(value: object, where: str, dtype: np.dtype, shape: tuple[int | None, ...]) -> np.ndarray:
    """An owned, writable array from `{"dtype", "shape", "data"}`; `shape` entries of None are
    free, the others must match."""
    fields = _Fields(value, where)
    wire_dtype = np.dtype(dtype).newbyteorder("<") if np.dtype(dtype).byteorder not in "|" else np.dtype(dtype)
    text = fields.raw("dtype")
    if text != wire_dtype.str:
        raise _fail(DropReason.SHAPE, f"{where}: expected dtype {wire_dtype.str}, got {_describe(text)}")
    got_shape = fields.raw("shape")
    if (
        not isinstance(got_shape, list)
        or len(got_shape) != len(shape)
        or not all(type(d) is int and 0 <= d <= _MAX_DIM for d in got_shape)
    ):
        raise _fail(DropReason.SHAPE, f"{where}: expected a shape of {len(shape)} sizes, got {_describe(got_shape)}")
    for expected, got in zip(shape, got_shape):
        if expected is not None and expected != got:
            raise _fail(DropReason.SHAPE, f"{where}: expected shape {_shape_text(shape)}, got {tuple(got_shape)}")
    data = fields.raw("data")
    if not isinstance(data, bytes):
        raise _fail(DropReason.SHAPE, f"{where}.data: expected bytes, got {_describe(data)}")
    n_bytes = math.prod(got_shape) * wire_dtype.itemsize
    if len(data) != n_bytes:
        raise _fail(DropReason.SHAPE, f"{where}: shape {tuple(got_shape)} needs {n_bytes} bytes, got {len(data)}")
    if wire_dtype == np.bool_:
        raw = np.frombuffer(data, np.uint8)
        if (raw > 1).any():
            raise _fail(DropReason.PLAN, f"{where}: booleans must be 0 or 1")
    return np.frombuffer(data, wire_dtype).reshape(got_shape).astype(np.dtype(dtype).newbyteorder("="), copy=True)


def _shape_text(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("N" if d is None else str(d) for d in shape) + ")"


_GENOME_FIELDS: tuple[tuple[str, np.dtype, int], ...] = (
    ("assign", np.dtype(np.bool_), 3),
    ("path_profile", np.dtype(np.uint8), 3),
    ("sensor", np.dtype(np.int8), 3),
    ("order", np.dtype(np.int16), 2),
    ("gcs", np.dtype(np.int16), 2),
    ("return_profile", np.dtype(np.uint8), 2),
)


@dataclass(frozen=True, slots=True)
class Dims:
    """The sizes of one mission that every plan on the wire must have."""

    n_tasks: int
    n_uavs: int
    n_gcs: int
    n_sensor_types: int
    n_objectives: int = N_OBJECTIVES

    @classmethod
    def of_mission(cls, mission: Mission) -> "Dims":
        return cls(
            n_tasks=len(mission.tasks),
            n_uavs=len(mission.uavs),
            n_gcs=len(mission.ground_stations),
            n_sensor_types=len(mission.sensor_types),
        )

    def to_wire(self) -> dict[str, int]:
        return {
            "tasks": self.n_tasks,
            "uavs": self.n_uavs,
            "gcs": self.n_gcs,
            "sensor_types": self.n_sensor_types,
            "objectives": self.n_objectives,
        }

    @classmethod
    def from_wire(cls, fields: _Fields) -> "Dims":
        return cls(
            n_tasks=fields.integer("tasks", 1, 4096),
            n_uavs=fields.integer("uavs", 1, 4096),
            n_gcs=fields.integer("gcs", 1, 4096),
            n_sensor_types=fields.integer("sensor_types", 0, 4096),
            n_objectives=fields.integer("objectives", 1, 64),
        )


def _pack_plans(plans: PlanBatch) -> dict[str, object]:
    arrays = plans.genomes.as_arrays()
    body: dict[str, object] = {name: _pack_array(arrays[name], dtype) for name, dtype, _ in _GENOME_FIELDS}
    body["objectives"] = _pack_array(plans.objectives, np.dtype(np.float64))
    body["violations"] = _pack_array(plans.violations, np.dtype(np.int32))
    body["cv"] = _pack_array(plans.cv, np.dtype(np.float64))
    return body


def _unpack_plans(value: object, where: str, dims: Dims | None) -> PlanBatch:
    """A PlanBatch whose arrays agree with each other and, given `dims`, with the mission."""
    fields = _Fields(value, where)
    violations = _unpack_array(fields.raw("violations"), f"{where}.violations", np.dtype(np.int32), (None,))
    n = int(violations.shape[0])
    if n > MAX_PLANS:
        raise _fail(DropReason.OVERSIZE, f"{where}: {n} plans, at most {MAX_PLANS} allowed")
    n_tasks = dims.n_tasks if dims else None
    n_uavs = dims.n_uavs if dims else None
    arrays: dict[str, np.ndarray] = {}
    for name, dtype, ndim in _GENOME_FIELDS:
        if name in ("gcs", "return_profile"):
            shape: tuple[int | None, ...] = (n, n_uavs)
        elif ndim == 3:
            shape = (n, n_tasks, n_uavs)
        else:
            shape = (n, n_tasks)
        arrays[name] = _unpack_array(fields.raw(name), f"{where}.{name}", dtype, shape)
    objectives = _unpack_array(
        fields.raw("objectives"), f"{where}.objectives", np.dtype(np.float64), (n, dims.n_objectives if dims else None)
    )
    genomes = Genomes.from_arrays(arrays)
    t, u = arrays["assign"].shape[1], arrays["assign"].shape[2]
    if arrays["order"].shape[1] != t or arrays["gcs"].shape[1] != u or arrays["return_profile"].shape[1] != u:
        raise _fail(DropReason.SHAPE, f"{where}: arrays disagree on the numbers of tasks and UAVs")
    if (violations < 0).any():
        raise _fail(DropReason.PLAN, f"{where}.violations: counts must be non-negative")
    # Absent from messages and checkpoints of versions before graded violations: the count.
    cv = _unpack_array(fields.raw("cv"), f"{where}.cv", np.dtype(np.float64), (n,)) if fields.has("cv") else None
    # Whether cv agrees with the plans is the receiver's re-evaluation's to judge (`mismatch`).
    if cv is not None and not (np.isfinite(cv).all() and (cv >= 0).all()):
        raise _fail(DropReason.PLAN, f"{where}.cv: must be finite and non-negative")
    if dims is not None:
        problems = genomes.shape_problems(dims.n_tasks, dims.n_uavs, dims.n_gcs, dims.n_sensor_types)
        if problems:
            raise _fail(DropReason.PLAN, f"{where}: " + "; ".join(problems[:3]))
    if cv is None:
        return PlanBatch(genomes, objectives, violations)
    return PlanBatch(genomes, objectives, violations, cv)


def pack_plans(plans: PlanBatch) -> dict[str, object]:
    """Plans as msgpack-able arrays, as messages carry them (also for checkpoints)."""
    return _pack_plans(plans)


def unpack_plans(value: object, dims: Dims | None, where: str = "plans") -> PlanBatch:
    """Undo `pack_plans`, with every check of a received message (ProtocolError if wrong)."""
    return _unpack_plans(value, where, dims)


def unpack_progress(value: object, where: str = "progress") -> "IslandProgress":
    """An `IslandProgress` from its `to_wire()` map, checked (ProtocolError if wrong)."""
    return IslandProgress.from_wire(_Fields(value, where))


# ---------------------------------------------------------------------------------------------
# The envelope


def _unpack(payload: bytes, max_bytes: int) -> dict[object, object]:
    if not isinstance(payload, (bytes, bytearray, memoryview)):
        raise _fail(DropReason.GARBAGE, f"expected bytes, got {type(payload).__name__}")
    if len(payload) > max_bytes:
        raise _fail(DropReason.OVERSIZE, f"{len(payload)} bytes, at most {max_bytes} allowed")
    try:
        data = msgpack.unpackb(bytes(payload), raw=False, strict_map_key=True)
    except (ValueError, TypeError, OverflowError, RecursionError, msgpack.UnpackException) as error:
        raise _fail(DropReason.GARBAGE, f"not msgpack: {type(error).__name__}: {str(error)[:80]}") from None
    if not isinstance(data, dict) or not {"v", "run", "from", "kind", "body"} <= data.keys():
        raise _fail(DropReason.GARBAGE, "not an envelope {v, run, from, kind, body}")
    return data


def _open(payload: bytes, run: str, kind: Kind, max_bytes: int) -> tuple[str, _Fields]:
    """Check the envelope; return the sender and the body."""
    data = _unpack(payload, max_bytes)
    if data["v"] != FORMAT_VERSION or type(data["v"]) is not int:
        raise _fail(DropReason.VERSION, f"expected format version {FORMAT_VERSION}, got {_describe(data['v'])}")
    if data["run"] != run:
        raise _fail(DropReason.RUN, f"expected run {run!r}, got {_describe(data['run'])}")
    if data["kind"] != kind.value:
        raise _fail(DropReason.KIND, f"expected a {kind.value} message, got {_describe(data['kind'])}")
    sender = data["from"]
    if not is_valid_id(sender):  # type: ignore[arg-type]
        raise _fail(DropReason.FIELD, f"from: expected an id, got {_describe(sender)}")
    return str(sender), _Fields(data["body"], kind.value)


def _seal(run: str, sender: str, kind: Kind, body: dict[str, object]) -> bytes:
    return msgpack.packb({"v": FORMAT_VERSION, "run": run, "from": sender, "kind": kind.value, "body": body})


def peek_kind(payload: bytes, max_bytes: int = MAX_MESSAGE_BYTES) -> Kind:
    """The kind an envelope claims (for receivers on keys that carry several kinds)."""
    data = _unpack(payload, max_bytes)
    try:
        return Kind(data["kind"])
    except (ValueError, TypeError):
        raise _fail(DropReason.KIND, f"unknown kind {_describe(data['kind'])}") from None


# ---------------------------------------------------------------------------------------------
# Messages


@dataclass(frozen=True, slots=True)
class RunSettings:
    """What the coordinator tells every island about the search (engine and migration)."""

    population_size: int = 30
    offspring_size: int = 300
    mutation_rate: float = 0.1
    stall_generations: int = 10
    max_generations: int = 1000
    tournament_size: int = 2
    archive: str = "epsilon"
    epsilon: tuple[float, ...] | None = None
    #: The epsilon archives (every island's and the global one) widen past this many plans.
    archive_max_plans: int = DEFAULT_ARCHIVE_MAX_PLANS
    migration_interval: int = 5
    migrants: int = 3
    topology: TopologyKind = TopologyKind.RING
    report_interval: int = 1
    coordinator_timeout_s: float = 10.0
    #: Reproducible island mode (docs/PROTOCOL.md, "Sync mode"): migration and reports at fixed
    #: epochs, migrants and fronts used in slot order, each wait bounded by `sync_timeout_s`.
    sync: bool = False
    sync_timeout_s: float = DEFAULT_SYNC_TIMEOUT_S
    #: Adaptive strategy allocation (docs/MODEL.md, "Adaptive mixes"): every `adapt_every`
    #: rounds (sync: epochs) the least-credited island switches mix.
    mixes: MixMode = MixMode.FIXED
    adapt_every: int = DEFAULT_ADAPT_EVERY
    #: How invalid plans rank (docs/MODEL.md section 5): "count" (the paper's rule) or "cv";
    #: and generations without a better invalid best before a restart (0: never).
    constraints: str = "count"
    restart_after: int = 0
    #: Deterministic CP-SAT seconds each island spends on its own seed plans for generation 0
    #: (EngineSettings.cp_seed_s; 0: off).
    cp_seed_s: float = 0.0

    def __post_init__(self) -> None:
        problems = field_problems(self)  # the bounds the decoder checks, common/search/bounds.py
        if problems:
            raise ValueError("; ".join(problems))

    def to_wire(self) -> dict[str, object]:
        # A fixed run's settings are written as before the adaptive mode (messages, summary.json),
        # and an unseeded run's as before the CP seed.
        adaptive = {"mixes": self.mixes.value, "adapt_every": self.adapt_every} if self.mixes is MixMode.ADAPTIVE else {}
        # So are a run's with the paper's ranking of invalid plans and no restarts.
        graded = {"constraints": self.constraints} if self.constraints != "count" else {}
        restarting = {"restart_after": self.restart_after} if self.restart_after else {}
        seeded = {"cp_seed_s": self.cp_seed_s} if self.cp_seed_s > 0 else {}
        return {
            "population_size": self.population_size,
            "offspring_size": self.offspring_size,
            "mutation_rate": self.mutation_rate,
            "stall_generations": self.stall_generations,
            "max_generations": self.max_generations,
            "tournament_size": self.tournament_size,
            "archive": self.archive,
            "epsilon": None if self.epsilon is None else list(self.epsilon),
            "archive_max_plans": self.archive_max_plans,
            "migration_interval": self.migration_interval,
            "migrants": self.migrants,
            "topology": self.topology.value,
            "report_interval": self.report_interval,
            "coordinator_timeout_s": self.coordinator_timeout_s,
            "sync": self.sync,
            "sync_timeout_s": self.sync_timeout_s,
            **adaptive,
            **graded,
            **restarting,
            **seeded,
        }

    @classmethod
    def from_plain(cls, data: object, where: str = "settings") -> "RunSettings":
        """From a `to_wire()` map (a checkpoint's), checked (ProtocolError if wrong)."""
        return cls.from_wire(_Fields(data, where))

    @classmethod
    def from_wire(cls, fields: _Fields) -> "RunSettings":
        return cls(
            population_size=fields.count_setting("population_size"),
            offspring_size=fields.count_setting("offspring_size"),
            mutation_rate=fields.real_setting("mutation_rate"),
            stall_generations=fields.count_setting("stall_generations"),
            max_generations=fields.count_setting("max_generations"),
            tournament_size=fields.count_setting("tournament_size"),
            # Absent from messages and checkpoints of versions before the epsilon archive: those
            # ran the paper's archive (their `stall_tolerance`, if any, is no longer read).
            archive=fields.enum("archive", ArchiveKind).value if fields.has("archive") else "full",  # type: ignore[attr-defined]
            epsilon=fields.resolutions("epsilon", N_OBJECTIVES) if fields.has("epsilon") else None,
            # Absent from messages and checkpoints of versions before the widening: never widen.
            archive_max_plans=fields.count_setting("archive_max_plans") if fields.has("archive_max_plans") else 0,
            migration_interval=fields.count_setting("migration_interval"),
            migrants=fields.count_setting("migrants"),
            topology=fields.enum("topology", TopologyKind),  # type: ignore[arg-type]
            report_interval=fields.count_setting("report_interval"),
            coordinator_timeout_s=fields.real_setting("coordinator_timeout_s"),
            # Absent from messages and checkpoints of versions before sync mode: asynchronous.
            sync=fields.flag("sync") if fields.has("sync") else False,
            sync_timeout_s=(fields.real_setting("sync_timeout_s") if fields.has("sync_timeout_s")
                            else DEFAULT_SYNC_TIMEOUT_S),
            # Absent from messages and checkpoints of versions before adaptive mixes: fixed.
            mixes=fields.enum("mixes", MixMode) if fields.has("mixes") else MixMode.FIXED,  # type: ignore[arg-type]
            adapt_every=fields.count_setting("adapt_every") if fields.has("adapt_every") else DEFAULT_ADAPT_EVERY,
            # Absent from messages and checkpoints of versions before graded violations, and
            # from those of runs that keep the paper's rule without restarts.
            constraints=fields.enum("constraints", ConstraintRule).value if fields.has("constraints") else "count",  # type: ignore[attr-defined]
            restart_after=fields.count_setting("restart_after") if fields.has("restart_after") else 0,
            # Absent from messages of unseeded runs and of versions before the CP seed: off.
            cp_seed_s=fields.real_setting("cp_seed_s") if fields.has("cp_seed_s") else 0.0,
        )


@dataclass(frozen=True, slots=True)
class MixOrder:
    """The coordinator's word that `island` runs `mix` from its next generation boundary
    (adaptive runs). seq: counts the run's orders (an island applies an order once, the newest
    first; a repeat or an older copy changes nothing); epoch: in a sync run, the merged epoch
    it was decided at (the island applies it at the end of the epoch after, the same
    generation every time), 0 for an asynchronous decision (applied on arrival)."""

    island: str
    seq: int
    epoch: int
    mix: StrategyMix

    def to_wire(self) -> list[object]:
        return [self.island, self.seq, self.epoch, str(self.mix)]


@dataclass(frozen=True, slots=True)
class Assignment:
    """One island's part of the run: its slot (0, 1, ...), strategy mix and engine seed."""

    island: str
    slot: int
    mix: StrategyMix
    seed: int

    def to_wire(self) -> dict[str, object]:
        return {"island": self.island, "slot": self.slot, "mix": str(self.mix), "seed": self.seed}

    @classmethod
    def from_wire(cls, fields: _Fields) -> "Assignment":
        text = fields.text("mix", 64)
        try:
            mix = StrategyMix.parse(text)
        except ValueError:
            raise _fail(DropReason.FIELD, f"assignment.mix: expected nus,dus,dgs strategy names, got {text!r}") from None
        return cls(fields.ident("island"), fields.integer("slot", 0, 1 << 20), mix, fields.integer("seed", 0, (1 << 63) - 1))


@dataclass(frozen=True, slots=True)
class MissionMessage:
    """The mission (as its `wrnsga-mission/1` dict), the run's settings and, in a reply to an
    island's join query, that island's assignment."""

    kind: ClassVar[Kind] = Kind.MISSION
    run: str
    sender: str
    mission: dict[str, JsonValue]
    dims: Dims
    settings: RunSettings
    assignment: Assignment | None = None

    def encode(self) -> bytes:
        body = {
            "mission": self.mission,
            "dims": self.dims.to_wire(),
            "settings": self.settings.to_wire(),
            "assignment": self.assignment.to_wire() if self.assignment else None,
        }
        return _seal(self.run, self.sender, self.kind, body)

    @classmethod
    def decode(cls, payload: bytes, *, run: str, max_bytes: int = MAX_MESSAGE_BYTES) -> Self:
        sender, body = _open(payload, run, cls.kind, max_bytes)
        mission = body.raw("mission")
        if not isinstance(mission, dict):
            raise _fail(DropReason.MISSION, f"mission: expected a map, got {_describe(mission)}")
        assignment = Assignment.from_wire(body.sub("assignment")) if body.has("assignment") else None
        return cls(run, sender, mission, Dims.from_wire(body.sub("dims")), RunSettings.from_wire(body.sub("settings")), assignment)


@dataclass(frozen=True, slots=True)
class TopologyMessage:
    """The islands of the run in slot order (the ring's order) and the topology kind; `epoch`
    grows with every membership change, so an island keeps the newest it has seen. `started`:
    the run has begun (the expected islands joined, or the grace period passed); islands wait
    for it before their first generation."""

    kind: ClassVar[Kind] = Kind.TOPOLOGY
    run: str
    sender: str
    epoch: int
    topology: TopologyKind
    islands: tuple[str, ...]
    started: bool = True
    #: Adaptive runs: the latest mix order of every island that has one (absent: none).
    orders: tuple[MixOrder, ...] = ()

    def encode(self) -> bytes:
        body: dict[str, object] = {"epoch": self.epoch, "topology": self.topology.value, "islands": list(self.islands),
                                   "started": self.started}
        if self.orders:
            body["orders"] = [o.to_wire() for o in self.orders]
        return _seal(self.run, self.sender, self.kind, body)

    @classmethod
    def decode(cls, payload: bytes, *, run: str, max_bytes: int = MAX_MESSAGE_BYTES) -> Self:
        sender, body = _open(payload, run, cls.kind, max_bytes)
        return cls(run, sender, body.integer("epoch"), body.enum("topology", TopologyKind), body.ids("islands"),  # type: ignore[arg-type]
                   body.flag("started"), body.orders("orders") if body.has("orders") else ())


@dataclass(frozen=True, slots=True)
class MigrantsMessage:
    """Elite plans from island `sender` to island `to`, taken at `generation` of the sender."""

    kind: ClassVar[Kind] = Kind.MIGRANTS
    run: str
    sender: str
    to: str
    generation: int
    plans: PlanBatch

    def encode(self) -> bytes:
        body = {"to": self.to, "generation": self.generation, "plans": _pack_plans(self.plans)}
        return _seal(self.run, self.sender, self.kind, body)

    @classmethod
    def decode(cls, payload: bytes, *, run: str, dims: Dims | None, max_bytes: int = MAX_MESSAGE_BYTES) -> Self:
        sender, body = _open(payload, run, cls.kind, max_bytes)
        return cls(run, sender, body.ident("to"), body.integer("generation"), _unpack_plans(body.raw("plans"), "plans", dims))


@dataclass(frozen=True, slots=True)
class IslandProgress:
    """An island's counters as of one report; `generation` doubles as the heartbeat. busy_s and
    messaging_s: wall time of the loop and of its messaging part (everything but `step()`);
    the `_cpu_s` twins count the loop thread's CPU time (not inflated by preemption)."""

    generation: int = 0
    evaluations: int = 0
    front_size: int = 0
    valid_plans: int = 0
    first_valid_generation: int | None = None
    stalled_generations: int = 0
    converged: bool = False
    migrants_sent: int = 0
    migrants_received: int = 0
    messages_sent: int = 0
    bytes_sent: int = 0
    busy_s: float = 0.0
    messaging_s: float = 0.0
    busy_cpu_s: float = 0.0
    messaging_cpu_s: float = 0.0
    dropped: dict[str, int] = field(default_factory=dict)
    #: Sync mode: wall time spent waiting at epochs for migrants and the coordinator's word.
    sync_wait_s: float = 0.0
    #: Population restarts so far; None: the run does not restart (or an island too old to say).
    restarts: int | None = None
    #: Generation 0's CP-SAT seeding figures (`SeedResult.as_dict()` without its plans'
    #: genomes); None: seeding off, or not reported.
    seeding: "SeedingFigures | None" = None

    def to_wire(self) -> dict[str, object]:
        optional: dict[str, object] = {}
        if self.restarts is not None:
            optional["restarts"] = self.restarts
        if self.seeding is not None:
            optional["seeding"] = self.seeding.to_wire()
        return {
            "generation": self.generation,
            "evaluations": self.evaluations,
            "front_size": self.front_size,
            "valid_plans": self.valid_plans,
            "first_valid_generation": self.first_valid_generation,
            "stalled_generations": self.stalled_generations,
            "converged": self.converged,
            "migrants_sent": self.migrants_sent,
            "migrants_received": self.migrants_received,
            "messages_sent": self.messages_sent,
            "bytes_sent": self.bytes_sent,
            "busy_s": self.busy_s,
            "messaging_s": self.messaging_s,
            "busy_cpu_s": self.busy_cpu_s,
            "messaging_cpu_s": self.messaging_cpu_s,
            "dropped": dict(self.dropped),
            "sync_wait_s": self.sync_wait_s,
            **optional,  # absent when not reported: the message of a run without them is unchanged
        }

    @classmethod
    def from_wire(cls, fields: _Fields) -> "IslandProgress":
        return cls(
            generation=fields.integer("generation"),
            evaluations=fields.integer("evaluations"),
            front_size=fields.integer("front_size"),
            valid_plans=fields.integer("valid_plans"),
            first_valid_generation=fields.optional_integer("first_valid_generation"),
            stalled_generations=fields.integer("stalled_generations"),
            converged=fields.flag("converged"),
            migrants_sent=fields.integer("migrants_sent"),
            migrants_received=fields.integer("migrants_received"),
            messages_sent=fields.integer("messages_sent"),
            bytes_sent=fields.integer("bytes_sent"),
            busy_s=fields.number("busy_s"),
            messaging_s=fields.number("messaging_s"),
            busy_cpu_s=fields.number("busy_cpu_s"),
            messaging_cpu_s=fields.number("messaging_cpu_s"),
            dropped=fields.counts("dropped"),
            sync_wait_s=fields.number("sync_wait_s") if fields.has("sync_wait_s") else 0.0,
            restarts=fields.integer("restarts") if fields.has("restarts") else None,
            seeding=SeedingFigures.from_wire(fields.sub("seeding")) if fields.has("seeding") else None,
        )


@dataclass(frozen=True, slots=True)
class SeedingFigures:
    """What an island's CP-SAT seeding of generation 0 gave (`common.feasibility.seed.SeedResult`):
    plans seeded, how many of them and of the greedy ones are valid, CP-SAT's status of each
    solve, and the time spent (wall and deterministic seconds)."""

    plans: int
    valid: int
    greedy_valid: int
    cp_statuses: tuple[str, ...]
    wall_s: float
    deterministic_s: float

    def to_wire(self) -> dict[str, object]:
        return {"plans": self.plans, "valid": self.valid, "greedy_valid": self.greedy_valid,
                "cp_statuses": list(self.cp_statuses), "wall_s": self.wall_s, "deterministic_s": self.deterministic_s}

    @classmethod
    def from_wire(cls, fields: _Fields) -> "SeedingFigures":
        return cls(
            plans=fields.integer("plans"),
            valid=fields.integer("valid"),
            greedy_valid=fields.integer("greedy_valid"),
            cp_statuses=fields.ids("cp_statuses", max_items=256),
            wall_s=fields.number("wall_s"),
            deterministic_s=fields.number("deterministic_s"),
        )


@dataclass(frozen=True, slots=True)
class SyncBreak:
    """Where a sync run stopped being reproducible: the epoch of the first fault and what it was."""

    epoch: int
    reason: str

    def to_wire(self) -> dict[str, object]:
        return {"epoch": self.epoch, "reason": self.reason}

    @classmethod
    def from_wire(cls, fields: _Fields) -> "SyncBreak":
        return cls(fields.integer("epoch"), fields.text("reason", 256))


@dataclass(frozen=True, slots=True)
class FrontMessage:
    """An island's report: its status and progress, and plans of its non-dominated set: the
    whole set when `complete` (`island.reporting`: at most every `resend_every` report ticks
    once it changed, and in the last report), else the plans that entered it since plans were
    last sent; `front` None when nothing entered (a heartbeat). `seq` counts the reports sent
    (1, 2, ...; a gap at the receiver is a lost report).

    Sync mode only (absent otherwise): `epoch`, the epoch this report closes (epoch k ends at
    generation k x migration_interval, the last one at max_generations), and `broken`, the
    island's first fault (a wait that timed out), if any."""

    kind: ClassVar[Kind] = Kind.FRONT
    run: str
    sender: str
    seq: int
    status: IslandStatus
    mix: StrategyMix
    progress: IslandProgress
    front: PlanBatch | None = None
    complete: bool = False
    epoch: int | None = None
    broken: SyncBreak | None = None
    #: Adaptive runs: the first generation bred with `mix` (absent: 0, the mix it started with).
    mix_since: int = 0

    def encode(self) -> bytes:
        body: dict[str, object] = {
            "seq": self.seq,
            "status": self.status.value,
            "mix": str(self.mix),
            "progress": self.progress.to_wire(),
            "front": _pack_plans(self.front) if self.front is not None else None,
            "complete": self.complete,
        }
        # Only sync reports carry these, so an asynchronous run's reports are as before.
        if self.epoch is not None:
            body["epoch"] = self.epoch
        if self.broken is not None:
            body["broken"] = self.broken.to_wire()
        if self.mix_since:
            body["mix_since"] = self.mix_since
        return _seal(self.run, self.sender, self.kind, body)

    @classmethod
    def decode(cls, payload: bytes, *, run: str, dims: Dims | None, max_bytes: int = MAX_MESSAGE_BYTES) -> Self:
        sender, body = _open(payload, run, cls.kind, max_bytes)
        text = body.text("mix", 64)
        try:
            mix = StrategyMix.parse(text)
        except ValueError:
            raise _fail(DropReason.FIELD, f"front.mix: expected nus,dus,dgs strategy names, got {text!r}") from None
        front = _unpack_plans(body.raw("front"), "front", dims) if body.has("front") else None
        return cls(
            run,
            sender,
            body.integer("seq"),
            body.enum("status", IslandStatus),  # type: ignore[arg-type]
            mix,
            IslandProgress.from_wire(body.sub("progress")),
            front,
            body.flag("complete"),
            body.integer("epoch") if body.has("epoch") else None,
            SyncBreak.from_wire(body.sub("broken")) if body.has("broken") else None,
            body.integer("mix_since") if body.has("mix_since") else 0,
        )


@dataclass(frozen=True, slots=True)
class StopMessage:
    """The coordinator's word to every island: stop now, send a last report, leave."""

    kind: ClassVar[Kind] = Kind.STOP
    run: str
    sender: str
    reason: str

    def encode(self) -> bytes:
        return _seal(self.run, self.sender, self.kind, {"reason": self.reason})

    @classmethod
    def decode(cls, payload: bytes, *, run: str, max_bytes: int = MAX_MESSAGE_BYTES) -> Self:
        sender, body = _open(payload, run, cls.kind, max_bytes)
        return cls(run, sender, body.text("reason", 256))


@dataclass(frozen=True, slots=True)
class EpochMessage:
    """The coordinator's word on the epochs of a sync run: `closed`, the latest epoch whose
    reports it merged (0: none yet); `stop_epoch`, the closed epoch after which the run stops
    (islands end at the next epoch), or None; `reason`, why it stops ("" while it goes on);
    `reproducible`, false once a fault broke the run's reproducibility (islands then stop
    waiting at epochs)."""

    kind: ClassVar[Kind] = Kind.EPOCH
    run: str
    sender: str
    closed: int
    stop_epoch: int | None = None
    reason: str = ""
    reproducible: bool = True
    #: Adaptive runs: the latest mix order of every island that has one (absent: none).
    orders: tuple[MixOrder, ...] = ()

    def encode(self) -> bytes:
        body: dict[str, object] = {"closed": self.closed, "stop_epoch": self.stop_epoch, "reason": self.reason,
                                   "reproducible": self.reproducible}
        if self.orders:
            body["orders"] = [o.to_wire() for o in self.orders]
        return _seal(self.run, self.sender, self.kind, body)

    @classmethod
    def decode(cls, payload: bytes, *, run: str, max_bytes: int = MAX_MESSAGE_BYTES) -> Self:
        sender, body = _open(payload, run, cls.kind, max_bytes)
        return cls(run, sender, body.integer("closed"), body.optional_integer("stop_epoch"), body.text("reason", 256),
                   body.flag("reproducible"), body.orders("orders") if body.has("orders") else ())


Message: TypeAlias = "MissionMessage | TopologyMessage | MigrantsMessage | FrontMessage | StopMessage | EpochMessage"


# ---------------------------------------------------------------------------------------------
# Counting what is dropped


class DropCounter:
    """Dropped messages by reason, shared by a receiver's threads; each drop is logged (the first
    few of each reason at WARNING, the rest at DEBUG)."""

    _LOUD = 5

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._counts: Counter[str] = Counter()

    def record(self, error: ProtocolError | DropReason, *, key: str = "") -> None:
        reason = error.value if isinstance(error, DropReason) else error.reason
        with self._lock:
            self._counts[reason] += 1
            count = self._counts[reason]
        level = logging.WARNING if count <= self._LOUD else logging.DEBUG
        log.log(level, "event=message_dropped reason=%s key=%s count=%d detail=%r", reason, key, count, str(error)[:200])

    def as_dict(self) -> dict[str, int]:
        with self._lock:
            return dict(sorted(self._counts.items()))

    def add(self, counts: dict[str, int]) -> None:
        """Add counts kept elsewhere (a checkpoint's), without logging them again."""
        with self._lock:
            for reason, count in counts.items():
                self._counts[str(reason)] += int(count)

    @property
    def total(self) -> int:
        with self._lock:
            return sum(self._counts.values())
