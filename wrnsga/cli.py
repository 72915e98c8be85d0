"""The one `wrnsga` command: a thin Typer layer over plain functions (CONVENTIONS.md, Code).

Each sub-command lives in its own module under `wrnsga/commands/` and registers itself here.
"""
from __future__ import annotations

import logging

import typer

app = typer.Typer(
    name="wrnsga",
    help="Many-objective mission planning for UAV swarms (WRNSGA-II over Zenoh).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def main(
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Log every notable event to stderr."),
) -> None:
    logging.basicConfig(
        level=logging.INFO if verbose else logging.WARNING,
        format="%(asctime)s %(levelname)s %(name)s %(message)s",
    )


# Each module under wrnsga/commands/ adds its command(s) to `app` when imported.
COMMAND_MODULES = (
    "validate", "evaluate", "generate", "solve", "coordinator", "island", "pick", "export", "plot", "report",
    "experiment", "mission",
)


def _register() -> None:
    import importlib

    for name in COMMAND_MODULES:
        importlib.import_module(f"{__package__}.commands.{name}")


_register()
