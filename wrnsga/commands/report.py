"""`wrnsga report RUN_DIR --out report.html`: a run as one interactive, offline HTML page."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from common.errors import MissionError, PlanError
from wrnsga.cli import app

__all__ = ["report"]

EXIT_INVALID_INPUT = 2
EXIT_NOTHING_TO_REPORT = 1  # as `wrnsga pick` on a front without a valid plan


@app.command()
def report(
    run_dir: Annotated[Path, typer.Argument(help="A run's directory (front.json, summary.json, history.json).")],
    out: Annotated[Path, typer.Option("--out", help="The HTML file to write.")],
    mission: Annotated[Path | None, typer.Option(help="Mission file (default: the run's summary.json).")] = None,
    plan: Annotated[list[int] | None, typer.Option(
        "--plan", min=0, help="Also show this plan of front.json in full (map, Gantt); repeatable.")] = None,
) -> None:
    """One self-contained HTML page: parallel coordinates with brushing, the picks per profile,
    a chosen plan's map and Gantt chart, and the convergence curves. Opens offline."""
    from wrnsga.report import NothingToReportError, RunDirectoryError, write_report

    try:
        result = write_report(run_dir, out, mission, tuple(plan or ()))
    except (RunDirectoryError, MissionError, PlanError) as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    except NothingToReportError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_NOTHING_TO_REPORT) from None
    for note in result.notes:
        typer.echo(f"note: {note}", err=True)
    typer.echo(f"{result.path}: {result.size_bytes / 1e6:.1f} MB (plotly.js {result.plotly_js_bytes / 1e6:.1f} MB), "
               f"{result.n_valid_plans} valid plans, {result.n_plan_views} shown in full")
