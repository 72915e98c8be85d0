"""`wrnsga coordinator MISSION --listen tcp/0.0.0.0:7447 --islands N --out DIR`: coordinate a run
of islands started elsewhere with `wrnsga island --connect tcp/HOST:7447` (docs/PROTOCOL.md)."""
from __future__ import annotations

import threading
from pathlib import Path
from typing import Annotated

import typer

from wrnsga.options import bounded
from common.errors import MissionError, ProtocolError
from common.bus.keys import check_id, new_run_id
from common.search.plan_archive import ArchiveKind, parse_epsilon
from common.search.strategies import StrategyMix
from common.bus.wire import DEFAULT_ADAPT_EVERY, DEFAULT_CP_SEED_S, DEFAULT_SYNC_TIMEOUT_S, MixMode, RunSettings, TopologyKind
from common.bus.zenoh_config import Mode, ZenohSettings
from common.search.survival import ConstraintRule
from wrnsga.cli import app
from wrnsga.commands.search_options import CONSTRAINTS_HELP, RESTART_AFTER_HELP

__all__ = ["coordinator"]

EXIT_INVALID_INPUT = 2
DEFAULT_ISLANDS = 2
DEFAULT_STALL_ROUNDS = 10
DEFAULT_GRACE_S = 60.0


def _given_or_kept(given: object, kept: dict[str, object], key: str, default: object) -> object:
    """An option as given on the command line, else as the resumed checkpoint kept it, else its default."""
    if given is not None:
        return given
    value = kept.get(key)
    return default if value is None else value


def _resolutions(mission: Path, archive: ArchiveKind, epsilon: str | None) -> tuple[float, ...] | None:
    """--epsilon as seven resolutions (the mission's defaults for those not named), or None
    when not given (the coordinator then uses the defaults)."""
    if not epsilon:
        return None
    if archive is not ArchiveKind.EPSILON:
        raise ValueError("--epsilon needs --archive epsilon")
    from common.fitness.evaluator import OBJECTIVES, Fitness
    from common.fitness.scales import archive_spec_with
    from common.files.mission_file import load_mission

    overrides = parse_epsilon(epsilon, OBJECTIVES)
    return archive_spec_with(Fitness.of(load_mission(mission)), archive, overrides).epsilon


