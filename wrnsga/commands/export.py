"""`wrnsga export RUN_DIR/front.json --plan I --geojson PATH`: a plan's routes as GeoJSON."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from common.errors import MissionError, PlanError, Problem
from common.reports.outputs import write_json_atomic
from wrnsga.cli import app
from wrnsga.run_data import front_mission_path  # kept importable from here, where it used to live

__all__ = ["export", "front_mission_path"]

EXIT_INVALID_INPUT = 2


@app.command()
def export(
    front: Annotated[Path, typer.Argument(help="A run's front.json (or its directory).")],
    geojson: Annotated[Path, typer.Option("--geojson", help="Write the plan's routes here (GeoJSON).")],
    plan: Annotated[int, typer.Option("--plan", min=0, help="Index of the plan in front.json.")] = 0,
    mission: Annotated[Path | None, typer.Option(help="Mission file (default: the run's summary.json).")] = None,
) -> None:
    """Export one plan of a front as GeoJSON: one LineString per UAV with times and profiles."""
    from common.fitness.evaluator import Fitness
    from common.reports.geojson import plan_feature_collection
    from common.files.mission_file import load_mission
    from common.files.plan_file import plan_from_dict

    front_path = front / "front.json" if front.is_dir() else front
    try:
        document = json.loads(front_path.read_text(encoding="utf-8"))
        entries = {int(p["index"]): p for p in document["plans"]}
        if plan not in entries:
            raise PlanError(str(front_path), [Problem("$.plans", f"no plan with index {plan} (0..{len(entries) - 1})")])
        loaded = load_mission(front_mission_path(front_path, mission))
        genomes = plan_from_dict(loaded, entries[plan]["plan"], f"{front_path}:plans[{plan}]")
    except (MissionError, PlanError) as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as error:
        typer.echo(f"error: {front_path}: not a readable wrnsga-front/1 file ({error})", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    fitness = Fitness.of(loaded)
    entry = entries[plan]
    collection = plan_feature_collection(fitness, genomes, 0, {
        "plan": plan, "valid": entry.get("valid"), "objectives": entry.get("objectives"),
    })
    write_json_atomic(geojson, collection)
    features = collection["features"]
    assert isinstance(features, list)
    typer.echo(f"plan {plan}: {len(features)} UAV routes written to {geojson}")
