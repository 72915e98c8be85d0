"""`wrnsga export RUN_DIR/front.json --plan I [--geojson PATH] [--qgc DIR] [--waypoints DIR]
[--kml PATH]`: one plan of a front for GIS tools, autopilots and Google Earth (docs/EXPORTS.md)."""
from __future__ import annotations

import json
from datetime import datetime, timezone
from pathlib import Path
from typing import Annotated

import typer

from common.errors import MissionError, PlanError, Problem
from common.reports.outputs import write_json_atomic
from wrnsga.cli import app
from wrnsga.run_data import front_mission_path

__all__ = ["export", "front_mission_path", "parse_start"]

EXIT_INVALID_INPUT = 2


def parse_start(text: str) -> datetime:
    """An ISO 8601 date-time for mission time 0; without a time zone it is taken as UTC."""
    moment = datetime.fromisoformat(text.replace("Z", "+00:00"))
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=timezone.utc)


def _takeoff(takeoff_s: float) -> str:
    # The autopilot files carry no clock: the take-off time is the one thing the operator
    # must add to fly the plan's schedule.
    return f" (take-off {takeoff_s:.0f} s after mission start)"


def _fail(message: str) -> typer.Exit:
    typer.echo(message, err=True)
    return typer.Exit(EXIT_INVALID_INPUT)


@app.command()
def export(
    front: Annotated[Path, typer.Argument(help="A run's front.json (or its directory).")],
    plan: Annotated[int, typer.Option("--plan", min=0, help="Index of the plan in front.json.")] = 0,
    geojson: Annotated[Path | None, typer.Option("--geojson", help="Write the plan's routes here (GeoJSON).")] = None,
    qgc: Annotated[Path | None, typer.Option("--qgc", help="Write one QGroundControl .plan per used UAV into this folder.")] = None,
    waypoints: Annotated[Path | None, typer.Option("--waypoints", help="Write one QGC WPL 110 .waypoints file per used UAV into this folder.")] = None,
    kml: Annotated[Path | None, typer.Option("--kml", help="Write the plan's flights for Google Earth here (KML).")] = None,
    start: Annotated[str, typer.Option("--start", help="Calendar time of mission time 0 in the KML (ISO 8601, UTC unless a zone is given).")] = "2000-01-01T00:00:00Z",
    mission: Annotated[Path | None, typer.Option(help="Mission file (default: the run's summary.json).")] = None,
) -> None:
    """Export one plan of a front: GeoJSON routes, QGroundControl plans, WPL waypoint files
    and KML; at least one of --geojson, --qgc, --waypoints, --kml."""
    from common.fitness.evaluator import Fitness
    from common.files.mission_file import load_mission
    from common.files.plan_file import plan_from_dict
    from common.reports.autopilot import plan_missions
    from common.reports.flight_check import check_flights
    from common.reports.geojson import plan_feature_collection
    from common.reports.kml import write_kml
    from common.reports.qgc_plan import write_plan_files
    from common.reports.waypoint_file import write_waypoint_files

    if geojson is None and qgc is None and waypoints is None and kml is None:
        raise _fail("error: nothing to export: give at least one of --geojson PATH, --qgc DIR, --waypoints DIR, --kml PATH")
    try:
        start_time = parse_start(start)
    except ValueError:
        raise _fail(f"error: --start {start!r}: expected an ISO 8601 date-time such as 2026-05-01T08:00:00Z") from None
    front_path = front / "front.json" if front.is_dir() else front
    try:
        document = json.loads(front_path.read_text(encoding="utf-8"))
        entries = {int(p["index"]): p for p in document["plans"]}
        if plan not in entries:
            raise PlanError(str(front_path), [Problem("$.plans", f"no plan with index {plan} (0..{len(entries) - 1})")])
        loaded = load_mission(front_mission_path(front_path, mission))
        genomes = plan_from_dict(loaded, entries[plan]["plan"], f"{front_path}:plans[{plan}]")
    except (MissionError, PlanError) as error:
        raise _fail(str(error)) from None
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as error:
        raise _fail(f"error: {front_path}: not a readable wrnsga-front/1 file ({error})") from None
    fitness = Fitness.of(loaded)
    entry = entries[plan]
    flying = (qgc, waypoints, kml) != (None, None, None)
    flights = plan_missions(fitness, genomes, 0) if flying else []
    if flying:
        # Checked before anything is written: a refused plan leaves no file behind.
        check = check_flights(fitness, genomes, 0, flights, claimed_valid=entry.get("valid") is True)
        if not check.ok:
            lines = [f"export refused: plan {plan} of {front_path} cannot be flown as exported; nothing written:"]
            lines += [f"  {problem}" for problem in check.problems]
            raise _fail("\n".join(lines))
        for warning in check.warnings:
            typer.echo(f"warning: plan {plan}: {warning}", err=True)
    elif entry.get("valid") is False:
        typer.echo(f"warning: plan {plan} breaks constraints (see `wrnsga evaluate`); its routes are exported as planned", err=True)
    if geojson is not None:
        collection = plan_feature_collection(fitness, genomes, 0, {
            "plan": plan, "valid": entry.get("valid"), "objectives": entry.get("objectives"),
        })
        write_json_atomic(geojson, collection)
        features = collection["features"]
        assert isinstance(features, list)
        typer.echo(f"plan {plan}: {len(features)} UAV routes written to {geojson}")
    if qgc is not None:
        for path, flight in zip(write_plan_files(qgc, loaded, flights), flights):
            typer.echo(f"plan {plan}: {flight.uav}: {len(flight.items)} mission items written to {path}{_takeoff(flight.takeoff_s)}")
    if waypoints is not None:
        for path, flight in zip(write_waypoint_files(waypoints, flights), flights):
            typer.echo(f"plan {plan}: {flight.uav}: {len(flight.items)} mission items written to {path}{_takeoff(flight.takeoff_s)}")
    if kml is not None:
        write_kml(kml, loaded, flights, f"{loaded.name}: plan {plan}", start_time)
        typer.echo(f"plan {plan}: {len(flights)} UAV flights written to {kml} (mission time 0 = {start_time.isoformat()})")
