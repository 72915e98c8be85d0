"""What the figures of a run show, as plain data (paper section 4, Figures 7-9): read from a run
directory once and shared by the static matplotlib figures (`wrnsga.plots`) and the interactive
report (`wrnsga.report`), so that both draw the same numbers.

No plotting library is imported here: the report must not pay for matplotlib, nor the static
figures for plotly.
"""
from __future__ import annotations

import json
import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from scipy.cluster.vq import kmeans2

from common.errors import PlanError, Problem
from common.fitness.evaluator import Fitness
from common.reports.time_to_target import TARGETS, ArchiveHistory
from common.search.hypervolume import shared_bounds
from common.fitness.trajectory import UavTrajectory, plan_trajectories
from common.mission.model import Mission
from common.reports.choice import ChoiceProfile, FrontFile, pick_plans, profile_weights, read_front

__all__ = [
    "MixHistory",
    "read_mix_histories",
    "OBJECTIVE_LABELS",
    "OBJECTIVE_AXIS_LABELS",
    "CATEGORY_COLOURS",
    "CLUSTER_SEED",
    "zscores",
    "cluster_labels",
    "short_name",
    "front_mission_path",
    "RunFront",
    "read_run",
    "balanced_plan",
    "plan_flights",
    "read_history",
    "MissionLayers",
    "mission_layers",
    "map_extent",
    "GanttBar",
    "gantt_bars",
    "ConvergenceSeries",
    "convergence_series",
]

logger = logging.getLogger(__name__)

OBJECTIVE_LABELS = ("cost", "makespan", "risk", "UAVs", "fuel", "flight time", "distance")
# The axis titles of figures in the units of front.json and front.csv (docs/MODEL.md, section 1),
# so that a brushed range reads the same as the files.
OBJECTIVE_AXIS_LABELS: dict[str, str] = {
    "cost": "cost (cost units)",
    "makespan_s": "makespan (s)",
    "risk_pct": "risk (%)",
    "uavs": "UAVs (count)",
    "fuel_kg": "fuel (kg)",
    "flight_time_s": "flight time (s)",
    "distance_nm": "distance (NM)",
}
# matplotlib's tab10 (and plotly's D3): cluster k and UAV k get the same colour in every figure.
CATEGORY_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
CLUSTER_SEED = 12345


def zscores(objectives: np.ndarray) -> np.ndarray:
    """(N, M) -> (N, M) (f - mean) / std per objective; a constant objective -> 0."""
    points = np.asarray(objectives, dtype=np.float64)
    std = points.std(axis=0)
    return np.where(std > 0, (points - points.mean(axis=0)) / np.where(std > 0, std, 1.0), 0.0)


def cluster_labels(z: np.ndarray, n_clusters: int | None = None, seed: int = CLUSTER_SEED) -> np.ndarray:
    """(N,) cluster ids 0..k-1 of z-scored plans (N, M), k-means with a fixed seed; k defaults
    to round(sqrt(N / 2)) clamped to [1, 7]. Clusters are numbered by size, largest first."""
    n = z.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    k = n_clusters or int(np.clip(round(np.sqrt(n / 2)), 1, 7))
    k = min(k, len(np.unique(z, axis=0)))
    if k <= 1:
        return np.zeros(n, dtype=np.int64)
    _, labels = kmeans2(z, k, minit="++", seed=np.random.default_rng(seed))
    sizes = np.bincount(labels, minlength=k)
    renumber = np.empty(k, dtype=np.int64)
    renumber[np.argsort(-sizes, kind="stable")] = np.arange(k)
    return renumber[labels]


def short_name(mission_name: str) -> str:
    """A mission's name cut for a figure title: before any ':' or ' (', at most 40 characters."""
    head = mission_name.split(":")[0].split(" (")[0].strip() or mission_name
    return head if len(head) <= 40 else head[:39] + "…"


