"""What the interactive report shows, collected from a run directory as plain data: the front's
objective table (front.csv's valid rows), the plans `wrnsga pick` proposes for each profile, the
flights of those plans (and of any plan asked for), the mission's map layers and the history.

Only the picked and asked-for plans get flights: a front of thousands of plans would otherwise
put megabytes of trajectories into the page, while the parallel coordinates need the objectives
alone (docs/REPORT.md, "Size").
"""
from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.errors import WrnsgaError
from common.fitness.evaluator import OBJECTIVES, Fitness
from common.fitness.trajectory import UavTrajectory
from common.reports.choice import ChoiceMethod, ChoiceProfile, Pick, pick_plans, profile_weights
from wrnsga.run_data import (
    MissionLayers,
    RunFront,
    cluster_labels,
    front_mission_path,
    mission_layers,
    plan_flights,
    read_history,
    read_run,
    zscores,
)

__all__ = [
    "PICKS_PER_PROFILE",
    "PICK_METHOD",
    "RunDirectoryError",
    "NothingToReportError",
    "ProfilePick",
    "PlanView",
    "ReportData",
    "check_run_dir",
    "profile_picks",
    "collect_report",
]

# `wrnsga pick`'s defaults (-k 3, --method asf): the page proposes exactly what `pick` does.
PICKS_PER_PROFILE = 3
PICK_METHOD = ChoiceMethod.ASF


class RunDirectoryError(WrnsgaError):
    """A run directory the report cannot be made from: a file missing or unreadable, or a plan
    index that is not in the front. The message says which file and what to do."""


class NothingToReportError(WrnsgaError):
    """A front without a valid plan: nothing to compare or to pick from."""


@dataclass(frozen=True, slots=True)
class ProfilePick:
    """One plan `pick` proposes: the profile, its rank there (1 = best) and the pick itself."""

    profile: ChoiceProfile
    rank: int
    pick: Pick

    @property
    def label(self) -> str:
        return f"{self.profile.value} #{self.rank}"


@dataclass(frozen=True, slots=True)
class PlanView:
    """A plan the page can show in full: its index in front.json, validity and violation count,
    objectives (named as `OBJECTIVES`; None for an invalid plan), the `wrnsga-plan/1` document,
    its flights (one per used UAV) and why it is in the page ("balanced #1", "--plan")."""

    index: int
    valid: bool
    violations: int
    objectives: Mapping[str, float | int | None]
    plan: Mapping[str, object]
    flights: tuple[UavTrajectory, ...]
    reasons: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class ReportData:
    """Everything the page is made of.

    indices (N,) and objectives (N, 7) are the front's valid plans in front.json's order
    (front.csv's rows with values); clusters (N,) their k-means clusters (`wrnsga plot`'s
    colours); picks in profile order then rank; views in the order the page offers them;
    summary the run's summary.json (None when absent); history its per-generation rows (None
    when the run kept none); notes what the page leaves out and why.
    """

    run_dir: Path
    mission_name: str
    n_plans: int
    indices: np.ndarray
    objectives: np.ndarray
    clusters: np.ndarray
    picks: tuple[ProfilePick, ...]
    views: tuple[PlanView, ...]
    layers: MissionLayers
    summary: Mapping[str, object] | None
    history: Sequence[Mapping[str, object]] | None
    notes: tuple[str, ...]


def check_run_dir(run_dir: Path, mission: Path | None) -> None:
    """Raise `RunDirectoryError` unless `run_dir` is a directory with front.json and the run's
    mission can be found (`mission`, else summary.json's `mission_file`)."""
    what_to_do = "pass the --out directory of a `wrnsga solve` run"
    if not run_dir.exists():
        raise RunDirectoryError(f"error: {run_dir}: no such directory; {what_to_do}")
    if not run_dir.is_dir():
        raise RunDirectoryError(f"error: {run_dir}: not a directory; {what_to_do}")
    front = run_dir / "front.json"
    if not front.is_file():
        raise RunDirectoryError(f"error: {front}: missing; a run directory holds front.json (written by "
                                f"`wrnsga solve --out {run_dir}`): solve the mission into it or {what_to_do}")
    if mission is None:
        summary = run_dir / "summary.json"
        if not summary.is_file():
            raise RunDirectoryError(f"error: {summary}: missing; it names the run's mission: pass --mission MISSION")
        try:
            path = front_mission_path(front, None)
        except WrnsgaError:
            raise RunDirectoryError(f"error: {summary}: names no mission_file; pass --mission MISSION") from None
        if not path.is_file():
            raise RunDirectoryError(f"error: {path}: mission file not found (named by {summary}); "
                                    "run from the directory the run was made in, or pass --mission MISSION")
    elif not mission.is_file():
        raise RunDirectoryError(f"error: {mission}: mission file not found; pass the mission the run solved")


