"""What `solve` and `coordinator` say about a mission before they search it: the tasks no plan
can fly outside the no-fly zones (a warning: the run goes on, every plan breaking `path`)."""
from __future__ import annotations

from pathlib import Path

import typer

from common.errors import Problem
from common.mission.model import Mission

__all__ = ["warn_crossings"]


def warn_crossings(source: Path, mission: Mission) -> list[Problem]:
    """Warn on stderr of each task of `mission` (read from `source`) that crosses a no-fly
    zone whatever the plan (`crossing_problems`); returns those problems."""
    from common.files.mission_file import crossing_problems

    problems = crossing_problems(mission)
    for problem in problems:
        typer.echo(f"warning: {source}: {problem}; every plan will break `path`", err=True)
    return problems
