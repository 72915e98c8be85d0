"""Reading and writing `wrnsga-plan/1` files: one plan, the paper's Phi, by id (docs/MODEL.md, "The plan").

A plan names the six alleles of the encoding (paper section 3.1) by the mission's ids; here it
becomes a `Genomes` batch of one. Like a mission, a bad plan is refused whole with every
problem listed by JSON path (`PlanError`). A sensor type the mission knows but the chosen UAV
lacks is legal here: the fitness counts it as a sensor violation.
"""
from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from common.mission.encoding import PROFILE_NAMES, Genomes
from common.errors import PlanError, Problem
from common.files.json_checks import json_path, non_finite_problems, read_json, schema_problems
from common.mission.model import Mission

__all__ = ["PLAN_FORMAT", "plan_from_dict", "load_plan", "plan_to_dict", "write_plan"]

PLAN_FORMAT = "wrnsga-plan/1"


def _strings(value: object) -> list[tuple[int, str]]:
    if not isinstance(value, list):
        return []
    return [(i, v) for i, v in enumerate(value) if isinstance(v, str)]


def _task_entry_problems(mission: Mission, task_id: str, entry: Mapping[str, object]) -> list[Problem]:
    """Ids and lengths of one `tasks.<id>` entry."""
    problems: list[Problem] = []
    uav_ids = set(mission.uav_ids)
    sensor_types = set(mission.sensor_types)
    where = ["tasks", task_id]
    uavs = entry.get("uavs")
    if isinstance(uavs, list):
        if not uavs:
            problems.append(Problem(json_path([*where, "uavs"]), "a task needs at least one UAV"))
        seen: set[str] = set()
        for i, uav in _strings(uavs):
            if uav not in uav_ids:
                problems.append(Problem(json_path([*where, "uavs", i]), f"unknown UAV '{uav}'"))
            elif uav in seen:
                problems.append(Problem(json_path([*where, "uavs", i]), f"UAV '{uav}' is listed twice"))
            seen.add(uav)
        task = next((t for t in mission.tasks if t.id == task_id), None)
        if task is not None and not task.multi_uav and len(uavs) > 1:
            problems.append(Problem(json_path([*where, "uavs"]), f"task '{task_id}' is not multi_uav: expected exactly 1 UAV, got {len(uavs)}"))
        for key in ("profiles", "sensors"):
            values = entry.get(key)
            if isinstance(values, list) and len(values) != len(uavs):
                problems.append(
                    Problem(json_path([*where, key]), f"expected {len(uavs)} entries (one per UAV in 'uavs'), got {len(values)}")
                )
    for i, sensor in _strings(entry.get("sensors")):
        if sensor not in sensor_types:
            problems.append(Problem(json_path([*where, "sensors", i]), f"unknown sensor type '{sensor}'"))
    return problems


def _semantic_problems(mission: Mission, data: Mapping[str, object]) -> list[Problem]:
    problems: list[Problem] = []
    task_ids = mission.task_ids
    tasks = data.get("tasks")
    if isinstance(tasks, dict):
        for task_id, entry in tasks.items():
            if task_id not in task_ids:
                problems.append(Problem(json_path(["tasks", task_id]), f"unknown task '{task_id}'"))
            elif isinstance(entry, dict):
                problems += _task_entry_problems(mission, task_id, entry)
        for task_id in task_ids:
            if task_id not in tasks:
                problems.append(Problem(json_path(["tasks", task_id]), "missing: every task needs at least one UAV"))
    order = data.get("order")
    if isinstance(order, list):
        seen: set[str] = set()
        for i, task_id in _strings(order):
            if task_id not in task_ids:
                problems.append(Problem(json_path(["order", i]), f"unknown task '{task_id}'"))
            elif task_id in seen:
                problems.append(Problem(json_path(["order", i]), f"task '{task_id}' appears twice"))
            seen.add(task_id)
        missing = [t for t in task_ids if t not in seen]
        if missing:
            problems.append(
                Problem("order", f"not a permutation of all task ids: missing {', '.join(repr(t) for t in missing)}")
            )
    for key, valid, noun in (("gcs", set(mission.gcs_ids), "ground station"), ("return_profiles", None, "")):
        table = data.get(key)
        if not isinstance(table, dict):
            continue
        for uav, value in table.items():
            if uav not in mission.uav_ids:
                problems.append(Problem(json_path([key, uav]), f"unknown UAV '{uav}'"))
            elif valid is not None and isinstance(value, str) and value not in valid:
                problems.append(Problem(json_path([key, uav]), f"unknown {noun} '{value}'"))
        for uav in mission.uav_ids:
            if uav not in table:
                problems.append(Problem(json_path([key, uav]), "missing: every UAV needs one, used or not"))
    return problems


