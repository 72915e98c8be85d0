"""The one `wrnsga` command: a thin Typer layer over plain functions (CONTRIBUTING.md, "Code").

Each sub-command lives in its own module under `wrnsga/commands/` and registers itself on
`app` when imported. The modules are imported lazily: `wrnsga --help` lists the commands from
`COMMANDS` below without importing any of them (nor numba, scipy, matplotlib...), and
`wrnsga solve ...` imports only `wrnsga/commands/solve.py`.
"""
from __future__ import annotations

import importlib
import logging
from importlib.metadata import PackageNotFoundError, version

import typer
from typer.core import TyperCommand, TyperGroup, TyperOption

__all__ = ["COMMANDS", "app"]

#: Every command: its module under wrnsga/commands/ and the first paragraph of its help, as
#: `wrnsga --help` lists it (tests/cli/test_cli_lazy.py checks both against the modules).
COMMANDS: dict[str, tuple[str, str]] = {
    "validate": ("validate", "Check a mission file: print its summary and warnings (exit 0) or every problem (exit 2);\n"
                 "with --feasibility, whether any plan can be valid (exit 0, 3 or 4)."),
    "evaluate": ("evaluate", "Check PLAN against every constraint of MISSION and print its objectives and timeline as JSON."),
    "generate": ("generate", "Generate a `wrnsga-mission/1` dataset and its known valid plan: same inputs, same bytes."),
    "solve": ("solve", "Search MISSION for non-dominated plans with WRNSGA-II and write them to --out."),
    "coordinator": ("coordinator", "Publish MISSION, hand out strategy mixes, merge the islands' fronts, stop by the rule, write --out."),
    "island": ("island", "Join a run, search until the coordinator says stop, stream the front."),
    "pick": ("pick", "Suggest the k non-dominated plans that best fit a preference, each explained in one line."),
    "export": ("export", "Export one plan of a front: GeoJSON routes, QGroundControl plans, WPL waypoint files\n"
               "and KML; at least one of --geojson, --qgc, --waypoints, --kml."),
    "plot": ("plot", "Parallel coordinates, RadViz, map, Gantt chart and convergence curves of a run (and the\n"
             "islands' strategy mixes over generations, mixes.png, for an adaptive run)."),
    "report": ("report", "One self-contained HTML page: parallel coordinates with brushing, the picks per profile,\n"
               "a chosen plan's map and Gantt chart, and the convergence curves. Opens offline."),
    "experiment": ("experiment", "The paper's study: NUS, DUS, DGS with four strategies each, then the best combination."),
    "mission": ("mission", "Missions from GIS files (GeoJSON features, fleet file, GeoTIFF DEM) and back; see docs/GIS.md."),
}


class _LazyGroup(TyperGroup):
    """Lists `COMMANDS` from the table; imports a command's module when it is looked up for
    anything but the listing (running it, its own --help, a test's make_context)."""

    _listing = False

    def list_commands(self, ctx: typer.Context) -> list[str]:  # type: ignore[override]
        return list(COMMANDS)

    def get_command(self, ctx: typer.Context, cmd_name: str) -> TyperCommand | TyperGroup | None:  # type: ignore[override]
        if cmd_name not in self.commands and cmd_name in COMMANDS:
            if self._listing:
                return TyperCommand(cmd_name, help=COMMANDS[cmd_name][1])
            importlib.import_module(f"{__package__}.commands.{COMMANDS[cmd_name][0]}")
            # The module registered its command on `app`: build it as Typer would have.
            loaded = typer.main.get_command(app)
            assert isinstance(loaded, TyperGroup)
            self.commands[cmd_name] = loaded.commands[cmd_name]
        return self.commands.get(cmd_name)  # type: ignore[return-value]

    def format_help(self, ctx: typer.Context, formatter: object) -> None:  # type: ignore[override]
        self._listing = True
        try:
            super().format_help(ctx, formatter)  # type: ignore[arg-type]
        finally:
            self._listing = False


def _without_flag_values() -> None:
    """Typer 0.29's help prints a flag as taking a value (`--sync <bool>`, `--help <bool>`):
    a flag's type column is left empty here, as click prints it."""
    shown = TyperOption.display_type_rich

    def display_type_rich(self: TyperOption, ctx: typer.Context) -> str | None:
        return None if self.is_flag else shown(self, ctx)

    TyperOption.display_type_rich = display_type_rich  # type: ignore[method-assign,assignment]


_without_flag_values()

app = typer.Typer(
    name="wrnsga",
    cls=_LazyGroup,
    help="Many-objective mission planning for UAV swarms (WRNSGA-II over Zenoh).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _package_version() -> str:
    try:
        return version("wrnsga")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "unknown"


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"wrnsga {_package_version()}")
        raise typer.Exit()


@app.callback()
def main(
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Log every notable event to stderr."),
    show_version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                      help="Print the version and exit."),
) -> None:
    logging.basicConfig(
        level=logging.INFO if verbose else logging.WARNING,
        format="%(asctime)s %(levelname)s %(name)s %(message)s",
    )
