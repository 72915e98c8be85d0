"""A plan's flight as 3-D polylines with times, per used UAV (for maps and GeoJSON).

Rebuilt from the fitness tables and the plan's timeline (docs/MODEL.md, "How a plan flies"): each
leg's precomputed waypoints (`KernelTables.leg_wp_*`, times relative to departure) shifted to
the leg's departure, the task flown at its altitude along its zone (a point: hovering in place;
a LineString: from entry to exit over the task's duration), and any airborne wait at the exit
of the previous task. The same waypoints the kernel samples for its checks.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.mission.encoding import PROFILE_NAMES, Genomes
from common.fitness.evaluator import Fitness

__all__ = ["Segment", "UavTrajectory", "plan_trajectories"]


@dataclass(frozen=True, slots=True)
class Segment:
    """One phase of a UAV's flight: kind `leg` (to a task or home), `task` or `wait`.

    points (k, 4): [s since mission start, x NM, y NM, z ft MSL] in the mission's local plane.
    profile: `min`/`max` for legs, None otherwise; task: the task's id (for a leg, the task
    flown to; None for the return leg).
    """

    kind: str
    points: np.ndarray
    profile: str | None
    task: str | None


@dataclass(frozen=True, slots=True)
class UavTrajectory:
    """A used UAV's whole flight: its segments in time order, GCS, take-off and landing (s)."""

    uav: str
    gcs: str
    takeoff_s: float
    landing_s: float
    segments: tuple[Segment, ...]

    @property
    def points(self) -> np.ndarray:
        """(k, 4) the whole flight [t s, x NM, y NM, z ft], consecutive duplicates dropped."""
        stacked = np.concatenate([s.points for s in self.segments]) if self.segments else np.zeros((0, 4))
        if len(stacked) < 2:
            return stacked
        keep = np.ones(len(stacked), dtype=bool)
        keep[1:] = np.any(np.abs(np.diff(stacked, axis=0)) > 1e-9, axis=1)
        return stacked[keep]


def _leg_points(fitness: Fitness, u: int, a: int, b: int, profile: int, depart_s: float) -> np.ndarray:
    tables = fitness.tables
    first = int(tables.leg_wp_start[u, a, b, profile])
    count = int(tables.leg_wp_count[u, a, b, profile])
    sl = slice(first, first + count)
    return np.column_stack([tables.wp_t[sl] + depart_s, tables.wp_x[sl], tables.wp_y[sl], tables.wp_z[sl]])


def _task_points(fitness: Fitness, t: int, u: int, start_s: float, end_s: float) -> np.ndarray:
    tables = fitness.tables
    first, count = int(tables.task_path_start[t]), int(tables.task_path_count[t])
    z = float(tables.task_altitude_ft[t, u])
    x, y = tables.tp_x[first:first + count], tables.tp_y[first:first + count]
    if count == 1:
        return np.array([[start_s, x[0], y[0], z], [end_s, x[0], y[0], z]])
    times = start_s + tables.tp_frac[first:first + count] * (end_s - start_s)
    return np.column_stack([times, x, y, np.full(count, z)])


def plan_trajectories(fitness: Fitness, genomes: Genomes, i: int = 0) -> list[UavTrajectory]:
    """The flights of plan i of `genomes`, one per used UAV in mission order."""
    timeline = fitness.timeline(genomes, i)
    mission = fitness.mission
    n_t = fitness.space.n_tasks
    task_index = {task.id: k for k, task in enumerate(mission.tasks)}
    uav_index = {uav.id: k for k, uav in enumerate(mission.uavs)}
    path_profile = np.asarray(genomes.path_profile[i])
    return_profile = np.asarray(genomes.return_profile[i])
    flights = []
    entries = timeline["timeline"]
    assert isinstance(entries, list)
    for entry in entries:
        u = uav_index[entry["uav"]]
        segments: list[Segment] = []
        previous = n_t  # the base
        previous_end_s = 0.0
        for k, done in enumerate(entry["tasks"]):
            t = task_index[done["task"]]
            if k and done["departure_s"] > previous_end_s + 1e-6:
                exit_point = segments[-1].points[-1]
                wait = np.array([[previous_end_s, *exit_point[1:]], [done["departure_s"], *exit_point[1:]]])
                segments.append(Segment("wait", wait, None, mission.tasks[previous].id))
            profile = int(path_profile[t, u])
            segments.append(Segment("leg", _leg_points(fitness, u, previous, t, profile, done["departure_s"]),
                                    PROFILE_NAMES[profile], done["task"]))
            segments.append(Segment("task", _task_points(fitness, t, u, done["start_s"], done["end_s"]), None, done["task"]))
            previous, previous_end_s = t, float(done["end_s"])
        profile = int(return_profile[u])
        segments.append(Segment("leg", _leg_points(fitness, u, previous, n_t, profile, previous_end_s),
                                PROFILE_NAMES[profile], None))
        flights.append(UavTrajectory(entry["uav"], entry["gcs"], float(entry["takeoff_s"]), float(entry["landing_s"]),
                                     tuple(segments)))
    return flights
