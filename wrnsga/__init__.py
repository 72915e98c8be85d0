"""wrnsga: many-objective mission planning for UAV swarms (WRNSGA-II as an island model over Zenoh).

The Python API (`wrnsga/api.py`):

    import wrnsga
    mission = wrnsga.load_mission("missions/dataset-01.json")
    result = wrnsga.solve(mission, seed=1, max_generations=20)
    print(len(result.front), result.summary["hypervolume"])

The `wrnsga` command line (`wrnsga/cli.py`) is a thin layer over the same functions. Names are
imported on first use, so that `wrnsga --help` does not load the solver.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["Front", "SolveResult", "evaluate", "load_mission", "solve"]

if TYPE_CHECKING:
    from .api import Front, SolveResult, evaluate, load_mission, solve


def __getattr__(name: str) -> object:
    if name in __all__:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
