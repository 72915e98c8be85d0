"""`wrnsga experiment [--datasets 1,2] [--runs R] [--quick] --out DIR`: the paper's strategy study."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from wrnsga.options import bounded
from common.fitness.evaluator import OBJECTIVES
from common.search.plan_archive import ArchiveKind, parse_epsilon
from wrnsga.cli import app

__all__ = ["experiment", "QUICK_DATASETS", "QUICK_RUNS", "QUICK_GENERATIONS"]

EXIT_INVALID_INPUT = 2
QUICK_DATASETS = "1,2"
QUICK_RUNS = 2
QUICK_GENERATIONS = 30


@app.command()
def experiment(
    out: Annotated[Path, typer.Option("--out", help="Directory for runs/, tables.md, runs.csv, runs.json.")],
    datasets: Annotated[str | None, typer.Option(help="Dataset ids (missions/dataset-NN.json; ranges like 1-12) or mission files, comma-separated [1-16].")] = None,
    runs: Annotated[int | None, typer.Option(min=1, help="Runs per dataset and configuration [10].")] = None,
    quick: Annotated[bool, typer.Option("--quick", help=f"Datasets {QUICK_DATASETS}, {QUICK_RUNS} runs, {QUICK_GENERATIONS} generations at most.")] = False,
    max_generations: Annotated[int | None, typer.Option(**bounded("max_generations"), help="Generation limit [1000; quick: 30].")] = None,
    stall_generations: Annotated[int, typer.Option(**bounded("stall_generations"), help="Stop after this many generations without progress of the archive.")] = 10,
    archive: Annotated[ArchiveKind, typer.Option(help="epsilon (default; progress = a new box) or full (the paper's archive and rule).")] = ArchiveKind.EPSILON,
    epsilon: Annotated[str | None, typer.Option(help="Box sizes of the epsilon archive by name, e.g. makespan_s=300 (others: each mission's defaults).")] = None,
    population_size: Annotated[int, typer.Option(**bounded("population_size"), help="mu.")] = 30,
    offspring_size: Annotated[int, typer.Option(**bounded("offspring_size"), help="lambda.")] = 300,
    mutation_rate: Annotated[float, typer.Option(**bounded("mutation_rate"))] = 0.1,
    reference: Annotated[float, typer.Option(help="Hypervolume reference point (normalised units; the value is the dominated fraction of [0, reference]^7).")] = 1.1,
    workers: Annotated[int, typer.Option(min=0, help="Worker processes (0: one per core).")] = 0,
) -> None:
    """The paper's study: NUS, DUS, DGS with four strategies each, then the best combination.

    Writes tables.md (Tables 2-5), runs.csv and runs.json; finished runs in --out are kept.
    """
    from island.engine import EngineSettings
    from wrnsga.experiment import ExperimentMismatch, ExperimentSettings, run_experiment

    specs = datasets or (QUICK_DATASETS if quick else ",".join(str(i) for i in range(1, 17)))
    try:
        engine = EngineSettings(
            population_size=population_size, offspring_size=offspring_size, mutation_rate=mutation_rate,
            stall_generations=stall_generations, archive=archive,
            max_generations=max_generations if max_generations is not None else (QUICK_GENERATIONS if quick else 1000),
        )
        overrides = parse_epsilon(epsilon, OBJECTIVES) if epsilon else {}
        if overrides and archive is not ArchiveKind.EPSILON:
            raise ValueError("--epsilon needs --archive epsilon")
    except ValueError as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    from wrnsga.experiment import dataset_path, expand_dataset_specs

    names = expand_dataset_specs(specs)
    missing = [str(dataset_path(s)[1]) for s in names if not dataset_path(s)[1].exists()]
    if missing:
        typer.echo(f"error: no mission file for {', '.join(missing)}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT)
    settings = ExperimentSettings(names, runs or (QUICK_RUNS if quick else 10), engine, reference, workers, overrides)

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    progress = Progress(TextColumn("runs"), MofNCompleteColumn(), BarColumn(), TextColumn("{task.fields[note]}"),
                        TimeElapsedColumn(), TimeRemainingColumn(), console=Console(stderr=True),
                        disable=not sys.stderr.isatty())
    task = progress.add_task("experiment", total=None, note="")

    def update(done: int, total: int, skipped: int) -> None:
        progress.update(task, completed=done, total=total, note=f"{skipped} kept from earlier" if skipped else "")

    try:
        with progress:
            result = run_experiment(out, settings, update)
    except ExperimentMismatch as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    total = len(result["runs"])  # type: ignore[arg-type]
    typer.echo(f"{total} runs ({result['skipped_runs']} kept from earlier) in {result['wall_time_s']:.1f} s; "
               f"wrote {out / 'tables.md'}, {out / 'runs.csv'}, {out / 'runs.json'}, {out / 'study.png'}")
