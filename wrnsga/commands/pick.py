"""`wrnsga pick RUN_DIR/front.json --profile cheap -k 3`: the few plans an operator should look at."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from common.reports.choice import ChoiceMethod, ChoiceProfile, parse_weights, pick_plans, profile_weights, read_front
from common.errors import PlanError
from common.fitness.evaluator import OBJECTIVES
from wrnsga.cli import app

__all__ = ["pick"]

EXIT_INVALID_INPUT = 2


def _front_path(path: Path) -> Path:
    return path / "front.json" if path.is_dir() else path


@app.command()
def pick(
    front: Annotated[Path, typer.Argument(help="A run's front.json (or its directory).")],
    profile: Annotated[ChoiceProfile, typer.Option(help="Named preference.")] = ChoiceProfile.BALANCED,
    weights: Annotated[str | None, typer.Option(help="Explicit weights, e.g. cost=3,makespan_s=1 (overrides --profile).")] = None,
    k: Annotated[int, typer.Option("-k", "--k", min=1, help="How many plans to suggest.")] = 3,
    method: Annotated[ChoiceMethod, typer.Option(help="asf (achievement scalarising), topsis or knee.")] = ChoiceMethod.ASF,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of text.")] = False,
) -> None:
    """Suggest the k non-dominated plans that best fit a preference, each explained in one line."""
    try:
        w = parse_weights(weights) if weights else profile_weights(profile)
    except ValueError as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    try:
        document = read_front(_front_path(front))
    except PlanError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    if not len(document):
        typer.echo(f"error: {front}: the front has no valid plan to choose from", err=True)
        raise typer.Exit(1)
    picks = pick_plans(document.objectives, w, k, method, document.indices)
    if as_json:
        typer.echo(json.dumps({
            "front": str(document.path),
            "method": method.value,
            "weights": dict(zip(OBJECTIVES, (float(v) for v in np.asarray(w)))),
            "profile": None if weights else profile.value,
            "picks": [p.as_dict() for p in picks],
        }, indent=2))
        return
    label = f"weights {weights}" if weights else f"profile {profile.value}"
    typer.echo(f"{len(picks)} of {len(document)} valid plans for {label} ({method.value}):")
    for rank, chosen in enumerate(picks, 1):
        o = dict(zip(OBJECTIVES, chosen.objectives))
        typer.echo(
            f"{rank}. plan {chosen.index}: {chosen.explanation}\n"
            f"   cost {o['cost']:.0f}, makespan {o['makespan_s'] / 60:.0f} min, risk {o['risk_pct']:.1f} %, "
            f"{int(o['uavs'])} UAVs, fuel {o['fuel_kg']:.0f} kg, flight time {o['flight_time_s'] / 60:.0f} min, "
            f"{o['distance_nm']:.0f} NM"
        )
