"""Command-line options shared by `solve`, `coordinator` and `island`: their bounds (from
`common/search/bounds.py`: the same bounds as the API, the settings objects and the wire,
checked while the command line is parsed, exit 2, before any island starts or the mission is
read) and their help texts, each written once."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import typer

from common.search.bounds import BOUNDS

__all__ = ["bounded", "OptionText", "OPTION_TEXTS", "help_for", "override_help"]


def bounded(name: str) -> dict[str, Callable[[object], object]]:
    """`typer.Option(**bounded("max_generations"), ...)`: refuses a value outside the setting's
    bound, naming the option (click does) and the bound: "Invalid value for
    '--max-generations': must be an integer in [1, 100000000], got 0"."""
    bound = BOUNDS[name]

    def check(value: object) -> object:
        if value is not None and not bound.holds(value):
            raise typer.BadParameter(f"must be {bound.describe()}, got {value!r}")
        return value

    return {"callback": check}


@dataclass(frozen=True, slots=True)
class OptionText:
    """The help of one shared option. `text` may name the command's stall option as `{stall}`
    (`solve --stall-generations`, `coordinator --stall-rounds`); `what` names the setting in an
    island's override ("Override the coordinator's <what>. <text>"), or `override` is that
    help whole when the island's side of the setting reads differently."""

    text: str
    what: str = ""
    override: str = ""


OPTION_TEXTS: dict[str, OptionText] = {
    "max_generations": OptionText("Stop after this many generations (island model: each island)."),
    "population_size": OptionText("mu: plans kept per generation."),
    "offspring_size": OptionText("lambda: children per generation."),
    "mutation_rate": OptionText("Per-gene mutation probability."),
    "constraints": OptionText(
        "How invalid plans rank against each other: count (the paper's rule: fewer violations first) or cv "
        "(Deb's rule: the least total violation, amounts over the mission's scales; docs/MODEL.md section 5).",
        what="ranking of invalid plans"),
    "restart_after": OptionText(
        "While no valid plan exists, restart after this many generations without a better best: keep the "
        "best tenth of the population and redraw the rest (0: never).",
        what="restart setting"),
    "cp_seed_s": OptionText(
        "Deterministic seconds of CP-SAT: a check, before the search, that some plan can be valid (an "
        "impossible mission stops here, exit 3, naming the constraints in conflict), then seed plans for "
        "generation 0 when its random plans are all invalid (each island its own, with its own seed; the "
        "seed gets this per 16 tasks of the mission). 0: off, the paper's random start.",
        override="Override the coordinator's CP-SAT seeding budget (deterministic s; 0: off)."),
    "archive": OptionText(
        "epsilon: at most one plan per box of --epsilon, progress = a new box (default); full: every "
        "non-dominated plan, the paper's rule."),
    "epsilon": OptionText(
        "Box sizes of the epsilon archive, e.g. makespan_s=300,fuel_kg=20 (names as in front.csv; others "
        "keep the mission's defaults, written to summary.json)."),
    "archive_max_plans": OptionText(
        "The epsilon archive (island model: every island's and the global one) doubles every box size "
        "whenever it holds more plans than this (0: never; summary.json lists each widening).",
        override="Override the coordinator's cap on this island's epsilon archive (0: never widen)."),
    "migration_interval": OptionText("Generations between migrations.", what="migration interval"),
    "migrants": OptionText("Best plans sent to each neighbour per migration.", what="number of migrants"),
    "topology": OptionText("Migration topology: who sends migrants to whom.", what="topology"),
    "report_interval": OptionText(
        "Generations between an island's report ticks (at a tick it reports only if its front changed, else "
        "a heartbeat every 5th): larger means fewer messages for the coordinator of many islands, and "
        "{stall} counts ticks of as many generations; ignored with --sync."),
    "sync": OptionText(
        "Reproducible mode: islands migrate and report at fixed epochs, migrants and fronts are used in slot "
        "order (same seed and islands, same front; {stall} counts epochs)."),
    "sync_timeout_s": OptionText(
        "With --sync: seconds an epoch waits for a lost or slow island before the run goes on, no longer "
        "reproducible."),
    "mixes": OptionText(
        "fixed: each island keeps its slot's mix; adaptive: every --adapt-every rounds (--sync: epochs) the "
        "least-credited island switches to a mix drawn by credit (summary.json's mix_history)."),
    "adapt_every": OptionText("With --mixes adaptive: rounds (--sync: epochs) between switches."),
}


def help_for(name: str, *, before: str = "", after: str = "", stall: str = "") -> str:
    """The help of shared option `name`, with the command's own words `before` and `after` it
    and its stall option for `{stall}`."""
    text = OPTION_TEXTS[name].text
    if "{stall}" in text:
        if not stall:
            raise ValueError(f"the help of {name} names the stall option: give stall=")
        text = text.replace("{stall}", stall)
    return f"{before}{text}{after}"


def override_help(name: str) -> str:
    """The help of an island's override of the coordinator's setting `name`."""
    entry = OPTION_TEXTS[name]
    if entry.override:
        return entry.override
    if not entry.what:
        raise ValueError(f"{name} has no override help")
    return f"Override the coordinator's {entry.what}. {entry.text}"