def profile_picks(run: RunFront, k: int = PICKS_PER_PROFILE) -> list[ProfilePick]:
    """The k plans `wrnsga pick --profile P -k k` proposes, for every profile P in order."""
    picks = []
    for profile in ChoiceProfile:
        chosen = pick_plans(run.front.objectives, profile_weights(profile), k, PICK_METHOD, run.front.indices)
        picks += [ProfilePick(profile, rank, p) for rank, p in enumerate(chosen, 1)]
    return picks


def _view(fitness: Fitness, run: RunFront, index: int, reasons: tuple[str, ...]) -> PlanView:
    entry = run.entries[index]
    objectives = entry.get("objectives")
    violations = entry.get("violations")
    total = violations.get("total", 0) if isinstance(violations, dict) else 0
    plan = entry.get("plan")
    return PlanView(
        index=index,
        valid=bool(entry.get("valid")),
        violations=int(total),
        objectives=dict(objectives) if isinstance(objectives, dict) else {name: None for name in OBJECTIVES},
        plan=dict(plan) if isinstance(plan, dict) else {},
        flights=tuple(plan_flights(fitness, run, index)),
        reasons=reasons,
    )


def _read_summary(run_dir: Path) -> Mapping[str, object] | None:
    try:
        data = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None  # the summary only adds a line about the run; its absence is no error
    return data if isinstance(data, dict) else None


def _least_violating(front_path: Path, summary: Mapping[str, object] | None) -> str:
    """What the front's least-violating plan breaks by the run's rule (summary.json's
    settings.constraints: count, the fewest violations then the least cv, or cv, the least cv
    then the fewest), from front.json's instances (files written before instances existed
    have none: nothing is added)."""
    try:
        plans = json.loads(front_path.read_text(encoding="utf-8")).get("plans", [])
    except (OSError, json.JSONDecodeError, AttributeError):
        return ""
    named = [p for p in plans if isinstance(p, dict) and isinstance(p.get("violations"), dict)
             and isinstance(p["violations"].get("instances"), list)]
    if not named:
        return ""
    settings = summary.get("settings") if summary is not None else None
    by_cv = isinstance(settings, Mapping) and settings.get("constraints") == "cv"

    def badness(plan: dict[str, Any]) -> tuple[float, float]:
        total, cv = float(plan["violations"].get("total", 0)), float(plan["violations"].get("cv", 0.0))
        return (cv, total) if by_cv else (total, cv)

    best = min(named, key=badness)
    lines = [f"; its plan {best.get('index')} breaks:"]
    lines += [f"  {i.get('family')}: {i.get('message')}" for i in best["violations"]["instances"] if isinstance(i, dict)]
    return "\n".join(lines)


def collect_report(run_dir: Path, mission: Path | None = None, extra_plans: Sequence[int] = ()) -> ReportData:
    """Read a run directory (front.json, summary.json, history.json) and its mission into
    `ReportData`. `extra_plans` are front.json indices to offer besides the picked plans.

    Raises `RunDirectoryError` (missing file, unknown plan index), `NothingToReportError` (no
    valid plan), `PlanError` or `MissionError` (a file that breaks its format).
    """
    run_dir = Path(run_dir)
    check_run_dir(run_dir, mission)
    run = read_run(run_dir, mission)
    if not len(run.front):
        raise NothingToReportError(f"error: {run.front_path}: the front has no valid plan: nothing to compare or "
                                   "pick from (a longer run may find one)" + _least_violating(run.front_path, _read_summary(run_dir)))
    unknown = [i for i in extra_plans if i not in run.entries]
    if unknown:
        raise RunDirectoryError(f"error: {run.front_path}: no plan with index {', '.join(map(str, unknown))} "
                                f"(indices 0..{max(run.entries)}); pass --plan with one of them")
    picks = profile_picks(run)
    reasons: dict[int, list[str]] = {}
    for chosen in picks:
        reasons.setdefault(chosen.pick.index, []).append(chosen.label)
    for index in extra_plans:
        reasons.setdefault(index, []).append("--plan")
    fitness = Fitness.of(run.mission)
    views = tuple(_view(fitness, run, index, tuple(why)) for index, why in reasons.items())
    history = read_history(run_dir)
    notes = [] if history is not None else [
        "convergence curves left out: the run has no per-generation history (neither history.json nor a "
        "'history' list in summary.json)"]
    front = run.front
    return ReportData(
        run_dir=run_dir,
        mission_name=run.mission.name,
        n_plans=len(run.entries),
        indices=front.indices,
        objectives=front.objectives,
        clusters=cluster_labels(zscores(front.objectives)),
        picks=tuple(picks),
        views=views,
        layers=mission_layers(fitness),
        summary=_read_summary(run_dir),
        history=history,
        notes=tuple(notes),
    )