def front_mission_path(front_path: Path, mission: Path | None) -> Path:
    """The mission of a run: `mission` when given, else `mission_file` of the run's
    summary.json (relative paths tried against the working directory, then the run's folder)."""
    if mission is not None:
        return mission
    summary = front_path.parent / "summary.json"
    try:
        recorded = json.loads(summary.read_text(encoding="utf-8")).get("mission_file")
    except (OSError, json.JSONDecodeError):
        recorded = None
    if not recorded:
        raise PlanError(str(summary), [Problem("$.mission_file", "no mission recorded: pass --mission")])
    candidate = Path(recorded)
    if not candidate.exists() and (front_path.parent / candidate).exists():
        candidate = front_path.parent / candidate
    return candidate


@dataclass(frozen=True, slots=True)
class RunFront:
    """A run's front.json read once: its valid plans (`front`), every entry of the file by
    index (valid or not: `{"index", "valid", "objectives", "violations", "plan"}`) and the
    mission the plans were made for."""

    front_path: Path
    front: FrontFile
    entries: Mapping[int, Mapping[str, object]]
    mission: Mission


def read_run(run_dir: Path, mission: Path | None = None) -> RunFront:
    """Read RUN_DIR/front.json and the run's mission (`mission`, else summary.json's
    `mission_file`). Raises `PlanError` for a front that cannot be read, `MissionError` for
    the mission."""
    from common.files.mission_file import load_mission

    front_path = Path(run_dir) / "front.json"
    front = read_front(front_path)
    # read_front keeps the valid plans only; the figures may show an invalid one too.
    document = json.loads(front_path.read_text(encoding="utf-8"))
    entries = {int(entry["index"]): entry for entry in document["plans"]}
    return RunFront(front_path, front, entries, load_mission(front_mission_path(front_path, mission)))


def balanced_plan(run: RunFront) -> int | None:
    """The plan the figures show by default: the balanced pick (`common.reports.choice`), or
    the first plan of a front without a valid one; None for an empty front."""
    if len(run.front):
        weights = profile_weights(ChoiceProfile.BALANCED)
        return pick_plans(run.front.objectives, weights, 1, indices=run.front.indices)[0].index
    return min(run.entries) if run.entries else None


def plan_flights(fitness: Fitness, run: RunFront, index: int) -> list[UavTrajectory]:
    """The flights of plan `index` of the run's front.json, one per used UAV. Raises
    `PlanError` when there is no such plan or it does not fit the mission."""
    from common.files.plan_file import plan_from_dict

    if index not in run.entries:
        known = f"0..{max(run.entries)}" if run.entries else "none"
        raise PlanError(str(run.front_path), [Problem("$.plans", f"no plan with index {index} (indices {known})")])
    plan = run.entries[index]["plan"]
    if not isinstance(plan, dict):
        raise PlanError(str(run.front_path), [Problem(f"$.plans[{index}].plan", "expected a wrnsga-plan/1 object")])
    genomes = plan_from_dict(run.mission, plan, f"{run.front_path}:plans[{index}]")
    return plan_trajectories(fitness, genomes, 0)


def read_history(run_dir: Path) -> list[Mapping[str, object]] | None:
    """The per-generation history of a run, if it kept one: `history.json`
    ({"generations": [{"generation", "front_size", "hypervolume"?, "island"?}, ...]}, written by
    `wrnsga solve`, see docs/FORMATS.md; a null hypervolume: not measured then) or a
    `history` list inside summary.json. None when neither exists."""
    for path, key in ((run_dir / "history.json", "generations"), (run_dir / "summary.json", "history")):
        if not path.exists():
            continue
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as error:
            logger.warning("history unreadable path=%s error=%s", path, error)
            continue
        rows = data.get(key) if isinstance(data, dict) else None
        if isinstance(rows, list) and rows:
            return rows
    return None


@dataclass(frozen=True, slots=True)
class MixHistory:
    """One island's strategy mixes over an adaptive run: `steps` [(first generation, mix), ...]
    from generation 0, and `generations`, how many it ran (the last band's end)."""

    island: str
    slot: int
    steps: tuple[tuple[int, str], ...]
    generations: int


