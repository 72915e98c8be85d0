"""The project's exceptions: one base, one subclass per kind of bad input."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Problem", "SourcedProblem", "WrnsgaError", "MissionError", "MissionBuildError", "PlanError", "ProtocolError",
           "InfeasibleMissionError"]


@dataclass(frozen=True, slots=True)
class Problem:
    """One thing wrong with an input file, located by its JSON path (`tasks[3].zone`)."""

    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


@dataclass(frozen=True, slots=True)
class SourcedProblem:
    """A problem in one of several input files: the file, then the JSON path inside it."""

    source: str
    problem: Problem

    def __str__(self) -> str:
        return f"{self.source}: {self.problem}"


class WrnsgaError(Exception):
    """Base of every error this project raises on purpose."""


class _FileError(WrnsgaError):
    kind = "file"

    def __init__(self, source: str, problems: list[Problem]) -> None:
        self.source = source
        self.problems = list(problems)
        lines = "\n".join(f"  {p}" for p in self.problems)
        super().__init__(f"{source}: {len(self.problems)} problem(s) in the {self.kind} file\n{lines}")


class MissionError(_FileError):
    """A mission file that breaks `wrnsga-mission/1`: nothing of it was loaded."""

    kind = "mission"


class MissionBuildError(WrnsgaError):
    """GIS inputs (features, fleet, DEM) that make no mission: every problem names its file."""

    def __init__(self, problems: list[SourcedProblem], warnings: list[SourcedProblem] | None = None) -> None:
        self.problems = list(problems)
        self.warnings = list(warnings or [])
        lines = "\n".join(f"  {p}" for p in self.problems)
        super().__init__(f"{len(self.problems)} problem(s) in the GIS input\n{lines}")


class PlanError(_FileError):
    """A plan file that breaks `wrnsga-plan/1` or names ids the mission lacks."""

    kind = "plan"


class ProtocolError(WrnsgaError):
    """A message on the bus that is not what the wire format promises."""

    def __init__(self, reason: str, detail: str = "") -> None:
        self.reason = reason
        super().__init__(f"{reason}: {detail}" if detail else reason)


class InfeasibleMissionError(WrnsgaError):
    """A well-formed mission that no plan can satisfy: CP-SAT proved the relaxed core of its
    constraints infeasible (`common.feasibility`). `conflicts` names constraints that cannot
    hold together."""

    def __init__(self, source: str, conflicts: list[str]) -> None:
        self.source = source
        self.conflicts = list(conflicts)
        lines = "\n".join(f"  {c}" for c in self.conflicts)
        super().__init__(f"{source}: infeasible: no plan can be valid; these constraints cannot hold together:\n{lines}")
