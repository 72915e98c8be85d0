"""Every run setting's bound, declared once (common/search/bounds.py), holds alike on the
command line, in the API, in the settings objects and on the wire: a value one refuses, all
refuse, naming the setting (or its option) and the bound."""
from __future__ import annotations

import math
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

import wrnsga
from common.bus.wire import RunSettings
from common.errors import ProtocolError
from common.search.bounds import BOUNDS, Bound, bound_problems, check_bounds, option_name
from coordinator.state import StopRule
from island.engine import EngineSettings
from wrnsga.cli import app

REPO = Path(__file__).resolve().parents[3]
MISSION = REPO / "missions" / "dataset-01.json"


@dataclass(frozen=True)
class Where:
    """Where one setting is made: the commands that take it as an option, whether
    `wrnsga.solve` takes it as a keyword, and whether RunSettings carries it on the wire."""

    commands: tuple[str, ...] = ()
    api: bool = False
    wire: bool = False


SOLVE, COORDINATOR, ISLAND = "solve", "coordinator", "island"
WHERE: dict[str, Where] = {
    "population_size": Where((SOLVE, COORDINATOR), api=True, wire=True),
    "offspring_size": Where((SOLVE, COORDINATOR), api=True, wire=True),
    "mutation_rate": Where((SOLVE, COORDINATOR), api=True, wire=True),
    "stall_generations": Where((SOLVE,), api=True, wire=True),
    "max_generations": Where((SOLVE, COORDINATOR), api=True, wire=True),
    "tournament_size": Where(wire=True),
    "restart_after": Where((SOLVE, COORDINATOR, ISLAND), api=True, wire=True),
    "cp_seed_s": Where((SOLVE, COORDINATOR, ISLAND), api=True, wire=True),
    "archive_max_plans": Where((SOLVE, COORDINATOR, ISLAND), api=True, wire=True),
    "threads": Where((SOLVE, ISLAND), api=True),
    "epsilon": Where(api=True, wire=True),
    "migration_interval": Where((SOLVE, COORDINATOR, ISLAND), api=True, wire=True),
    "migrants": Where((SOLVE, COORDINATOR, ISLAND), api=True, wire=True),
    "report_interval": Where((SOLVE, COORDINATOR), api=True, wire=True),
    "coordinator_timeout_s": Where((ISLAND,), wire=True),
    "sync_timeout_s": Where((SOLVE, COORDINATOR), api=True, wire=True),
    "adapt_every": Where((SOLVE, COORDINATOR), api=True, wire=True),
    "islands": Where((SOLVE, COORDINATOR), api=True),
    "expected_islands": Where(),  # StopRule's name for --islands (checked below)
    "stall_rounds": Where((COORDINATOR,), api=True),
    "time_limit_s": Where((SOLVE, COORDINATOR), api=True),
    "grace_s": Where((COORDINATOR,)),
    "join_timeout_s": Where((ISLAND,)),
    "checkpoint_every": Where((COORDINATOR,)),
}


def _outside(bound: Bound) -> list[float]:
    """Values just outside `bound`: below it, and above it when it has a finite top."""
    step = 1 if bound.integer else 0.05
    low = bound.low if bound.low_open else bound.low - step
    values: list[float] = [int(low) if bound.integer else low]
    if math.isfinite(bound.high):
        values.append(int(bound.high + step) if bound.integer else bound.high * 2)
    return values


CASES = [(name, value) for name, bound in BOUNDS.items() for value in _outside(bound)]


def _flat(text: str) -> str:
    """Rich's error box as one line (its borders and wraps removed)."""
    return re.sub(r"[\s│╭╮╰╯─]+", " ", text)


def test_every_bound_is_placed() -> None:
    """Each bound of the table is listed above with where it is made (a new bound gets tests)."""
    assert set(WHERE) == set(BOUNDS)


def test_bounds_are_described_exactly() -> None:
    assert BOUNDS["max_generations"].describe() == "an integer in [1, 100000000]"
    assert BOUNDS["mutation_rate"].describe() == "a number in [0, 1]"
    assert BOUNDS["epsilon"].describe() == "a number in (0, inf)"
    assert option_name("time_limit_s") == "--time-limit" and option_name("max_generations") == "--max-generations"


def test_a_bound_refuses_bools_fractions_and_non_finite_numbers() -> None:
    assert not BOUNDS["migrants"].holds(True)
    assert not BOUNDS["migrants"].holds(2.5)
    assert not BOUNDS["mutation_rate"].holds(math.nan)
    assert not BOUNDS["epsilon"].holds(math.inf) and not BOUNDS["epsilon"].holds(0.0)
    assert BOUNDS["epsilon"].holds(1e-9) and BOUNDS["mutation_rate"].holds(1)


