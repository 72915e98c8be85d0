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

from wrnsga.options import bounded, help_for
from common.errors import InfeasibleMissionError, MissionError, Problem
from common.reports.outputs import EXACT_HV_MAX_POINTS
from common.search.plan_archive import DEFAULT_ARCHIVE_MAX_PLANS, ArchiveKind, parse_epsilon
from common.search.strategies import StrategyKind, StrategyMix
from common.search.survival import ConstraintRule
from common.bus.wire import DEFAULT_ADAPT_EVERY, DEFAULT_CP_SEED_S, DEFAULT_SYNC_TIMEOUT_S, MixMode, TopologyKind
from wrnsga.cli import app
from wrnsga.commands.mission_checks import warn_crossings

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
    max_generations: Annotated[int, typer.Option(rich_help_panel="Archive and stopping", **bounded("max_generations"), help=help_for("max_generations"))] = 1000,
    stall_generations: Annotated[int, typer.Option(rich_help_panel="Archive and stopping", **bounded("stall_generations"), help="Stop after this many generations without progress of the archive (island model: rounds of the global archive).")] = 10,
    archive: Annotated[ArchiveKind, typer.Option(rich_help_panel="Archive and stopping", help=help_for("archive"))] = ArchiveKind.EPSILON,
    epsilon: Annotated[str | None, typer.Option(rich_help_panel="Archive and stopping", help=help_for("epsilon"))] = None,
    archive_max_plans: Annotated[int, typer.Option(rich_help_panel="Archive and stopping", **bounded("archive_max_plans"), help=help_for("archive_max_plans"))] = DEFAULT_ARCHIVE_MAX_PLANS,
    population_size: Annotated[int, typer.Option(rich_help_panel="Search", **bounded("population_size"), help=help_for("population_size"))] = 30,
    offspring_size: Annotated[int, typer.Option(rich_help_panel="Search", **bounded("offspring_size"), help=help_for("offspring_size"))] = 300,
    mutation_rate: Annotated[float, typer.Option(rich_help_panel="Search", **bounded("mutation_rate"), help=help_for("mutation_rate"))] = 0.1,
    constraints: Annotated[ConstraintRule, typer.Option(rich_help_panel="Search", help=help_for("constraints"))] = ConstraintRule.COUNT,
    restart_after: Annotated[int, typer.Option(rich_help_panel="Search", **bounded("restart_after"), help=help_for("restart_after"))] = 0,
    exact_hypervolume: Annotated[
        bool,
        typer.Option(rich_help_panel="Output",
                     help=f"Exact hypervolume even for fronts over {EXACT_HV_MAX_POINTS} plans (can take minutes)."),
    ] = False,
    threads: Annotated[int | None, typer.Option(rich_help_panel="Search", **bounded("threads"), help="Plans scored side by side by each island (default: the cores this process may use, divided among the islands); the front does not depend on it.")] = None,
    in_process: Annotated[bool, typer.Option(rich_help_panel="Island model", help="With --islands > 1: islands as threads of this process.")] = False,
    migration_interval: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("migration_interval"), help=help_for("migration_interval", before="With --islands > 1: "))] = 5,
    migrants: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("migrants"), help=help_for("migrants", before="With --islands > 1: "))] = 3,
    report_interval: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("report_interval"), help=help_for("report_interval", before="With --islands > 1: ", stall="--stall-generations"))] = 1,
    topology: Annotated[TopologyKind, typer.Option(rich_help_panel="Island model", help=help_for("topology", before="With --islands > 1: "))] = TopologyKind.RING,
    sync: Annotated[bool, typer.Option("--sync/--no-sync", rich_help_panel="Island model", help=help_for("sync", before="With --islands > 1: ", stall="--stall-generations"))] = False,
    sync_timeout: Annotated[float, typer.Option(rich_help_panel="Island model", **bounded("sync_timeout_s"), help=help_for("sync_timeout_s"))] = DEFAULT_SYNC_TIMEOUT_S,
    mixes: Annotated[MixMode, typer.Option(rich_help_panel="Island model", help=help_for("mixes", before="With --islands > 1: "))] = MixMode.FIXED,
    adapt_every: Annotated[int, typer.Option(rich_help_panel="Island model", **bounded("adapt_every"), help=help_for("adapt_every"))] = DEFAULT_ADAPT_EVERY,
    time_limit: Annotated[float | None, typer.Option(rich_help_panel="Archive and stopping", **bounded("time_limit_s"), help="Stop after this many seconds of wall time, mission precompute included, on one island or many; the run keeps what it found.")] = None,
    restart: Annotated[bool, typer.Option("--restart/--no-restart", rich_help_panel="Island model", help="With --islands > 1: replace island processes that die.")] = True,
    cp_seed_s: Annotated[float, typer.Option(rich_help_panel="Search", **bounded("cp_seed_s"), help=help_for("cp_seed_s"))] = DEFAULT_CP_SEED_S,
) -> None:
    """Search MISSION for non-dominated plans with WRNSGA-II and write them to --out."""
    # Imported here, not at the top: a refused option (exit 2) must not wait for numba.
    from common.files.mission_file import load_mission
    from common.fitness.evaluator import OBJECTIVES
    from wrnsga.api import solve as solve_mission

    default = StrategyMix.paper_best()
    chosen = None if (nus, dus, dgs) == (None, None, None) else StrategyMix(
        nus or default.nus, dus or default.dus, dgs or default.dgs)
    callback: Callable[[Engine, EngineReport], None] | None = None
    stop: Callable[[], None] = lambda: None  # noqa: E731
    try:
        loaded = load_mission(mission)
        crossings = warn_crossings(mission, loaded)
        if islands == 1 and sys.stderr.isatty():
            callback, stop = _progress_callback(max_generations, stall_generations)
        result = solve_mission(
            loaded, islands=islands, in_process=in_process, seed=seed, strategies=chosen,
            max_generations=max_generations, stall_generations=stall_generations, archive=archive,
            epsilon=parse_epsilon(epsilon, OBJECTIVES) if epsilon else None, archive_max_plans=archive_max_plans,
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
    rule = _constraint_rule(summary)
    if not len(result.batch):
        least = "0 violations each"
    elif rule is ConstraintRule.CV:
        least = f"cv {float(result.batch.cv.min()):.3g} each"
    else:
        least = f"{int(result.batch.violations.min())} violations each"
    seeded = f" ({_seeding(summary)[2:]})" if "seeding" in summary else ""
    return (f"no valid plan found in {summary['generations']} generations{seeded}; wrote the {len(result.batch)} "
            f"least-violating plans ({least}) with their violations to {out}"
            f"{_breaks(result, crossings or []) if len(result.batch) else ''}"
            + _least_violating(result, rule))


def _constraint_rule(summary: dict[str, object]) -> ConstraintRule:
    """The run's ranking of invalid plans, as summary.json's settings say (absent: count)."""
    settings = summary.get("settings")
    return ConstraintRule(settings.get("constraints", "count") if isinstance(settings, dict) else "count")


def _least_violating(result: SolveResult, rule: ConstraintRule) -> str:
    """The instances of the front's least-violating plan by the run's rule (count: the fewest
    violations, then the least cv; cv: the least cv, then the fewest), one per line."""
    batch = result.batch
    if not len(batch):
        return ""
    keys = (batch.violations, batch.cv) if rule is ConstraintRule.CV else (batch.cv, batch.violations)
    best = int(np.lexsort(keys)[0])  # the last key sorts first
    flown = result.fitness.timeline(batch.genomes, best)["violations"]
    assert isinstance(flown, dict)
    lines = [f"\nfront.json plan {best} (cv {flown['cv']:.3g}) breaks:"]
    lines += [f"  {i['family']}: {i['message']}" for i in flown["instances"]]
    return "\n".join(lines)
