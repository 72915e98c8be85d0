"""Command-line options bounded by `common/search/bounds.py`: the same bounds as the API, the
settings objects and the wire, checked while the command line is parsed (exit 2, before any
island starts or the mission is read)."""
from __future__ import annotations

from collections.abc import Callable

import typer

from common.search.bounds import BOUNDS

__all__ = ["bounded"]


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
