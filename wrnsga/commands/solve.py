"""`wrnsga solve MISSION --out DIR`: run WRNSGA-II (paper section 3.3) and write the front.

The command is a thin layer over `solve_single_island`; `--islands N` with N > 1 hands over
to `wrnsga.commands.solve_islands.solve_islands` (the island model), when that module exists.
"""
from __future__ import annotations

import importlib
import logging
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer

from common.mission.encoding import PlanBatch
from common.errors import MissionError
from common.reports.outputs import (
    EXACT_HV_MAX_POINTS,
    OutputPaths,
    RunningHypervolume,
    history_document,
    hypervolume_summary,
    write_history,
    write_run,
)
from common.search.strategies import StrategyKind, StrategyMix
from common.bus.wire import TopologyKind
from island.engine import Engine, EngineReport, EngineSettings
from wrnsga.cli import app

__all__ = ["SolveResult", "solve_single_island", "solve"]

logger = logging.getLogger(__name__)

EXIT_INVALID_INPUT = 2
HISTORY_HV_EVERY = 10
"""history.json measures the (approximate) hypervolume every this many generations and at the end."""
ISLANDS_MODULE = "wrnsga.commands.solve_islands"


@dataclass(frozen=True, slots=True)
class SolveResult:
    """What a run produced: the final report, the front written and the files."""

    report: EngineReport
    front: PlanBatch
    summary: dict[str, object]
    paths: OutputPaths
    history: list[dict[str, object]]

    @property
    def found_valid(self) -> bool:
        return bool(len(self.front)) and bool((self.front.violations == 0).any())


def solve_single_island(
    mission_path: Path,
    out_dir: Path,
    mix: StrategyMix,
    settings: EngineSettings,
    seed: int,
    on_generation: Callable[[Engine, EngineReport], None] | None = None,
    exact_hv_max_points: int | None = EXACT_HV_MAX_POINTS,
) -> SolveResult:
    """Load the mission, run one engine until it converges or reaches max_generations (or the
    user interrupts it), write front.json, front.csv, summary.json and history.json to `out_dir`.

    history.json has one row per generation (front size, valid plans, evaluations) and an
    approximate hypervolume of the front every `HISTORY_HV_EVERY` generations and at the end.

    Raises `MissionError` for a bad mission file. A run without a valid plan is not an error:
    the front is then the least-violating plans (see `Engine.front`).
    """
    from common.fitness.evaluator import Fitness
    from common.files.mission_file import load_mission

    began = time.perf_counter()
    mission = load_mission(mission_path)
    fitness = Fitness.of(mission)
    precompute_s = time.perf_counter() - began
    logger.info("solve start mission=%s mix=%s seed=%d precompute_s=%.3f", mission.name, mix, seed, precompute_s)
    engine = Engine(fitness, mix, settings, seed)
    history: list[dict[str, object]] = []
    running_hv = RunningHypervolume()

    def record(report: EngineReport, front: PlanBatch | None = None) -> None:
        measure = front is not None or report.generation % HISTORY_HV_EVERY == 0
        if measure and front is None:
            front = engine.front()
        history.append({
            "generation": report.generation,
            "island": "island-0",
            "front_size": report.front_size,
            "valid_plans": report.valid_plans,
            "evaluations": report.evaluations,
            "hypervolume": running_hv.measure(front.objectives[front.violations == 0]) if front is not None else None,
        })

    interrupted = False
    report = engine.step()
    record(report)
    try:
        if on_generation is not None:
            on_generation(engine, report)
        while not engine.finished:
            report = engine.step()
            record(report)
            if on_generation is not None:
                on_generation(engine, report)
    except KeyboardInterrupt:
        interrupted = True
        report = engine.report()
        logger.warning("solve interrupted generation=%d", report.generation)
    wall_time_s = time.perf_counter() - began
    front = engine.front()
    if history and history[-1]["generation"] == report.generation:
        history.pop()  # measured again below on the final front
    record(report, front)
    summary: dict[str, object] = {
        "mission": mission.name,
        "mission_file": str(mission_path),
        "settings": {**settings.as_dict(), "strategies": dict(zip(("nus", "dus", "dgs"), mix.as_tuple()))},
        "seed": seed,
        "n_islands": 1,
        "islands": [{
            "id": "island-0",
            "mix": str(mix),
            "generations": report.generation,
            "evaluations": report.evaluations,
            "migrants_sent": 0,
            "migrants_received": 0,
            "front_size": len(front),
            "status": "interrupted" if interrupted else "finished",
        }],
        "generations": report.generation,
        "evaluations": report.evaluations,
        "wall_time_s": wall_time_s,
        "precompute_s": precompute_s,
        "converged": report.converged,
        "stopped_by": "interrupt" if interrupted else ("stall" if report.converged else "max_generations"),
        "valid_plans": int((front.violations == 0).sum()),
        "first_valid_generation": report.first_valid_generation,
        "hypervolume": hypervolume_summary(front, exact_max_points=exact_hv_max_points),
    }
    paths = write_run(out_dir, fitness, front, summary)
    write_history(out_dir, history_document(history, HISTORY_HV_EVERY))
    logger.info(
        "solve done generations=%d evaluations=%d front=%d valid=%s wall_time_s=%.2f",
        report.generation, report.evaluations, len(front), summary["valid_plans"], wall_time_s,
    )
    return SolveResult(report, front, summary, paths, history)


