"""`wrnsga validate MISSION [--json] [--feasibility]`: check a mission file and summarise it
(exit 0), or list every problem by JSON path (exit 2), a task that no plan can fly outside the
no-fly zones included. `--feasibility` asks CP-SAT whether any plan can be valid
(`common.feasibility.check`): exit 0 feasible, 3 infeasible (naming the constraints in
conflict), 4 unknown within the budget."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from common.bus.wire import DEFAULT_CP_SEED_S
from common.errors import MissionError, Problem
from common.files.mission_file import load_mission, refuse_crossings
from common.files.mission_summary import ALLELES, MissionSummary, log10_int, summarize
from common.mission.model import Mission
from wrnsga.cli import app

__all__ = ["validate", "format_summary"]

EXIT_INVALID = 2
EXIT_INFEASIBLE = 3
EXIT_UNKNOWN = 4
# Sizes up to this many digits are printed exactly in the text summary, longer ones as a mantissa.
_EXACT_DIGITS = 18


def _size(value: int) -> str:
    digits = len(str(value))
    if digits <= _EXACT_DIGITS:
        return str(value)
    exponent = digits - 1
    return f"{value / 10**exponent:.3f}e{exponent}"  # int / int is correctly rounded at any size


def format_summary(source: str, summary: MissionSummary) -> str:
    """The human-readable summary `validate` prints for a valid mission."""
    by_type = ", ".join(f"{kind} {n}" for kind, n in sorted(summary.uavs_by_type.items()))
    lines = [
        f"{source}: valid wrnsga-mission/1",
        f"name: {summary.name}",
        f"tasks: {summary.n_tasks} ({summary.n_multi_uav_tasks} multi-UAV)",
        f"UAVs: {summary.n_uavs} ({by_type})",
        f"ground stations: {summary.n_ground_stations}",
        f"no-fly zones: {summary.n_no_fly_zones}",
        f"time dependencies: {summary.n_time_dependencies}",
        f"vehicle dependencies: {summary.n_vehicle_dependencies}",
        "search space (paper section 3.1):",
    ]
    for allele in ALLELES:
        size = summary.space_sizes[allele]
        lines.append(f"  {allele:<15} {_size(size):>22}  (10^{log10_int(size):.2f})")
    total = summary.total_space_size
    lines.append(f"  {'total':<15} {_size(total):>22}  (10^{log10_int(total):.2f})")
    if summary.warnings:
        lines.append(f"warnings: {len(summary.warnings)}")
        lines += [f"  {w}" for w in summary.warnings]
    else:
        lines.append("warnings: none")
    return "\n".join(lines)


def _problem_dict(problem: Problem) -> dict[str, str]:
    return {"path": problem.path, "message": problem.message}


@app.command()
def validate(
    mission: Annotated[Path, typer.Argument(help="The mission file (wrnsga-mission/1 JSON).", show_default=False)],
    json_output: Annotated[bool, typer.Option("--json", help="Print the summary or the errors as JSON on stdout.")] = False,
    feasibility: Annotated[bool, typer.Option("--feasibility", help="Only ask CP-SAT whether any plan can be valid: exit 0 feasible, 3 infeasible (naming the constraints in conflict), 4 unknown.")] = False,
    cp_seed_s: Annotated[float, typer.Option(min=0.01, max=3600.0, help="With --feasibility: deterministic seconds the check may take.")] = DEFAULT_CP_SEED_S,
) -> None:
    """Check a mission file: print its summary and warnings (exit 0) or every problem (exit 2);
    with --feasibility, whether any plan can be valid (exit 0, 3 or 4)."""
    source = str(mission)
    try:
        loaded = refuse_crossings(load_mission(mission), source)
    except MissionError as error:
        if json_output:
            typer.echo(json.dumps({"valid": False, "source": source, "errors": [_problem_dict(p) for p in error.problems]}, indent=2))
        else:
            typer.echo(f"{source}: invalid mission file, {len(error.problems)} problem(s):", err=True)
            for problem in error.problems:
                typer.echo(str(problem) if problem.path else f"{source}: {problem.message}", err=True)
        raise typer.Exit(EXIT_INVALID) from None
    if feasibility:
        _feasibility(loaded, source, cp_seed_s, json_output)
        return
    summary = summarize(loaded)
    if json_output:
        typer.echo(json.dumps({"valid": True, "source": source, **summary.as_dict()}, indent=2))
    else:
        typer.echo(format_summary(source, summary))


def _feasibility(mission: Mission, source: str, budget_s: float, json_output: bool) -> None:
    """The CP-SAT check alone, its answer as text or JSON and as the exit status."""
    from common.feasibility.check import Feasibility, check_feasibility
    from common.fitness.evaluator import Fitness

    report = check_feasibility(Fitness.of(mission), budget_s)
    if json_output:
        typer.echo(json.dumps({"source": source, **report.as_dict()}, indent=2))
    else:
        typer.echo(report.message(source))
    if report.status is Feasibility.INFEASIBLE:
        raise typer.Exit(EXIT_INFEASIBLE)
    if report.status is Feasibility.UNKNOWN:
        raise typer.Exit(EXIT_UNKNOWN)
