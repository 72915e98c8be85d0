"""The bounds of every run setting, declared once.

Settings are made in four places: the command line (each option's range comes from here, so
a bad value exits 2 naming the option and its bounds before anything starts), the API
(`wrnsga.solve` checks its keywords before the mission's precompute), the settings objects
(`EngineSettings`, `RunSettings`, `StopRule` check their fields on construction) and the wire
decoder (messages and checkpoints, `common/bus/wire.py`). All four read `BOUNDS`, so a value one
accepts, the others accept too: before, `--max-generations 0` passed the command line and the
engine, then every island dropped the run settings (the wire wanted at least 1) and was
restarted again and again.

A new setting with a bound adds one line to `BOUNDS`, keyed by its field (and keyword) name.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields, is_dataclass
from numbers import Integral, Real
from types import MappingProxyType
from typing import Final

__all__ = [
    "BOUNDS",
    "Bound",
    "bound_problems",
    "check_bounds",
    "field_problems",
    "option_name",
]


@dataclass(frozen=True, slots=True)
class Bound:
    """Values in [low, high] ((low, high] when `low_open`); `integer`: whole numbers only."""

    low: float
    high: float
    integer: bool = True
    low_open: bool = False

    def holds(self, value: object) -> bool:
        # bool is an int to Python, never a count or a rate here.
        if isinstance(value, bool) or not isinstance(value, Real):
            return False
        if self.integer and not isinstance(value, Integral):
            return False
        number = float(value)
        if not math.isfinite(number):
            return False
        above = number > self.low if self.low_open else number >= self.low
        return above and number <= self.high

    def describe(self) -> str:
        """'an integer in [1, 100000000]', 'a number in (0, inf)'."""
        kind = "an integer" if self.integer else "a number"
        opening = "(" if self.low_open else "["
        closing = ")" if math.isinf(self.high) else "]"
        return f"{kind} in {opening}{_number(self.low)}, {_number(self.high)}{closing}"


def _number(value: float) -> str:
    if math.isinf(value):
        return "inf"
    return str(int(value)) if float(value).is_integer() else f"{value:g}"


def _int(low: int, high: int) -> Bound:
    return Bound(low, high)


def _real(low: float, high: float, low_open: bool = False) -> Bound:
    return Bound(low, high, integer=False, low_open=low_open)


_DAY_S = 86_400.0
_ISLANDS = _int(1, 4096)  # the wire lists at most 4096 island ids in one message

#: Every bounded setting, by its field and keyword name. The wire decodes run settings with
#: these same bounds, so changing one changes what islands accept from a coordinator: older
#: islands keep their own bounds.
BOUNDS: Final[Mapping[str, Bound]] = MappingProxyType({
    # The engine (EngineSettings; RunSettings repeats them for the islands).
    "population_size": _int(2, 100_000),
    "offspring_size": _int(1, 1_000_000),
    "mutation_rate": _real(0.0, 1.0),
    "stall_generations": _int(1, 1_000_000),
    "max_generations": _int(1, 100_000_000),
    "tournament_size": _int(1, 1000),
    "restart_after": _int(0, 1_000_000),  # 0: never restart
    "cp_seed_s": _real(0.0, 3600.0),  # deterministic CP-SAT seconds; 0: off
    "archive_max_plans": _int(0, 100_000_000),  # 0: the epsilon archive never widens
    # Each of the seven epsilon resolutions, in its objective's own unit.
    "epsilon": _real(0.0, math.inf, low_open=True),
    # The island model (RunSettings).
    "migration_interval": _int(1, 1_000_000),
    "migrants": _int(0, 10_000),  # MAX_PLANS: the most plans one message carries
    "report_interval": _int(1, 1_000_000),
    "coordinator_timeout_s": _real(0.1, _DAY_S),
    "sync_timeout_s": _real(0.1, _DAY_S),
    "adapt_every": _int(1, 1_000_000),
    # The run (wrnsga.solve, the coordinator's StopRule, the commands).
    "islands": _ISLANDS,
    "expected_islands": _ISLANDS,
    "stall_rounds": _int(1, 1_000_000),
    "time_limit_s": _real(0.1, 365 * _DAY_S),
    "grace_s": _real(0.0, _DAY_S),
    "join_timeout_s": _real(0.1, _DAY_S),
    "checkpoint_every": _int(1, 1_000_000),
    "threads": _int(1, 1024),
})

#: Command-line spellings that are not the field name with dashes: seconds are implied there.
_OPTIONS: Final[Mapping[str, str]] = MappingProxyType({
    "time_limit_s": "--time-limit",
    "sync_timeout_s": "--sync-timeout",
    "coordinator_timeout_s": "--coordinator-timeout",
    "join_timeout_s": "--join-timeout",
    "grace_s": "--grace",
    "expected_islands": "--islands",
})


def option_name(name: str) -> str:
    """The command-line option of setting `name` ('max_generations' -> '--max-generations')."""
    return _OPTIONS.get(name) or "--" + name.replace("_", "-")


def bound_problems(values: Mapping[str, object]) -> list[str]:
    """One line per value outside its bound, naming it ('max_generations must be an integer in
    [1, 100000000], got 0'); None (not set) and names without a bound are skipped. A sequence
    under "epsilon" is checked value by value."""
    problems = []
    for name, value in values.items():
        bound = BOUNDS.get(name)
        if bound is None or value is None:
            continue
        if name == "epsilon" and not isinstance(value, Real):
            problems += _epsilon_problems(bound, value)
        elif not bound.holds(value):
            problems.append(f"{name} must be {bound.describe()}, got {value!r}")
    return problems


def _epsilon_problems(bound: Bound, value: object) -> list[str]:
    items: Iterable[tuple[object, object]]
    if isinstance(value, Mapping):
        items = value.items()
    elif isinstance(value, list | tuple):
        items = enumerate(value)
    else:
        return [f"epsilon must be resolutions by objective, got {value!r}"]
    return [f"epsilon[{key!r}] must be {bound.describe()}, got {resolution!r}"
            for key, resolution in items if not bound.holds(resolution)]


def check_bounds(values: Mapping[str, object]) -> None:
    """ValueError listing every value of `values` outside its bound (see `bound_problems`)."""
    problems = bound_problems(values)
    if problems:
        raise ValueError("; ".join(problems))


def field_problems(settings: object) -> list[str]:
    """`bound_problems` over the fields of a settings dataclass (for its __post_init__)."""
    assert is_dataclass(settings) and not isinstance(settings, type)
    return bound_problems({f.name: getattr(settings, f.name) for f in fields(settings) if f.name in BOUNDS})