@app.command()
def coordinator(
    mission: Annotated[Path, typer.Argument(help="Mission file (wrnsga-mission/1).")],
    out: Annotated[Path | None, typer.Option("--out", help="Directory for front.json, front.csv, summary.json and checkpoint.msgpack (default: the --resume directory).")] = None,
    listen: Annotated[list[str] | None, typer.Option("--listen", help="Zenoh endpoint to listen on (repeatable).")] = None,
    connect: Annotated[list[str] | None, typer.Option("--connect", help="Zenoh endpoint to connect to, e.g. a router.")] = None,
    islands: Annotated[int | None, typer.Option(**bounded("islands"), help="Islands to wait for before the stopping rule starts [2; on --resume: as checkpointed].")] = None,
    seed: Annotated[int, typer.Option(help="Run seed: island seeds derive from it and their slot.")] = 0,
    max_generations: Annotated[int, typer.Option(**bounded("max_generations"), help="Each island stops after this many generations.")] = 1000,
    run_id: Annotated[str | None, typer.Option(help="Run id (namespace wrnsga/<run>/); random if not given.")] = None,
    mix: Annotated[str | None, typer.Option(help="One mix nus,dus,dgs for every island (default: distinct mixes; on --resume: as checkpointed).")] = None,
    migration_interval: Annotated[int, typer.Option(**bounded("migration_interval"), help="Generations between migrations.")] = 5,
    migrants: Annotated[int, typer.Option(**bounded("migrants"), help="Best plans sent to each neighbour per migration.")] = 3,
    report_interval: Annotated[int, typer.Option(**bounded("report_interval"), help="Generations between an island's report ticks (at a tick it reports only if its front changed, else a heartbeat every 5th): larger means fewer messages for the coordinator of many islands, and --stall-rounds counts ticks of as many generations; ignored with --sync.")] = 1,
    topology: Annotated[TopologyKind, typer.Option(help="Migration topology.")] = TopologyKind.RING,
    sync: Annotated[bool, typer.Option("--sync/--no-sync", help="Reproducible mode: islands migrate and report at fixed epochs, migrants and fronts are used in slot order (same seed and islands, same front; --stall-rounds counts epochs). Islands learn it from the run settings.")] = False,
    sync_timeout: Annotated[float, typer.Option(**bounded("sync_timeout_s"), help="With --sync: seconds an epoch waits for a lost or slow island before the run goes on, no longer reproducible.")] = DEFAULT_SYNC_TIMEOUT_S,
    mixes: Annotated[MixMode, typer.Option(help="fixed: each island keeps its slot's mix; adaptive: every --adapt-every rounds (--sync: epochs) the least-credited island switches to a mix drawn by credit.")] = MixMode.FIXED,
    adapt_every: Annotated[int, typer.Option(**bounded("adapt_every"), help="With --mixes adaptive: rounds (--sync: epochs) between switches.")] = DEFAULT_ADAPT_EVERY,
    stall_rounds: Annotated[int | None, typer.Option(**bounded("stall_rounds"), help="Stop after this many rounds without progress of the global archive [10].")] = None,
    archive: Annotated[ArchiveKind, typer.Option(help="epsilon: at most one plan per box of --epsilon, progress = a new box (default); full: every non-dominated plan, the paper's rule. Islands use the same.")] = ArchiveKind.EPSILON,
    epsilon: Annotated[str | None, typer.Option(help="Box sizes of the epsilon archive, e.g. makespan_s=300,fuel_kg=20 (names as in front.csv; others: the mission's defaults).")] = None,
    time_limit: Annotated[float | None, typer.Option(**bounded("time_limit_s"), help="Stop after this many seconds of search (a resumed run counts the time before the crash).")] = None,
    grace: Annotated[float | None, typer.Option(**bounded("grace_s"), help="Start with the islands present after this many seconds [60].")] = None,
    population_size: Annotated[int, typer.Option(**bounded("population_size"), help="mu: plans kept per generation.")] = 30,
    offspring_size: Annotated[int, typer.Option(**bounded("offspring_size"), help="lambda: children per generation.")] = 300,
    mutation_rate: Annotated[float, typer.Option(**bounded("mutation_rate"), help="Per-gene mutation probability.")] = 0.1,
    constraints: Annotated[ConstraintRule, typer.Option(help=CONSTRAINTS_HELP + " Islands use the same.")] = ConstraintRule.COUNT,
    restart_after: Annotated[int, typer.Option(**bounded("restart_after"), help=RESTART_AFTER_HELP)] = 0,
    mode: Annotated[Mode, typer.Option(help="Zenoh mode of the coordinator.")] = Mode.PEER,
    zenoh_config: Annotated[Path | None, typer.Option(help="A whole Zenoh JSON5 config (deploy/); --listen/--connect override its endpoints.")] = None,
    resume: Annotated[Path | None, typer.Option(help="Continue the run checkpointed in this directory (same run id, settings, seed and stopping options unless given again; islands that kept running reconnect).")] = None,
    resume_if_present: Annotated[bool, typer.Option("--resume-if-present", help="Resume from --out if it holds a checkpoint, else start afresh (for service managers that restart on failure).")] = False,
    checkpoint_every: Annotated[int, typer.Option(**bounded("checkpoint_every"), help="Checkpoint every this many rounds (and whenever the global front changed, at most once a second).")] = 3,
    cp_seed_s: Annotated[float, typer.Option(**bounded("cp_seed_s"), help="Deterministic seconds of CP-SAT each island spends on seed plans for its generation 0 per 16 tasks of the mission, with its own seed (0: off, the paper's random start).")] = DEFAULT_CP_SEED_S,
) -> None:
    """Publish MISSION, hand out strategy mixes, merge the islands' fronts, stop by the rule, write --out.

    The run state is checkpointed atomically to OUT/checkpoint.msgpack; after a crash,
    `wrnsga coordinator MISSION --resume OUT --listen <same endpoint>` continues the same run."""
    from coordinator.checkpoint import CHECKPOINT_FILE, CheckpointError, read_checkpoint
    from coordinator.service import CoordinatorOptions
    from coordinator.state import StopRule
    from common.lifecycle import stop_on_signals
    from coordinator.run import coordinate

    try:
        if resume_if_present and resume is None:
            if out is None:
                raise ValueError("--resume-if-present needs --out DIR")
            if (out / CHECKPOINT_FILE).exists():
                resume = out
        checkpoint = read_checkpoint(resume) if resume is not None else None
        if checkpoint is not None:
            if run_id and run_id != checkpoint.run:
                raise ValueError(f"--run-id {run_id} differs from the checkpoint's run {checkpoint.run}")
            run = checkpoint.run
            seed = checkpoint.seed
        else:
            run = check_id(run_id, "run id") if run_id else new_run_id()
        if out is None:
            if resume is None:
                raise ValueError("give --out DIR (or --resume DIR)")
            out = resume
        kept = checkpoint.stop if checkpoint is not None else {}
        islands = int(_given_or_kept(islands, kept, "expected_islands", DEFAULT_ISLANDS))  # type: ignore[call-overload]
        stall_rounds = int(_given_or_kept(stall_rounds, kept, "stall_rounds", DEFAULT_STALL_ROUNDS))  # type: ignore[call-overload]
        grace = float(_given_or_kept(grace, kept, "grace_s", DEFAULT_GRACE_S))  # type: ignore[arg-type]
        time_limit = _given_or_kept(time_limit, kept, "time_limit_s", None)  # type: ignore[assignment]
        mix = _given_or_kept(mix, kept, "mix", None)  # type: ignore[assignment]
        one_mix = StrategyMix.parse(mix) if mix else None
        run_settings = RunSettings(
            population_size=population_size,
            offspring_size=offspring_size,
            mutation_rate=mutation_rate,
            max_generations=max_generations,
            archive=archive.value,
            epsilon=_resolutions(mission, archive, epsilon),
            migration_interval=migration_interval,
            migrants=migrants,
            report_interval=report_interval,
            topology=topology,
            sync=sync,
            sync_timeout_s=sync_timeout,
            mixes=mixes,
            adapt_every=adapt_every,
            constraints=constraints.value,
            restart_after=restart_after,
            cp_seed_s=cp_seed_s,
        ) if checkpoint is None else RunSettings.from_plain(checkpoint.settings, "checkpoint.settings")
        options = CoordinatorOptions(
            run_id=run,
            zenoh=ZenohSettings(mode=mode, listen=tuple(listen or ["tcp/0.0.0.0:7447"]), connect=tuple(connect or [])),
            zenoh_config=zenoh_config.read_text() if zenoh_config else None,
            settings=run_settings,
            seed=seed,
            mix=one_mix,
            rule=StopRule(expected_islands=islands, stall_rounds=stall_rounds,
                          time_limit_s=time_limit, grace_s=grace,
                          join_timeout_s=max(120.0, grace)),
            checkpoint_dir=out,
            checkpoint_every_rounds=checkpoint_every,
            resume=checkpoint,
        )
    except (ValueError, OSError, CheckpointError, ProtocolError, MissionError) as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None

    def announce(locators: list[str]) -> None:
        typer.echo(f"run {run}: waiting for {islands} islands on {', '.join(locators)}; "
                   f"start them with: wrnsga island --connect <endpoint> --run-id {run}", err=True)

    stop = threading.Event()
    try:
        with stop_on_signals(stop):
            outcome = coordinate(mission, out, options, stop, on_ready=announce)
    except (MissionError, CheckpointError) as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    result = outcome.result
    valid = int((result.front.violations == 0).sum()) if result.front is not None else 0
    lost = f"; lost reports {result.lost_reports}" if result.lost_reports else ""
    typer.echo(f"run {run}: {valid} non-dominated valid plans from {len(result.islands)} islands "
               f"({result.wall_time_s:.1f} s, stopped by {result.reason}{lost}); written to {out}")
