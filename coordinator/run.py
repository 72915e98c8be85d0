"""A coordinator's whole run: open it, let islands join, run until the stopping rule, and
write the run's files (front.json, front.csv, summary.json, history.json)."""
from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from common.bus.wire import RunSettings
from common.files.mission_file import load_mission
from common.fitness.evaluator import Fitness
from common.reports.outputs import OutputPaths, write_history
from coordinator.outputs import write_outputs
from coordinator.service import Coordinator, CoordinatorOptions, RunResult

__all__ = ["CoordinatedRun", "run_coordinator", "coordinate"]


@dataclass(frozen=True, slots=True)
class CoordinatedRun:
    """A finished coordinated run: its result, history.json's document, the settings it ran
    with (the archive's resolutions settled) and where it listened."""

    result: RunResult
    history: dict[str, object]
    settings: RunSettings
    seed: int
    locators: list[str] = field(default_factory=list)

    def write(self, out_dir: Path, fitness: Fitness, mission_file: str | None) -> OutputPaths:
        """Write the run's files to `out_dir`; returns their paths."""
        paths = write_outputs(out_dir, fitness, mission_file, self.settings, self.seed, self.result)
        write_history(out_dir, self.history)
        return paths


def run_coordinator(
    fitness: Fitness,
    options: CoordinatorOptions,
    stop_event: threading.Event,
    on_ready: Callable[[list[str]], None] | None = None,
    give_up: threading.Event | None = None,
) -> CoordinatedRun:
    """Coordinate a run of `fitness.mission` until it stops. `on_ready(locators)` runs once the
    coordinator listens (e.g. to start islands); `give_up` set means no island is left."""
    with Coordinator(fitness.mission, options, fitness) as coordinator:
        locators = coordinator.locators()
        if on_ready is not None:
            on_ready(locators)
        result = coordinator.run(stop_event, give_up)
        history = coordinator.state.finish_history()
        settled = coordinator.options  # with the resolutions the coordinator settled
    return CoordinatedRun(result, history, settled.settings, settled.seed, locators)


def coordinate(
    mission_path: Path,
    out_dir: Path,
    options: CoordinatorOptions,
    stop_event: threading.Event,
    on_ready: Callable[[list[str]], None] | None = None,
    fitness: Fitness | None = None,
) -> CoordinatedRun:
    """Load MISSION (MissionError if it is bad; `fitness`: the caller has, to check the mission
    before it is published), coordinate a run of islands started elsewhere until it stops, and
    write its files to `out_dir` (`wrnsga coordinator`)."""
    if fitness is None:
        fitness = Fitness.of(load_mission(mission_path))
    run = run_coordinator(fitness, options, stop_event, on_ready)
    run.write(out_dir, fitness, str(mission_path))
    return run
