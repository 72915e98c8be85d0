"""`wrnsga solve MISSION --out DIR`: run WRNSGA-II (paper section 3.3) and write the front.

A thin layer over `wrnsga.solve` (one island in this process, or the island model on this
machine with `--islands N`) and `SolveResult.save`.
"""
from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
import typer

from wrnsga.options import bounded
from common.errors import InfeasibleMissionError, MissionError, Problem
from common.reports.outputs import EXACT_HV_MAX_POINTS
from common.search.plan_archive import ArchiveKind, parse_epsilon
from common.search.strategies import StrategyKind, StrategyMix
from common.search.survival import ConstraintRule
from common.bus.wire import DEFAULT_ADAPT_EVERY, DEFAULT_CP_SEED_S, DEFAULT_SYNC_TIMEOUT_S, MixMode, TopologyKind
from wrnsga.cli import app
from wrnsga.commands.search_options import CONSTRAINTS_HELP, RESTART_AFTER_HELP

if TYPE_CHECKING:
    from island.engine import Engine, EngineReport
    from wrnsga.api import SolveResult

__all__ = ["solve"]

EXIT_INVALID_INPUT = 2
EXIT_INFEASIBLE = 3  # as `wrnsga validate --feasibility`


def _progress_callback(max_generations: int, stall_generations: int) -> tuple[Callable[[Engine, EngineReport], None], Callable[[], None]]:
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
    task = progress.add_task("solve", total=max_generations, status="")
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
            f"stalled {report.stalled_generations}/{stall_generations}  "
            f"{rate:,.0f} eval/s  hv≈{last_hv[0]:.3f}"
        )
        progress.update(task, completed=report.generation, status=status)

    return update, progress.stop


