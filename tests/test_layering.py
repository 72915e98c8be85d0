"""The layering README describes, read from every import statement of the package tree (at
the top of a module, inside functions and under TYPE_CHECKING alike):

- `common` imports neither `island`, `coordinator` nor `wrnsga` (nor typer: it is pure);
- `island` and `coordinator` do not import each other;
- only `common/bus` imports zenoh.
"""
from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("common", "island", "coordinator", "wrnsga", "missions")


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, root: Path = ROOT) -> Iterator[tuple[int, str]]:
    """(line, module) for every module `path` imports, relative imports made absolute."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = _module_name(path, root).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                yield node.lineno, ".".join([*base, *([node.module] if node.module else [])])
            elif node.module:
                yield node.lineno, node.module


def _sources(root: Path = ROOT) -> list[Path]:
    return sorted(p for package in PACKAGES for p in (root / package).rglob("*.py"))


def _top(module: str) -> str:
    return module.split(".")[0]


def layering_breaches(root: Path = ROOT) -> list[str]:
    """Every import that breaks one of the rules above, as 'path:line imports module'."""
    breaches = []
    for path in _sources(root):
        where = path.relative_to(root)
        layer = where.parts[0]
        for line, module in imported_modules(path, root):
            top = _top(module)
            forbidden = (
                (layer == "common" and top in ("island", "coordinator", "wrnsga", "typer"))
                or (layer == "island" and top == "coordinator")
                or (layer == "coordinator" and top == "island")
                or (top == "zenoh" and where.parts[:2] != ("common", "bus"))
            )
            if forbidden:
                breaches.append(f"{where}:{line} imports {module}")
    return breaches


def test_the_package_tree_keeps_its_layers() -> None:
    assert layering_breaches() == []


def test_the_sources_are_found() -> None:
    """The rules above read real files (a wrong root would find nothing and pass)."""
    names = {str(p.relative_to(ROOT)) for p in _sources()}
    assert {"common/bus/session.py", "island/worker.py", "coordinator/service.py", "wrnsga/cli.py"} <= names


@pytest.mark.parametrize(("path", "source", "breach"), [
    ("common/search/bad.py", "from island.engine import Engine\n", "common/search/bad.py:1 imports island.engine"),
    ("common/search/bad.py", "def f():\n    import wrnsga\n", "common/search/bad.py:2 imports wrnsga"),
    ("island/bad.py", "from coordinator.state import StopRule\n", "island/bad.py:1 imports coordinator.state"),
    ("coordinator/bad.py", "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import island.worker\n",
     "coordinator/bad.py:3 imports island.worker"),
    ("island/bad.py", "import zenoh\n", "island/bad.py:1 imports zenoh"),
    ("common/files/bad.py", "from zenoh import Session\n", "common/files/bad.py:1 imports zenoh"),
    ("common/bus/bad.py", "from . import wire\nimport typer\n", "common/bus/bad.py:2 imports typer"),
])
def test_each_rule_catches_its_breach(tmp_path: Path, path: str, source: str, breach: str) -> None:
    """A planted import of each kind is reported, at its line (in a copy of the layout)."""
    for package in PACKAGES:
        (tmp_path / package).mkdir()
    target = tmp_path / path
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(source)
    assert layering_breaches(tmp_path) == [breach]


def test_zenoh_is_allowed_in_common_bus(tmp_path: Path) -> None:
    for package in PACKAGES:
        (tmp_path / package).mkdir()
    (tmp_path / "common" / "bus").mkdir()
    (tmp_path / "common" / "bus" / "session.py").write_text("import zenoh\n")
    assert layering_breaches(tmp_path) == []