def read_mix_histories(run_dir: Path) -> list[MixHistory] | None:
    """summary.json's per-island `mix_history` (adaptive runs), in slot order; None when the run
    has none (one island, or fixed mixes)."""
    try:
        data = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    islands = data.get("islands") if isinstance(data, dict) else None
    if not isinstance(islands, list):
        return None
    out: list[MixHistory] = []
    for island in islands:
        history = island.get("mix_history") if isinstance(island, dict) else None
        if not isinstance(history, list) or not history:
            continue
        steps = tuple((int(step["generation"]), str(step["mix"])) for step in history)
        ran = max(int(island.get("generations") or 0), steps[-1][0] + 1)
        out.append(MixHistory(str(island.get("id", "?")), int(island.get("slot", len(out))), steps, ran))
    return sorted(out, key=lambda h: h.slot) or None


def read_archive_log(run_dir: Path) -> Mapping[str, object] | None:
    """history.json's `archive_log` (every plan that entered the archive, with the generation
    or round it entered and left), or None when the run did not keep one."""
    path = run_dir / "history.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    log = data.get("archive_log") if isinstance(data, dict) else None
    return log if isinstance(log, dict) and log.get("entered") else None


@dataclass(frozen=True, slots=True)
class TimeToTarget:
    """A run's archive hypervolume over its logged steps, on the bounds of its final archive
    (reference 1.1), and the first step reaching each target share of the final value."""

    steps: np.ndarray
    evaluations: np.ndarray
    hypervolumes: np.ndarray
    unit: str
    reached: dict[float, int | None]


def time_to_target(log: Mapping[str, object]) -> TimeToTarget | None:
    """The time-to-target curve of one run (None when its archive never held a valid plan).
    With no study to compare against, the reference is the run's own final archive."""
    history = ArchiveHistory.of(log)
    if not len(history.steps):
        return None
    final = history.archive_at(int(history.steps[-1]))
    bounds = shared_bounds([final])
    if bounds is None:
        return None
    curve = history.hypervolume_curve(bounds)
    reached: dict[float, int | None] = {}
    for target in TARGETS:
        hits = np.flatnonzero(curve >= target * curve[-1])
        reached[target] = int(history.steps[hits[0]]) if hits.size else None
    return TimeToTarget(history.steps, history.evaluations, curve, str(log.get("unit", "generations")), reached)


@dataclass(frozen=True, slots=True)
class TaskLayer:
    """A task on the map: its zone's ring (k, 2) NM for a Polygon (None otherwise), the
    polyline it follows (k, 2) NM (one point for a Point or Polygon) and its entry (2,)."""

    id: str
    kind: str
    ring: np.ndarray | None
    path: np.ndarray

    @property
    def entry(self) -> np.ndarray:
        return self.path[0]


@dataclass(frozen=True, slots=True)
class MissionLayers:
    """Everything a map shows besides the routes, in the mission's local plane (NM east and
    north of its centre): no-fly zones (rings (k, 2)) and the same grown by the margin, GCSs
    (id, position (2,), range NM), tasks, UAV bases (id, position (2,)) and the terrain
    (grid (ny, nx) ft with its extent (west, east, south, north) NM; None without terrain)."""

    nfz_rings: tuple[np.ndarray, ...]
    grown_nfz_rings: tuple[np.ndarray, ...]
    stations: tuple[tuple[str, np.ndarray, float], ...]
    tasks: tuple[TaskLayer, ...]
    bases: tuple[tuple[str, np.ndarray], ...]
    terrain_ft: np.ndarray | None
    terrain_extent_nm: tuple[float, float, float, float] | None