def _build(mission: Mission, data: Mapping[str, object]) -> Genomes:
    """The Genomes of a plan that passed every check (canonical: unassigned genes at defaults)."""
    genomes = Genomes.empty(1, len(mission.tasks), len(mission.uavs))
    uav_index = {u: i for i, u in enumerate(mission.uav_ids)}
    task_index = {t: i for i, t in enumerate(mission.task_ids)}
    gcs_index = {g: i for i, g in enumerate(mission.gcs_ids)}
    sensor_index = {s: i for i, s in enumerate(mission.sensor_types)}
    profile_index = {p: i for i, p in enumerate(PROFILE_NAMES)}
    tasks = data["tasks"]
    assert isinstance(tasks, dict)
    for task_id, entry in tasks.items():
        t = task_index[task_id]
        for uav, profile, sensor in zip(entry["uavs"], entry["profiles"], entry["sensors"]):
            u = uav_index[uav]
            genomes.assign[0, t, u] = True
            genomes.path_profile[0, t, u] = profile_index[profile]
            genomes.sensor[0, t, u] = sensor_index[sensor]
    order = data["order"]
    assert isinstance(order, list)
    genomes.order[0] = [task_index[t] for t in order]
    gcs = data["gcs"]
    returns = data["return_profiles"]
    assert isinstance(gcs, dict) and isinstance(returns, dict)
    for uav, u in uav_index.items():
        genomes.gcs[0, u] = gcs_index[gcs[uav]]
        genomes.return_profile[0, u] = profile_index[returns[uav]]
    return genomes


def plan_from_dict(mission: Mission, data: object, source: str) -> Genomes:
    """Check a parsed `wrnsga-plan/1` document against `mission`; a `Genomes` batch of one.

    Raises `PlanError(source, problems)` listing every problem by JSON path: wrong format,
    unknown task, UAV, GCS, profile or sensor ids, `order` not a permutation of all task ids, a
    task with no UAV (or more than one on a single-UAV task), `profiles`/`sensors` lengths
    that differ from `uavs`, a UAV listed twice on a task, `gcs`/`return_profiles` missing a UAV.
    """
    if not isinstance(data, dict):
        kind = "an array" if isinstance(data, list) else type(data).__name__
        raise PlanError(source, [Problem("", f"expected a JSON object at the top level, got {kind}")])
    problems = non_finite_problems(data)
    found, _ = schema_problems("plan.schema.json", data)
    problems += found
    problems += _semantic_problems(mission, data)
    if problems:
        raise PlanError(source, problems)
    return _build(mission, data)


def load_plan(mission: Mission, path: str | Path) -> Genomes:
    """Read and check a plan file for `mission`; raises `PlanError` (source = the path)."""
    data, problems = read_json(path)
    if problems:
        raise PlanError(str(path), problems)
    return plan_from_dict(mission, data, str(path))


def plan_to_dict(mission: Mission, genomes: Genomes, i: int = 0) -> dict[str, object]:
    """Plan `i` of `genomes` as a `wrnsga-plan/1` document.

    Tasks are listed in mission order, each task's UAVs in mission order. Raises `PlanError`
    (source `genomes[i]`) if the arrays are not a plan of this mission.
    """
    one = genomes.take(slice(i, i + 1))
    shape = one.shape_problems(len(mission.tasks), len(mission.uavs), len(mission.ground_stations), len(mission.sensor_types))
    if shape:
        raise PlanError(f"genomes[{i}]", [Problem("", message) for message in shape])
    uav_ids, sensor_types, gcs_ids = mission.uav_ids, mission.sensor_types, mission.gcs_ids
    tasks: dict[str, object] = {}
    for t, task in enumerate(mission.tasks):
        assigned = np.flatnonzero(one.assign[0, t])
        tasks[task.id] = {
            "uavs": [uav_ids[u] for u in assigned],
            "profiles": [PROFILE_NAMES[int(one.path_profile[0, t, u])] for u in assigned],
            "sensors": [sensor_types[int(one.sensor[0, t, u])] for u in assigned],
        }
    return {
        "format": PLAN_FORMAT,
        "tasks": tasks,
        "order": [mission.task_ids[int(t)] for t in one.order[0]],
        "gcs": {uav_ids[u]: gcs_ids[int(g)] for u, g in enumerate(one.gcs[0])},
        "return_profiles": {uav_ids[u]: PROFILE_NAMES[int(p)] for u, p in enumerate(one.return_profile[0])},
    }


def write_plan(mission: Mission, genomes: Genomes, path: str | Path, i: int = 0) -> None:
    """Write plan `i` of `genomes` to `path` as indented JSON."""
    Path(path).write_text(json.dumps(plan_to_dict(mission, genomes, i), indent=2) + "\n", encoding="utf-8")