@app.command()
def solve(
    mission: Annotated[Path, typer.Argument(help="Mission file (wrnsga-mission/1).", rich_help_panel="Problem")],
    out: Annotated[Path, typer.Option("--out", rich_help_panel="Output", help="Directory for front.json, front.csv, summary.json, history.json.")],
    islands: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("islands"), help="Number of islands (1: this process only).")] = 1,
    nus: Annotated[StrategyKind | None, typer.Option(rich_help_panel="Search", help="NUS strategy (number of UAVs per task); default geometric. With --islands > 1 and no strategy given, each island takes a distinct mix, the paper's best first.")] = None,
    dus: Annotated[StrategyKind | None, typer.Option(rich_help_panel="Search", help="DUS strategy (which UAVs, by distance); default harmonic.")] = None,
    dgs: Annotated[StrategyKind | None, typer.Option(rich_help_panel="Search", help="DGS strategy (which GCS, by distance); default harmonic.")] = None,
    seed: Annotated[int, typer.Option(rich_help_panel="Search", help="Random seed: same seed, same front.")] = 0,
    max_generations: Annotated[int, typer.Option(rich_help_panel="Archive and stopping", **bounded("max_generations"), help="Stop after this many generations.")] = 1000,
    stall_generations: Annotated[int, typer.Option(rich_help_panel="Archive and stopping", **bounded("stall_generations"), help="Stop after this many generations without progress of the archive (island model: rounds of the global archive).")] = 10,
    archive: Annotated[ArchiveKind, typer.Option(rich_help_panel="Archive and stopping", help="epsilon: at most one plan per box of --epsilon, progress = a new box (default); full: every non-dominated plan, the paper's rule.")] = ArchiveKind.EPSILON,
    epsilon: Annotated[str | None, typer.Option(rich_help_panel="Archive and stopping", help="Box sizes of the epsilon archive, e.g. makespan_s=300,fuel_kg=20 (names as in front.csv; others keep the mission's defaults, written to summary.json).")] = None,
    population_size: Annotated[int, typer.Option(rich_help_panel="Search", **bounded("population_size"), help="mu: plans kept per generation.")] = 30,
    offspring_size: Annotated[int, typer.Option(rich_help_panel="Search", **bounded("offspring_size"), help="lambda: children per generation.")] = 300,
    mutation_rate: Annotated[float, typer.Option(rich_help_panel="Search", **bounded("mutation_rate"), help="Per-gene mutation probability.")] = 0.1,
    constraints: Annotated[ConstraintRule, typer.Option(rich_help_panel="Search", help=CONSTRAINTS_HELP)] = ConstraintRule.COUNT,
    restart_after: Annotated[int, typer.Option(rich_help_panel="Search", **bounded("restart_after"), help=RESTART_AFTER_HELP)] = 0,
    exact_hypervolume: Annotated[
        bool,
        typer.Option(rich_help_panel="Output",
                     help=f"Exact hypervolume even for fronts over {EXACT_HV_MAX_POINTS} plans (can take minutes)."),
    ] = False,
    threads: Annotated[int | None, typer.Option(rich_help_panel="Search", **bounded("threads"), help="Plans scored side by side by each island (default: the cores this process may use, divided among the islands); the front does not depend on it.")] = None,
    in_process: Annotated[bool, typer.Option(rich_help_panel="Island model", help="With --islands > 1: islands as threads of this process.")] = False,
    migration_interval: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("migration_interval"), help="With --islands > 1: generations between migrations.")] = 5,
    migrants: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("migrants"), help="With --islands > 1: plans sent to each neighbour.")] = 3,
    report_interval: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("report_interval"), help="With --islands > 1: generations between an island's report ticks (it reports at a tick only if its front changed, else a heartbeat every 5th; --stall-generations counts ticks; ignored with --sync).")] = 1,
    topology: Annotated[TopologyKind, typer.Option(rich_help_panel="Island model", help="With --islands > 1: who sends migrants to whom.")] = TopologyKind.RING,
    sync: Annotated[bool, typer.Option("--sync/--no-sync", rich_help_panel="Island model", help="With --islands > 1: reproducible mode: migrants and fronts at fixed epochs, used in slot order (same seed, same front; --stall-generations counts epochs).")] = False,
    sync_timeout: Annotated[float, typer.Option(rich_help_panel="Island model", **bounded("sync_timeout_s"), help="With --sync: seconds an epoch waits for a lost or slow island before the run goes on, no longer reproducible.")] = DEFAULT_SYNC_TIMEOUT_S,
    mixes: Annotated[MixMode, typer.Option(rich_help_panel="Island model", help="With --islands > 1: fixed (each island keeps its mix) or adaptive (every --adapt-every rounds the least-credited island switches to a mix drawn by credit; summary.json's mix_history).")] = MixMode.FIXED,
    adapt_every: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("adapt_every"), help="With --mixes adaptive: rounds (--sync: epochs) between switches.")] = DEFAULT_ADAPT_EVERY,
    time_limit: Annotated[float | None, typer.Option(rich_help_panel="Archive and stopping", **bounded("time_limit_s"), help="Stop after this many seconds of wall time, mission precompute included, on one island or many; the run keeps what it found.")] = None,
    restart: Annotated[bool, typer.Option("--restart/--no-restart", rich_help_panel="Island model", help="With --islands > 1: replace island processes that die.")] = True,
    cp_seed_s: Annotated[float, typer.Option(rich_help_panel="Search", **bounded("cp_seed_s"), help="Deterministic seconds of CP-SAT: a check that some plan can be valid (an impossible mission stops here, exit 3, naming the constraints in conflict), then seed plans for generation 0 (each island its own; the seed gets this per 16 tasks). 0: off, the paper's random start.")] = DEFAULT_CP_SEED_S,
) -> None:
    """Search MISSION for non-dominated plans with WRNSGA-II and write them to --out."""
    # Imported here, not at the top: a refused option (exit 2) must not wait for numba.
    from common.files.mission_file import crossing_problems, load_mission
    from common.fitness.evaluator import OBJECTIVES
    from wrnsga.api import solve as solve_mission

    default = StrategyMix.paper_best()
    chosen = None if (nus, dus, dgs) == (None, None, None) else StrategyMix(
        nus or default.nus, dus or default.dus, dgs or default.dgs)
    callback: Callable[[Engine, EngineReport], None] | None = None
    stop: Callable[[], None] = lambda: None  # noqa: E731
    try:
        loaded = load_mission(mission)
        crossings = crossing_problems(loaded)
        for problem in crossings:
            typer.echo(f"warning: {mission}: {problem}; every plan will break `path`", err=True)
        if islands == 1 and sys.stderr.isatty():
            callback, stop = _progress_callback(max_generations, stall_generations)
        result = solve_mission(
            loaded, islands=islands, in_process=in_process, seed=seed, strategies=chosen,
            max_generations=max_generations, stall_generations=stall_generations, archive=archive,
            epsilon=parse_epsilon(epsilon, OBJECTIVES) if epsilon else None,
            population_size=population_size, offspring_size=offspring_size, mutation_rate=mutation_rate,
            constraints=constraints, restart_after=restart_after, migration_interval=migration_interval, migrants=migrants, report_interval=report_interval,
            topology=topology, time_limit_s=time_limit,
            sync=sync, sync_timeout_s=sync_timeout, mixes=mixes, adapt_every=adapt_every,
            restart=restart, exact_hypervolume=exact_hypervolume, threads=threads, on_generation=callback,
            cp_seed_s=cp_seed_s,
        )
    except InfeasibleMissionError as error:
        stop()
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INFEASIBLE) from None
    except MissionError as error:
        stop()
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    except ValueError as error:
        stop()
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    stop()
    result.save(out)
    typer.echo(_outcome(result, out, crossings))


