"""`wrnsga evaluate MISSION PLAN`: check a plan against every constraint and score it, as JSON."""
from __future__ import annotations

import json
import sys
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from common.errors import MissionError, PlanError
from common.fitness.evaluator import Fitness
from common.files.mission_file import load_mission
from common.files.plan_file import load_plan
from wrnsga.cli import app

__all__ = ["evaluate", "evaluate_plan_file"]

EXIT_INVALID_INPUT = 2


class Routing(str, Enum):
    VISIBILITY = "visibility"
    THETA = "theta"


def evaluate_plan_file(mission_path: Path, plan_path: Path, routing: Routing = Routing.VISIBILITY) -> dict[str, object]:
    """The report `evaluate` prints: validity, violations by family, objectives, timeline."""
    mission = load_mission(mission_path)
    genomes = load_plan(mission, plan_path)
    return Fitness.of(mission, route_method=routing.value).timeline(genomes, 0)


@app.command()
def evaluate(
    mission: Annotated[Path, typer.Argument(help="Mission file (wrnsga-mission/1).")],
    plan: Annotated[Path, typer.Argument(help="Plan file (wrnsga-plan/1).")],
    strict: Annotated[bool, typer.Option(help="Exit 1 when the plan violates a constraint.")] = False,
    routes: Annotated[Routing, typer.Option(help="Exact shortest routes, or the paper's Theta* (slower, never shorter).")] = Routing.VISIBILITY,
) -> None:
    """Check PLAN against every constraint of MISSION and print its objectives and timeline as JSON."""
    try:
        report = evaluate_plan_file(mission, plan, routes)
    except (MissionError, PlanError) as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    json.dump(report, sys.stdout, indent=2)
    sys.stdout.write("\n")
    if strict and not report["valid"]:
        raise typer.Exit(1)
