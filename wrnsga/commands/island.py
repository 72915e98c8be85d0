"""`wrnsga island --connect tcp/HOST:7447 [--run-id ID]`: join a run from any machine and search
with the strategy mix the coordinator hands out (docs/PROTOCOL.md)."""
from __future__ import annotations

import threading
from pathlib import Path
from typing import Annotated

import typer

from wrnsga.options import bounded, override_help
from common.bus.keys import check_id
from common.bus.wire import TopologyKind
from common.bus.zenoh_config import Mode, ZenohSettings, is_loopback_endpoint
from common.search.survival import ConstraintRule
from wrnsga.cli import app

__all__ = ["island"]

EXIT_NO_RUN = 1
EXIT_INVALID_INPUT = 2


@app.command()
def island(
    connect: Annotated[list[str] | None, typer.Option("--connect", help="The coordinator's (or a router's) endpoint (repeatable).")] = None,
    run_id: Annotated[str | None, typer.Option(help="Run to join; not needed with one run on the network.")] = None,
    island_id: Annotated[str | None, typer.Option(help="This island's id (default: host-pid-random).")] = None,
    listen: Annotated[list[str] | None, typer.Option("--listen", help="Endpoint for other islands to reach this one (default: tcp/<loopback or 0.0.0.0>:0).")] = None,
    mode: Annotated[Mode, typer.Option(help="Zenoh mode: peer (mesh with other islands) or client (through a router).")] = Mode.PEER,
    zenoh_config: Annotated[Path | None, typer.Option(help="A whole Zenoh JSON5 config (deploy/); --connect/--listen override its endpoints.")] = None,
    migration_interval: Annotated[int | None, typer.Option(**bounded("migration_interval"), help=override_help("migration_interval"))] = None,
    migrants: Annotated[int | None, typer.Option(**bounded("migrants"), help=override_help("migrants"))] = None,
    topology: Annotated[TopologyKind | None, typer.Option(help=override_help("topology"))] = None,
    coordinator_timeout: Annotated[float | None, typer.Option(**bounded("coordinator_timeout_s"), help="Stop when the coordinator is gone this many seconds.")] = None,
    join_timeout: Annotated[float, typer.Option(**bounded("join_timeout_s"), help="Give up when no run answers within this many seconds.")] = 60.0,
    constraints: Annotated[ConstraintRule | None, typer.Option(help=override_help("constraints"))] = None,
    restart_after: Annotated[int | None, typer.Option(**bounded("restart_after"), help=override_help("restart_after"))] = None,
    threads: Annotated[int | None, typer.Option(**bounded("threads"), help="Plans scored side by side (default: the cores this process may use); the front does not depend on it.")] = None,
    cp_seed_s: Annotated[float | None, typer.Option(**bounded("cp_seed_s"), help=override_help("cp_seed_s"))] = None,
    archive_max_plans: Annotated[int | None, typer.Option(
        **bounded("archive_max_plans"), help=override_help("archive_max_plans"))] = None,
) -> None:
    """Join a run, search until the coordinator says stop, stream the front."""
    from island.worker import IslandError, IslandOptions, IslandOverrides, IslandWorker
    from common.lifecycle import stop_on_signals

    endpoints = tuple(connect or [])
    if not endpoints and zenoh_config is None:
        typer.echo("error: give --connect tcp/HOST:7447 (or a --zenoh-config with connect endpoints)", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT)
    if listen:
        listen_on = tuple(listen)
    elif mode is Mode.CLIENT:
        listen_on = ()
    else:
        loopback = bool(endpoints) and all(is_loopback_endpoint(e) for e in endpoints)
        listen_on = ("tcp/127.0.0.1:0",) if loopback else ("tcp/0.0.0.0:0",)
    try:
        options = IslandOptions(
            zenoh=ZenohSettings(mode=mode, listen=listen_on, connect=endpoints),
            zenoh_config=zenoh_config.read_text() if zenoh_config else None,
            run_id=check_id(run_id, "run id") if run_id else None,
            island_id=check_id(island_id, "island id") if island_id else None,
            join_timeout_s=join_timeout,
            overrides=IslandOverrides(migration_interval, migrants, topology, coordinator_timeout,
                                      None if constraints is None else constraints.value, restart_after, cp_seed_s,
                                      archive_max_plans),
            threads=threads,
        )
    except (ValueError, OSError) as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(EXIT_INVALID_INPUT) from None
    stop = threading.Event()
    worker = IslandWorker(options, stop)
    try:
        with stop_on_signals(stop):
            result = worker.run()
    except IslandError as error:
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(EXIT_NO_RUN) from None
    p = result.progress
    typer.echo(f"island {result.island} of run {result.run} ({result.mix}): {result.status.value} ({result.reason}) "
               f"after {p.generation + 1} generations, {p.evaluations} evaluations, front {p.front_size}, "
               f"migrants sent {p.migrants_sent} received {p.migrants_received}")
