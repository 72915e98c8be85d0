"""No docstring, comment or document of the repository cites a `.md` file that is not in it: a
clone is self-contained (it once cited ZENOH.md and CONVENTIONS.md, which lived outside).

A citation resolves when the path exists relative to the citing file or to the repository root;
a bare name (`MODEL.md`) or a placeholder folder (`DIR/tables.md`) when a file of that name is
in the repository.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIPPED_DIRS = {".git", ".venv", "__pycache__", ".ruff_cache", ".mypy_cache", ".pytest_cache", "node_modules"}
TEXT_SUFFIXES = {".py", ".md", ".toml", ".json5", ".service", ".sh", ".txt", ".cfg", ".yml", ".yaml", ".html", ".js"}
CITATION = re.compile(r"(?<![\w/.\-])((?:\.\./|[\w.\-]+/)*[\w\-][\w.\-]*\.md)\b")
PLACEHOLDER = re.compile(r"^[A-Z][A-Z_]*$")


def _text_files(root: Path) -> list[Path]:
    files = []
    for path in root.rglob("*"):
        parts = path.relative_to(root).parts
        if any(part in SKIPPED_DIRS or part.endswith(".egg-info") for part in parts):
            continue
        if path.is_file() and (path.suffix in TEXT_SUFFIXES or path.relative_to(root) == Path(".ci/run")):
            files.append(path)
    return sorted(files)


def unresolved_citations(root: Path = ROOT) -> list[str]:
    """'path:line cites NAME.md' for every citation that names no file of the repository."""
    # This file's own synthetic trees (below) name files that exist only in a tmp dir.
    files = [p for p in _text_files(root) if p != Path(__file__).resolve()]
    names = {p.name for p in root.rglob("*.md") if not (set(p.relative_to(root).parts) & SKIPPED_DIRS)}
    missing = []
    for path in files:
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            for cited in CITATION.findall(line):
                target = Path(cited)
                if (path.parent / target).exists() or (root / target).exists():
                    continue
                folders = target.parts[:-1]
                if target.name in names and all(PLACEHOLDER.match(folder) for folder in folders):
                    continue
                missing.append(f"{path.relative_to(root)}:{number} cites {cited}")
    return missing


def test_every_cited_md_file_is_in_the_repository() -> None:
    assert unresolved_citations() == []


def test_the_docs_the_code_relies_on_are_here() -> None:
    for name in ("docs/ZENOH.md", "CONTRIBUTING.md", "CHANGELOG.md", "README.md"):
        assert (ROOT / name).is_file(), name


@pytest.mark.parametrize(("files", "expected"), [
    ({"island/worker.py": "# Subscribers first (ZENOH.md).\n"}, ["island/worker.py:1 cites ZENOH.md"]),
    ({"common/arrays.py": '"""Read-only (CONVENTIONS.md)."""\n'}, ["common/arrays.py:1 cites CONVENTIONS.md"]),
    ({"README.md": "See [the guide](docs/GUIDE.md).\n", "GUIDE.md": "x"}, ["README.md:1 cites docs/GUIDE.md"]),
    ({"docs/A.md": "[b](B.md) and [c](../C.md)\n", "docs/B.md": "", "C.md": ""}, []),
    ({"wrnsga/x.py": "# writes DIR/tables.md, see docs/MODEL.md\n", "results/tables.md": "", "docs/MODEL.md": ""}, []),
    ({"wrnsga/x.py": "# https://example.org/guide/NOWHERE.md is a link, not ours\n"}, []),
])
def test_the_check_finds_what_is_missing(tmp_path: Path, files: dict[str, str], expected: list[str]) -> None:
    """Synthetic trees: a citation of a file outside is found at its line; relative, root,
    bare and placeholder citations of files inside pass; a web address is not a citation."""
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    assert unresolved_citations(tmp_path) == expected