def _progress_callback(settings: EngineSettings) -> tuple[Callable[[Engine, EngineReport], None], Callable[[], None]]:
    """A rich progress bar on stderr: generation, valid plans, front size, evaluations/s and an
    APPROXIMATE hypervolume of the front on its own bounds (display only)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from common.search.hypervolume import hv_approx, shared_bounds

    progress = Progress(
        TextColumn("generation"),
        MofNCompleteColumn(),
        BarColumn(),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=False,
    )
    task = progress.add_task("solve", total=settings.max_generations, status="")
    started = time.perf_counter()
    last_hv = [0.0]
    progress.start()

    def update(engine: Engine, report: EngineReport) -> None:
        rate = report.evaluations / max(time.perf_counter() - started, 1e-9)
        if report.front_changed:
            valid = engine.front()
            points = valid.objectives[valid.violations == 0]
            last_hv[0] = hv_approx(points, shared_bounds([points]), n_samples=2048)
        status = (
            f"valid {report.valid_plans}/{engine.settings.population_size}  front {report.front_size}  "
            f"stalled {report.stalled_generations}/{engine.settings.stall_generations}  "
            f"{rate:,.0f} eval/s  hv≈{last_hv[0]:.3f}"
        )
        progress.update(task, completed=report.generation, status=status)

    return update, progress.stop


def _islands_entry() -> Callable[..., object] | None:
    try:
        module = importlib.import_module(ISLANDS_MODULE)
    except ModuleNotFoundError as error:
        if error.name == ISLANDS_MODULE:
            return None
        raise
    return getattr(module, "solve_islands", None)


@app.command()
def solve(
    mission: Annotated[Path, typer.Argument(help="Mission file (wrnsga-mission/1).")],
    out: Annotated[Path, typer.Option("--out", help="Directory for front.json, front.csv, summary.json, history.json.")],
    islands: Annotated[int, typer.Option(min=1, help="Number of islands (1: this process only).")] = 1,
    nus: Annotated[StrategyKind | None, typer.Option(help="NUS strategy (number of UAVs per task); default geometric. With --islands > 1 and no strategy given, each island takes a distinct mix, the paper's best first.")] = None,
    dus: Annotated[StrategyKind | None, typer.Option(help="DUS strategy (which UAVs, by distance); default harmonic.")] = None,
    dgs: Annotated[StrategyKind | None, typer.Option(help="DGS strategy (which GCS, by distance); default harmonic.")] = None,
    seed: Annotated[int, typer.Option(help="Random seed: same seed, same front.")] = 0,
    max_generations: Annotated[int, typer.Option(min=0, help="Stop after this many generations.")] = 1000,
    stall_generations: Annotated[int, typer.Option(min=1, help="Stop when the front is unchanged this long.")] = 10,
    stall_tolerance: Annotated[float, typer.Option(min=0.0, max=0.999, help="A generation (island model: a round) that adds at most this share of new plans to the front counts as unchanged; 0 is the paper's rule, 0.01 stops large fronts far sooner.")] = 0.0,
    population_size: Annotated[int, typer.Option(min=1, help="mu: plans kept per generation.")] = 30,
    offspring_size: Annotated[int, typer.Option(min=1, help="lambda: children per generation.")] = 300,
    mutation_rate: Annotated[float, typer.Option(min=0.0, max=1.0, help="Per-gene mutation probability.")] = 0.1,
    exact_hypervolume: Annotated[
        bool,
        typer.Option(help=f"Exact hypervolume even for fronts over {EXACT_HV_MAX_POINTS} plans (can take minutes)."),
    ] = False,
    in_process: Annotated[bool, typer.Option(help="With --islands > 1: islands as threads of this process.")] = False,
    migration_interval: Annotated[int, typer.Option(min=1, help="With --islands > 1: generations between migrations.")] = 5,
    migrants: Annotated[int, typer.Option(min=0, help="With --islands > 1: plans sent to each neighbour.")] = 3,
    topology: Annotated[TopologyKind, typer.Option(help="With --islands > 1: who sends migrants to whom.")] = TopologyKind.RING,
    time_limit: Annotated[float | None, typer.Option(min=0.0, help="With --islands > 1: stop after this many seconds.")] = None,
    no_restart: Annotated[bool, typer.Option("--no-restart", help="With --islands > 1: do not replace island processes that die.")] = False,
) -> None:
    """Search MISSION for non-dominated plans with WRNSGA-II and write them to --out."""
    default = StrategyMix.paper_best()
    chosen = None if (nus, dus, dgs) == (None, None, None) else StrategyMix(
        nus or default.nus, dus or default.dus, dgs or default.dgs)
    mix = chosen or default
    try:
        settings = EngineSettings(
            population_size=population_size,
            offspring_size=offspring_size,
            mutation_rate=mutation_rate,
            stall_generations=stall_generations,
            max_generations=max_generations,
            stall_tolerance=stall_tolerance,
        )
    except ValueError as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    if islands > 1:
        entry = _islands_entry()
        if entry is None:
            typer.echo(f"error: --islands {islands}: the island model is not available yet (use --islands 1)", err=True)
            raise typer.Exit(EXIT_INVALID_INPUT)
        try:
            entry(mission_path=mission, out_dir=out, islands=islands, mix=chosen, settings=settings, seed=seed,
                  in_process=in_process, migration_interval=migration_interval, migrants=migrants,
                  topology=topology, time_limit_s=time_limit, restart=not no_restart)
        except MissionError as error:
            typer.echo(str(error), err=True)
            raise typer.Exit(EXIT_INVALID_INPUT) from None
        return
    callback: Callable[[Engine, EngineReport], None] | None = None
    stop: Callable[[], None] = lambda: None  # noqa: E731
    if sys.stderr.isatty():
        callback, stop = _progress_callback(settings)
    try:
        result = solve_single_island(
            mission, out, mix, settings, seed, callback, None if exact_hypervolume else EXACT_HV_MAX_POINTS
        )
    except MissionError as error:
        stop()
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    stop()
    summary = result.summary
    hv = summary["hypervolume"]
    assert isinstance(hv, dict)
    if result.found_valid:
        typer.echo(
            f"{summary['valid_plans']} non-dominated valid plans after {summary['generations']} generations "
            f"({summary['evaluations']} evaluations, {summary['wall_time_s']:.1f} s, "
            f"{'converged' if summary['converged'] else 'stopped by ' + str(summary['stopped_by'])}); "
            f"hypervolume {hv['value']:.4f}{'' if hv['exact'] else ' (estimate)'} on the front's own bounds, "
            f"reference point 1; written to {out}"
        )
    else:
        fewest = int(result.front.violations.min()) if len(result.front) else 0
        typer.echo(
            f"no valid plan found in {summary['generations']} generations; wrote the {len(result.front)} "
            f"least-violating plans ({fewest} violations each) with their violations to {out}"
        )
