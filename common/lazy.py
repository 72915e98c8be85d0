"""Lazy package re-exports (PEP 562): a package names its submodules, and a name such as
`common.search.StrategyMix` imports the submodule that defines it on first use. Importing one
module of a package (`common.search.bounds`) so no longer imports all of its siblings, numba
and scipy with them: `wrnsga --help` and a refused option stay well under a second."""
from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable, Sequence

__all__ = ["reexport"]


def reexport(package: str, submodules: Sequence[str]) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The `__getattr__` and `__dir__` of `package`, re-exporting each submodule's `__all__`
    (the first submodule that names it wins, as the star imports did)."""

    def public(module_name: str) -> list[str]:
        return list(getattr(importlib.import_module(f"{package}.{module_name}"), "__all__", []))

    def getattr_(name: str) -> object:
        if name.startswith("__"):
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        if importlib.util.find_spec(f"{package}.{name}") is not None:
            # A submodule (`from common.fitness import kernel`): import it alone.
            return importlib.import_module(f"{package}.{name}")
        for module_name in submodules:
            if name in public(module_name):
                return getattr(importlib.import_module(f"{package}.{module_name}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def dir_() -> list[str]:
        return sorted({name for module_name in submodules for name in public(module_name)})

    return getattr_, dir_
