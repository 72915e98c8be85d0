"""No docstring, comment or document of the repository cites a `.md` file that is not in it: a
clone is self-contained (it once cited the shared Zenoh and conventions notes, which lived
outside it; docs/ZENOH.md and CONTRIBUTING.md hold what the code relies on from them).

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
    """'path:line cites <file>' for every `.md` citation that names no file of the repository."""
    files = _text_files(root)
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


# The synthetic trees below name files that exist only in a tmp dir: their names are spelled
# through MD, so that this file cites nothing itself and is checked like every other.
MD = ".md"


@pytest.mark.parametrize(("files", "expected"), [
    ({"island/worker.py": f"# Subscribers first (ZENOH{MD}).\n"}, [f"island/worker.py:1 cites ZENOH{MD}"]),
    ({"common/arrays.py": f'"""Read-only (CONVENTIONS{MD})."""\n'}, [f"common/arrays.py:1 cites CONVENTIONS{MD}"]),
    ({"README.md": f"See [the guide](docs/GUIDE{MD}).\n", f"GUIDE{MD}": "x"}, [f"README.md:1 cites docs/GUIDE{MD}"]),
    ({f"docs/A{MD}": f"[b](B{MD}) and [c](../C{MD})\n", f"docs/B{MD}": "", f"C{MD}": ""}, []),
    ({"wrnsga/x.py": "# writes DIR/tables.md, see docs/MODEL.md\n", f"results/tables{MD}": "", "docs/MODEL.md": ""}, []),
    ({"wrnsga/x.py": f"# https://example.org/guide/NOWHERE{MD} is a link, not ours\n"}, []),
])
def test_the_check_finds_what_is_missing(tmp_path: Path, files: dict[str, str], expected: list[str]) -> None:
    """Synthetic trees: a citation of a file outside is found at its line; relative, root,
    bare and placeholder citations of files inside pass; a web address is not a citation."""
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    assert unresolved_citations(tmp_path) == expected