def _reference_point(hv: dict[str, object]) -> str:
    reference = hv.get("reference_point")
    values = list(reference.values()) if isinstance(reference, dict) else list(reference) if isinstance(reference, list) else []
    return f"{values[0]:g}" if values else "none"


def _reproducibility(summary: dict[str, object]) -> str:
    """"; reproducible" or where a sync run stopped being so; nothing for an asynchronous run."""
    record = summary.get("reproducibility")
    if not isinstance(record, dict) or record.get("mode") != "sync":
        return ""
    if record.get("reproducible"):
        return "; reproducible (sync)"
    return f"; NOT reproducible from epoch {record.get('broken_at_epoch')} ({record.get('reason')})"


def _breaks(result: SolveResult, crossings: list[Problem]) -> str:
    """"; they break: path (in 19 of 19 plans), ..." for a front without a valid plan: every
    family its plans break, most shared first, and the mission's crossing tasks as the cause."""
    from common.fitness.evaluator import FAMILIES

    violations = result.fitness.evaluate(result.batch.genomes).violations
    plans = len(violations)
    counts = {name: int((violations[:, f] > 0).sum()) for f, name in enumerate(FAMILIES)}
    broken = sorted((name for name, n in counts.items() if n), key=lambda name: -counts[name])
    if not broken:
        return ""
    listed = ", ".join(f"{name} (in {counts[name]} of {plans} plans)" for name in broken)
    # A crossing problem's message opens with its cause: "task 't3' crosses no-fly zone 'n1' ...: ...".
    causes = [p.message.partition(": ")[0] for p in crossings] if "path" in broken else []
    return f"; they break: {listed}" + (f"; cause: {'; '.join(causes)}" if causes else "")


def _seeding(summary: dict[str, object]) -> str:
    """"; generation 0 seeded: N plans, V valid, S s" when the CP-SAT seed ran, else nothing."""
    seeding = summary.get("seeding")
    if not isinstance(seeding, dict):
        return ""
    return (f"; generation 0 seeded: {seeding['plans']} plans, {seeding['valid']} valid, "
            f"{seeding['wall_s']:.1f} s")


def _outcome(result: "SolveResult", out: Path, crossings: list[Problem] | None = None) -> str:
    """One line on what the run found and where it went."""
    summary = result.summary
    hv = summary["hypervolume"]
    assert isinstance(hv, dict)
    stopped = "converged" if summary["converged"] else f"stopped by {summary['stopped_by']}"
    if summary["n_islands"] != 1:
        dropped = summary.get("dropped_messages") or "none"
        lost = f"; lost reports {summary['lost_reports']}" if summary.get("lost_reports") else ""
        return (f"{summary['valid_plans']} non-dominated valid plans from {summary['n_islands']} islands after up to "
                f"{summary['generations']} generations ({summary['wall_time_s']:.1f} s, {stopped}); "
                f"dropped messages {dropped}{lost}{_reproducibility(summary)}; written to {out}"
                f"{_breaks(result, crossings or []) if not result.found_valid and len(result.batch) else ''}")
    if result.found_valid:
        return (f"{summary['valid_plans']} non-dominated valid plans after {summary['generations']} generations "
                f"({summary['evaluations']} evaluations, {summary['wall_time_s']:.1f} s, {stopped}{_seeding(summary)}); "
                f"hypervolume {hv['value']:.4f}{'' if hv['exact'] else ' (estimate)'} on the front's own bounds, "
                f"reference point {_reference_point(hv)}; written to {out}")
    fewest = int(result.batch.violations.min()) if len(result.batch) else 0
    seeded = f" ({_seeding(summary)[2:]})" if "seeding" in summary else ""
    return (f"no valid plan found in {summary['generations']} generations{seeded}; wrote the {len(result.batch)} "
            f"least-violating plans ({fewest} violations each) with their violations to {out}"
            f"{_breaks(result, crossings or []) if len(result.batch) else ''}"
            + _least_violating(result))


def _least_violating(result: SolveResult) -> str:
    """The instances of the front's plan with the least total violation, one per line."""
    batch = result.batch
    if not len(batch):
        return ""
    cv = result.fitness.evaluate(batch.genomes).cv
    best = int(np.lexsort((cv, batch.violations))[0])
    flown = result.fitness.timeline(batch.genomes, best)["violations"]
    assert isinstance(flown, dict)
    lines = [f"\nfront.json plan {best} (cv {flown['cv']:.3g}) breaks:"]
    lines += [f"  {i['family']}: {i['message']}" for i in flown["instances"]]
    return "\n".join(lines)