def mission_layers(fitness: Fitness) -> MissionLayers:
    """The map layers of `fitness`'s mission (see `MissionLayers`)."""
    geometry, mission, terrain = fitness.geometry, fitness.mission, fitness.terrain
    grid, extent = None, None
    if terrain.terrain is not None:
        ny, nx = terrain.grid_ft.shape
        grid = np.asarray(terrain.grid_ft)
        extent = (terrain.x0, terrain.x0 + (nx - 1) * terrain.dx, terrain.y0, terrain.y0 + (ny - 1) * terrain.dy)
    tasks = []
    for task, path in zip(mission.tasks, geometry.task_paths):
        ring = geometry.projection.to_local(np.array(task.zone.coordinates)) if task.zone.type == "Polygon" else None
        tasks.append(TaskLayer(task.id, task.kind, ring, np.asarray(path).reshape(-1, 2)))
    return MissionLayers(
        nfz_rings=tuple(np.asarray(ring) for ring in geometry.nfz_xy),
        grown_nfz_rings=tuple(np.asarray(grown.exterior.coords) for grown in geometry.grown_nfz),
        stations=tuple((s.id, np.asarray(xy), float(s.range_nm)) for s, xy in zip(mission.ground_stations, geometry.gcs_xy)),
        tasks=tuple(tasks),
        bases=tuple((u.id, np.asarray(xy)) for u, xy in zip(mission.uavs, geometry.base_xy)),
        terrain_ft=grid,
        terrain_extent_nm=extent,
    )


def map_extent(layers: MissionLayers, flights: Sequence[UavTrajectory]) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) NM that frames bases, GCSs, tasks, no-fly zones and the
    routes, padded by 8 % of the larger span (at least 5 NM). GCS ranges may reach outside."""
    everything = [*(xy for _, xy in layers.bases), *(xy for _, xy, _ in layers.stations),
                  *(t.path for t in layers.tasks), *(t.ring for t in layers.tasks if t.ring is not None),
                  *layers.nfz_rings, *(f.points[:, 1:3] for f in flights)]
    allxy = np.concatenate([np.asarray(a).reshape(-1, 2) for a in everything if len(a)])
    pad = max(5.0, 0.08 * float(np.ptp(allxy, axis=0).max()))
    return (float(allxy[:, 0].min() - pad), float(allxy[:, 0].max() + pad),
            float(allxy[:, 1].min() - pad), float(allxy[:, 1].max() + pad))


@dataclass(frozen=True, slots=True)
class GanttBar:
    """One bar of a plan's timeline: row (the UAV's position among the used UAVs), the UAV,
    the kind (`leg`, `task` or `wait`), start and end in minutes since mission start, the
    leg's profile (`min`/`max`, else None) and the task (flown to, done or waited after)."""

    row: int
    uav: str
    kind: Literal["leg", "task", "wait"]
    start_min: float
    end_min: float
    profile: str | None
    task: str | None


def gantt_bars(flights: Sequence[UavTrajectory]) -> list[GanttBar]:
    """Every segment of every flight as a bar, rows in the flights' order."""
    bars = []
    for row, flight in enumerate(flights):
        for segment in flight.segments:
            kind: Literal["leg", "task", "wait"] = "leg" if segment.kind == "leg" else "task" if segment.kind == "task" else "wait"
            bars.append(GanttBar(row, flight.uav, kind, float(segment.points[0, 0]) / 60, float(segment.points[-1, 0]) / 60,
                                 segment.profile if kind == "leg" else None, segment.task))
    return bars


@dataclass(frozen=True, slots=True)
class ConvergenceSeries:
    """One island's (or the global) curve: front size per generation, and the hypervolume at
    the generations where it was measured (rows without one were not measured: left out, not 0)."""

    island: str
    generations: tuple[float, ...]
    front_sizes: tuple[float, ...]
    hypervolume_generations: tuple[float, ...]
    hypervolumes: tuple[float, ...]


def convergence_series(history: Sequence[Mapping[str, object]]) -> list[ConvergenceSeries]:
    """The history's rows grouped by `island` (absent: one `global` series), islands sorted."""
    series = []
    for island in sorted({str(row.get("island", "global")) for row in history}):
        rows = [row for row in history if str(row.get("island", "global")) == island]
        measured = [row for row in rows if row.get("hypervolume") is not None]
        series.append(ConvergenceSeries(
            island,
            tuple(float(row["generation"]) for row in rows),  # type: ignore[arg-type]
            tuple(float(row["front_size"]) for row in rows),  # type: ignore[arg-type]
            tuple(float(row["generation"]) for row in measured),  # type: ignore[arg-type]
            tuple(float(row["hypervolume"]) for row in measured),  # type: ignore[arg-type]
        ))
    return series