def test_the_defaults_hold() -> None:
    """The settings objects' defaults are inside every bound (they construct)."""
    EngineSettings()
    RunSettings()
    StopRule()


@pytest.mark.parametrize(("name", "value"), CASES)
def test_the_command_line_refuses_it_naming_the_option_and_bound(name: str, value: float) -> None:
    bound, where = BOUNDS[name], WHERE[name]
    for command in where.commands:
        args = [command]
        if command in (SOLVE, COORDINATOR):
            args += [str(MISSION), "--out", "/nonexistent/never-written"]
        if command == ISLAND:
            args += ["--connect", "tcp/127.0.0.1:9"]
        result = CliRunner().invoke(app, [*args, option_name(name), str(value)])
        assert result.exit_code == 2, (command, result.output)
        assert f"Invalid value for '{option_name(name)}': must be {bound.describe()}, got {value!r}" in _flat(result.output)


@pytest.mark.parametrize(("name", "value"), CASES)
def test_the_api_refuses_it_before_reading_the_mission(name: str, value: float) -> None:
    """`wrnsga.solve` names the keyword; the mission file does not exist, so the refusal came
    before the mission was read (let alone precomputed)."""
    if not WHERE[name].api:
        return
    given: object = {"makespan_s": value} if name == "epsilon" else value
    key = "epsilon['makespan_s']" if name == "epsilon" else name
    with pytest.raises(ValueError, match=re.escape(f"{key} must be {BOUNDS[name].describe()}, got {value!r}")):
        wrnsga.solve(REPO / "no-such-mission.json", **{name: given})  # type: ignore[arg-type]


@pytest.mark.parametrize(("name", "value"), CASES)
def test_the_wire_and_the_settings_objects_refuse_it(name: str, value: float) -> None:
    bound = BOUNDS[name]
    if WHERE[name].wire:
        plain = RunSettings().to_wire()
        plain[name] = [value] * 7 if name == "epsilon" else value
        with pytest.raises(ProtocolError, match=re.escape(f"settings.{name}: expected")):
            RunSettings.from_plain(plain)
        given: object = (value,) * 7 if name == "epsilon" else value
        with pytest.raises(ValueError, match=re.escape(bound.describe())):
            RunSettings(**{name: given})  # type: ignore[arg-type]
        if name in EngineSettings.__dataclass_fields__:
            with pytest.raises(ValueError, match=re.escape(f"must be {bound.describe()}")):
                EngineSettings(**{name: given})  # type: ignore[arg-type]
    if name in StopRule.__dataclass_fields__:
        with pytest.raises(ValueError, match=re.escape(f"{name} must be {bound.describe()}, got {value!r}")):
            StopRule(**{name: value})  # type: ignore[arg-type]


def test_the_edges_themselves_are_accepted_everywhere() -> None:
    """The bounds are closed where they say so: low and high pass the decoder too."""
    for name in ("population_size", "max_generations", "migrants", "mutation_rate", "sync_timeout_s"):
        bound = BOUNDS[name]
        for value in (bound.low, bound.high):
            typed = int(value) if bound.integer else float(value)
            assert bound_problems({name: typed}) == []
            plain = RunSettings().to_wire()
            plain[name] = typed
            assert getattr(RunSettings.from_plain(plain), name) == typed


def test_check_bounds_lists_every_problem_and_skips_unset_values() -> None:
    with pytest.raises(ValueError) as raised:
        check_bounds({"max_generations": 0, "population_size": 1, "time_limit_s": None, "seed": -5})
    assert str(raised.value) == ("max_generations must be an integer in [1, 100000000], got 0; "
                                 "population_size must be an integer in [2, 100000], got 1")


@pytest.mark.slow
@pytest.mark.parametrize("option", [("--max-generations", "0"), ("--population-size", "1")])
def test_the_island_model_refuses_at_once_instead_of_hanging(option: tuple[str, str], tmp_path: Path) -> None:
    """The issue's case: these settings passed the command line, then every island dropped
    the run settings and was restarted for ever. Now the command exits 2 before any island
    starts (a second on a quiet machine; the bound here leaves room for a loaded one)."""
    began = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "wrnsga", "solve", str(MISSION), "--islands", "2", *option, "--out", str(tmp_path / "run")],
        capture_output=True, text=True, timeout=60, cwd=REPO,
    )
    assert done.returncode == 2, done.stderr
    assert f"Invalid value for '{option[0]}'" in _flat(done.stderr)
    assert time.perf_counter() - began < 30
    assert not (tmp_path / "run").exists()
