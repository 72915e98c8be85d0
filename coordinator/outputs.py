"""The files a coordinated run writes (`front.json`, `front.csv`, `summary.json`, as `solve`
does through `common.reports.outputs`), with `islands`, `dropped_messages` and `lost_reports` added."""
from __future__ import annotations

from pathlib import Path

from common.mission.encoding import PlanBatch
from common.fitness.evaluator import Fitness
from common.reports.outputs import OutputPaths, summary_document, write_run_files
from common.bus.wire import RunSettings

from coordinator.service import RunResult

__all__ = ["run_summary", "summary_of_run", "front_of_run", "write_outputs"]


def run_summary(mission_name: str, mission_file: str | None, settings: RunSettings, seed: int, result: RunResult) -> dict[str, object]:
    """summary.json's figures for a run of several islands: generations is the most any island
    ran, evaluations the sum, first_valid_generation the earliest of any island."""
    islands = result.islands
    first_valid = [i["first_valid_generation"] for i in islands if i["first_valid_generation"] is not None]
    front = result.front
    return {
        "mission": mission_name,
        "mission_file": mission_file,
        "run_id": result.run,
        "settings": settings.to_wire(),
        "archive": result.extra.get("archive"),
        "seed": seed,
        "n_islands": len(islands),
        "generations": max((int(i["generations"]) for i in islands), default=0),  # type: ignore[call-overload]
        "evaluations": sum(int(i["evaluations"]) for i in islands),  # type: ignore[call-overload]
        "wall_time_s": result.wall_time_s,
        "converged": result.reason.startswith("global archive without"),
        "stopped_by": result.reason,
        "rounds": result.rounds,
        "valid_plans": int((front.violations == 0).sum()) if front is not None else 0,
        "first_valid_generation": min(first_valid) if first_valid else None,  # type: ignore[type-var]
        "messages_received": result.messages_received,
        "bytes_received": result.bytes_received,
        "max_event_backlog": result.max_backlog,
    }


def summary_of_run(fitness: Fitness, mission_file: str | None, settings: RunSettings, seed: int, result: RunResult) -> dict[str, object]:
    """summary.json of a coordinated run (see `run_summary`), with the islands and dropped messages."""
    summary = run_summary(fitness.mission.name, mission_file, settings, seed, result)
    extra: dict[str, object] = {"islands": result.islands, "dropped_messages": result.dropped,
                                "lost_reports": result.lost_reports, **result.extra}
    return summary_document(front_of_run(fitness, result), summary, extra)


def front_of_run(fitness: Fitness, result: RunResult) -> PlanBatch:
    """The run's global front (an empty batch when no island reported)."""
    return result.front if result.front is not None else _empty(fitness)


def write_outputs(
    out_dir: Path, fitness: Fitness, mission_file: str | None, settings: RunSettings, seed: int, result: RunResult
) -> OutputPaths:
    summary = summary_of_run(fitness, mission_file, settings, seed, result)
    return write_run_files(out_dir, fitness, front_of_run(fitness, result), summary)


def _empty(fitness: Fitness) -> PlanBatch:
    import numpy as np

    from common.mission.encoding import Genomes

    space = fitness.space
    return PlanBatch(Genomes.empty(0, space.n_tasks, space.n_uavs), np.zeros((0, 7)), np.zeros(0, np.int32))
