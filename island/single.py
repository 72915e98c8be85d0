"""One island on its own, no transport: the WRNSGA-II engine run to the end in this process
(`wrnsga solve` with one island), with history.json's rows and summary.json's figures."""
from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from common.fitness.evaluator import OBJECTIVES, Fitness
from common.mission.encoding import PlanBatch
from common.reports.outputs import (
    EXACT_HV_MAX_POINTS,
    OutputPaths,
    RunningHypervolume,
    history_document,
    hypervolume_summary,
    write_history,
    write_run,
)
from common.search.strategies import StrategyMix
from island.engine import Engine, EngineReport, EngineSettings

__all__ = ["HISTORY_HV_EVERY", "SingleIslandRun", "run_single_island"]

log = logging.getLogger(__name__)

HISTORY_HV_EVERY = 10
"""history.json measures the (approximate) hypervolume every this many generations and at the end."""


@dataclass(frozen=True, slots=True)
class SingleIslandRun:
    """A finished single-island run: the last report, the front, history rows and summary."""

    fitness: Fitness
    report: EngineReport
    front: PlanBatch
    summary: dict[str, object]
    history: list[dict[str, object]]
    archive_log: dict[str, object]

    def history_document(self) -> dict[str, object]:
        """history.json of the run: a row per generation and the archive's log."""
        return history_document(self.history, HISTORY_HV_EVERY, archive_log=self.archive_log)

    def write(self, out_dir: Path) -> OutputPaths:
        """Write front.json, front.csv, summary.json and history.json to `out_dir`."""
        paths = write_run(out_dir, self.fitness, self.front, self.summary)
        write_history(out_dir, self.history_document())
        return paths


def run_single_island(
    fitness: Fitness,
    mix: StrategyMix,
    settings: EngineSettings,
    seed: int,
    *,
    mission_file: str | None = None,
    on_generation: Callable[[Engine, EngineReport], None] | None = None,
    exact_hv_max_points: int | None = EXACT_HV_MAX_POINTS,
    precompute_s: float = 0.0,
    time_limit_s: float | None = None,
    threads: int = 1,
) -> SingleIslandRun:
    """Run one engine until it converges or reaches max_generations, or until the user
    interrupts it (KeyboardInterrupt: the run so far is kept, `stopped_by` "interrupt").

    history has one row per generation (front size, valid plans, evaluations) and an
    approximate hypervolume of the front every `HISTORY_HV_EVERY` generations and at the end.
    A run without a valid plan is not an error: the front is then the least-violating plans.
    `precompute_s` (the time spent building `fitness`) is counted into the wall time;
    `time_limit_s` ends the run after the generation that passes it (`stopped_by` "time_limit");
    `threads` evaluate each generation's plans (the front is the same for any count).
    """
    began = time.perf_counter() - precompute_s
    log.info("solve start mission=%s mix=%s seed=%d precompute_s=%.3f threads=%d",
             fitness.mission.name, mix, seed, precompute_s, threads)
    engine = Engine(fitness, mix, settings, seed, threads=threads)
    history: list[dict[str, object]] = []
    running_hv = RunningHypervolume()

    def record(report: EngineReport, front: PlanBatch | None = None) -> None:
        measure = front is not None or report.generation % HISTORY_HV_EVERY == 0
        if measure and front is None:
            front = engine.front()
        history.append({
            "generation": report.generation,
            "island": "island-0",
            "front_size": report.front_size,
            "valid_plans": report.valid_plans,
            "evaluations": report.evaluations,
            "hypervolume": running_hv.measure(front.objectives[front.violations == 0]) if front is not None else None,
        })

    interrupted = timed_out = False
    report = engine.step()
    record(report)
    try:
        if on_generation is not None:
            on_generation(engine, report)
        while not engine.finished:
            if time_limit_s is not None and time.perf_counter() - began >= time_limit_s:
                timed_out = True
                break
            report = engine.step()
            record(report)
            if on_generation is not None:
                on_generation(engine, report)
    except KeyboardInterrupt:
        interrupted = True
        report = engine.report()
        log.warning("solve interrupted generation=%d", report.generation)
    wall_time_s = time.perf_counter() - began
    front = engine.front()
    if history and history[-1]["generation"] == report.generation:
        history.pop()  # measured again below on the final front
    record(report, front)
    summary: dict[str, object] = {
        "mission": fitness.mission.name,
        "mission_file": mission_file,
        "settings": {**settings.as_dict(), "strategies": dict(zip(("nus", "dus", "dgs"), mix.as_tuple()))},
        "archive": engine.archive_summary(OBJECTIVES),
        "seed": seed,
        "n_islands": 1,
        "islands": [{
            "id": "island-0",
            "mix": str(mix),
            "generations": report.generation,
            "evaluations": report.evaluations,
            "migrants_sent": 0,
            "migrants_received": 0,
            "front_size": len(front),
            "status": "interrupted" if interrupted else ("stopped" if timed_out else "finished"),
        }],
        "generations": report.generation,
        "evaluations": report.evaluations,
        "wall_time_s": wall_time_s,
        "precompute_s": precompute_s,
        "converged": report.converged,
        "stopped_by": _stopped_by(interrupted, timed_out, report.converged),
        "valid_plans": int((front.violations == 0).sum()),
        "first_valid_generation": report.first_valid_generation,
        "hypervolume": hypervolume_summary(front, exact_max_points=exact_hv_max_points),
    }
    if settings.restart_after:
        summary["restarts"] = report.restarts  # only runs that may restart have the key
    if engine.seeding is not None:
        summary["seeding"] = engine.seeding.as_dict()
    log.info(
        "solve done generations=%d evaluations=%d front=%d valid=%s wall_time_s=%.2f",
        report.generation, report.evaluations, len(front), summary["valid_plans"], wall_time_s,
    )
    return SingleIslandRun(fitness, report, front, summary, history, engine.archive_log())


def _stopped_by(interrupted: bool, timed_out: bool, converged: bool) -> str:
    if interrupted:
        return "interrupt"
    if timed_out:
        return "time_limit"
    return "stall" if converged else "max_generations"
