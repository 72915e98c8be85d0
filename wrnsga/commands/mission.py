"""`wrnsga mission build|export`: missions from GIS files (GeoJSON features, a fleet file, a
GeoTIFF DEM) and back (docs/GIS.md)."""
from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import typer

from common.errors import MissionBuildError, MissionError
from common.files.dem import VerticalUnit
from common.files.gis_mission import TERRAIN_FILE, build_mission, export_mission
from common.files.mission_file import load_mission, mission_to_dict
from common.atomic import write_text_atomic
from missions.catalog import site_names, uav_specs
from missions.documents import to_json
from wrnsga.cli import app

__all__ = ["mission_app", "build", "export"]

EXIT_INVALID_INPUT = 2

mission_app = typer.Typer(
    name="mission",
    help="Missions from GIS files (GeoJSON features, fleet file, GeoTIFF DEM) and back; see docs/GIS.md.",
    no_args_is_help=True,
)
app.add_typer(mission_app, name="mission")


class DemUnit(str, Enum):
    METRE = "m"
    FOOT = "ft"


@mission_app.command()
def build(
    features: Annotated[list[Path], typer.Argument(help="GeoJSON FeatureCollection(s): tasks, no-fly zones, bases, ground stations.")],
    fleet: Annotated[Path, typer.Option("--fleet", help="Fleet file (wrnsga-fleet/1): UAV types, counts, bases.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Mission file to write (wrnsga-mission/1).")],
    dem: Annotated[Optional[Path], typer.Option("--dem", help="Elevation model (GeoTIFF, any CRS); none: sea level.")] = None,
    dem_unit: Annotated[
        Optional[DemUnit], typer.Option("--dem-unit", help="Unit of the DEM's values, over what the file says (default: the band's unit, else metres).")
    ] = None,
) -> None:
    """Build a mission from GIS files, check it like any mission file and write it atomically.

    Every problem is listed with its file, feature index and property, and nothing is written (exit 2).
    """
    unit = VerticalUnit(dem_unit.value) if dem_unit is not None else None
    try:
        built = build_mission(features, fleet, uav_specs(), dem, unit)
    except MissionBuildError as error:
        typer.echo(f"mission build: {len(error.problems)} problem(s); nothing written:", err=True)
        for problem in error.problems:
            typer.echo(str(problem), err=True)
        for warning in error.warnings:
            typer.echo(f"warning: {warning}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    for warning in built.warnings:
        typer.echo(f"warning: {warning}", err=True)
    # The bundled datasets' layout: one grid row, position or id list a line.
    write_text_atomic(out, to_json(mission_to_dict(built.mission)))
    mission = built.mission
    terrain = mission.terrain
    relief = (
        f"terrain {terrain.elevation_ft.shape[0]} x {terrain.elevation_ft.shape[1]} nodes (DEM unit: {built.terrain_unit})"
        if terrain is not None else "no terrain (sea level)"
    )
    typer.echo(
        f"{out}: {len(mission.tasks)} tasks, {len(mission.uavs)} UAVs, {len(mission.ground_stations)} ground stations, "
        f"{len(mission.no_fly_zones)} no-fly zones, {len(mission.time_dependencies)} time and "
        f"{len(mission.vehicle_dependencies)} vehicle dependencies, {relief}"
    )


@mission_app.command()
def export(
    mission: Annotated[Path, typer.Argument(help="Mission file (wrnsga-mission/1).")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for features.geojson, fleet.json and terrain.tif.")],
) -> None:
    """Write a mission as GIS files that QGIS opens and `mission build` reads back."""
    try:
        loaded = load_mission(mission)
    except MissionError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    written = export_mission(loaded, out, uav_specs(), site_names())
    stale = out / TERRAIN_FILE
    if loaded.terrain is None and stale.exists():
        typer.echo(f"warning: {stale} is from an earlier export: this mission has no terrain, do not pass it to --dem", err=True)
    for path in written:
        typer.echo(f"wrote {path}")
