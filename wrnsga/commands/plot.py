"""`wrnsga plot RUN_DIR --out DIR`: the figures of a solved run (PNG and SVG)."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from common.errors import MissionError, PlanError
from wrnsga.cli import app

__all__ = ["plot", "plot_run"]

EXIT_INVALID_INPUT = 2


def plot_run(run_dir: Path, out_dir: Path, plan: int | None = None, mission: Path | None = None,
             clusters: int | None = None) -> tuple[list[Path], list[str]]:
    """Draw every figure a run allows into `out_dir`; returns (files written, notes on figures
    skipped). `plan` (index in front.json) defaults to the balanced pick (`common.reports.choice`)."""
    from common.fitness.evaluator import Fitness
    from wrnsga import plots
    from wrnsga.run_data import (balanced_plan, plan_flights, read_archive_log, read_mix_histories, read_run,
                                 time_to_target)

    run = read_run(run_dir, mission)
    front = run.front
    name = plots.short_name(run.mission.name)
    written: list[Path] = []
    notes: list[str] = []
    if len(front) >= 2:
        labels = plots.cluster_labels(plots.zscores(front.objectives), clusters)
        written += plots.save_figure(plots.parallel_coordinates_figure(
            front.objectives, labels, f"{name}: {len(front)} non-dominated plans (z-scores)"), out_dir, "front_parallel")
        written += plots.save_figure(plots.radviz_figure(
            front.objectives, labels, f"{name}: RadViz of the front"), out_dir, "front_radviz")
    else:
        notes.append(f"parallel coordinates and RadViz skipped: the front has {len(front)} valid plan(s), need 2")
    if plan is None:
        plan = balanced_plan(run)
    if plan is not None:
        fitness = Fitness.of(run.mission)
        flights = plan_flights(fitness, run, plan)
        state = "valid" if run.entries[plan].get("valid") else "INVALID"
        written += plots.save_figure(plots.map_figure(fitness, flights, f"{name}: plan {plan} ({state})"), out_dir, "map")
        written += plots.save_figure(plots.gantt_figure(flights, f"{name}: plan {plan} timeline"), out_dir, "gantt")
    history = plots.read_history(run_dir)
    if history is None:
        notes.append("convergence curves skipped: the run has no per-generation history "
                     "(neither history.json nor a 'history' list in summary.json)")
    else:
        written += plots.save_figure(plots.convergence_figure(history, f"{name}: convergence"), out_dir, "convergence")
    log = read_archive_log(run_dir)
    curve = time_to_target(log) if log is not None else None
    if curve is None:
        notes.append("time to target skipped: history.json has no archive log with a valid plan")
    else:
        written += plots.save_figure(plots.time_to_target_figure(curve, f"{name}: time to target"), out_dir,
                                     "time_to_target")
    mixes = read_mix_histories(run_dir)
    if mixes is not None:  # only adaptive runs have one: no note for the others
        written += plots.save_figure(plots.mix_history_figure(mixes, f"{name}: strategy mixes per island"), out_dir,
                                     "mixes")
    return written, notes


@app.command()
def plot(
    run_dir: Annotated[Path, typer.Argument(help="A run's directory (front.json, summary.json).")],
    out: Annotated[Path, typer.Option("--out", help="Directory for the PNG and SVG figures.")],
    plan: Annotated[int | None, typer.Option(min=0, help="Plan for the map and Gantt chart (default: balanced pick).")] = None,
    mission: Annotated[Path | None, typer.Option(help="Mission file (default: the run's summary.json).")] = None,
    clusters: Annotated[int | None, typer.Option(min=1, help="Number of k-means clusters (default from the front size).")] = None,
) -> None:
    """Parallel coordinates, RadViz, map, Gantt chart and convergence curves of a run (and the
    islands' strategy mixes over generations, mixes.png, for an adaptive run)."""
    try:
        written, notes = plot_run(run_dir, out, plan, mission, clusters)
    except (MissionError, PlanError) as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    for note in notes:
        typer.echo(f"note: {note}", err=True)
    typer.echo(f"{len(written)} files written to {out}: " + ", ".join(p.name for p in written))
