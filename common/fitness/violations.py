"""Graded violations (docs/MODEL.md section 5): each family's unit, the mission's scales that
turn amounts into one total constraint violation (Deb's rule, pymoo's CV), and every violation
instance of a plan named in words from the kernel's log.
"""
from __future__ import annotations

from typing import TypedDict

import numpy as np

from common.fitness import kernel
from common.fitness.tables import KernelTables
from common.mission.model import Mission

__all__ = ["CV_FLOOR", "FAMILY_UNITS", "ViolationInstance", "describe_log", "total_violation", "violation_scales"]

FAMILY_UNITS: tuple[str, ...] = (
    "instances", "s", "instances", "instances", "uavs", "nm", "instances",
    "ft", "ft", "nm", "kg", "s", "nm",
)
"""The unit of each family's amount, in `common.fitness.evaluator.FAMILIES` order."""

CV_FLOOR = 1e-12
"""The least total violation of an invalid plan, so that cv is 0 exactly for valid plans."""


class ViolationInstance(TypedDict):
    """One broken constraint: the tasks, UAVs and GCS it names (ids), the bound it breaks and
    the value the plan has (in `unit`; None where the family is a plain yes/no), the amount
    by which it breaks it and a sentence that says it all."""

    family: str
    tasks: list[str]
    uavs: list[str]
    gcs: list[str]
    bound: float | None
    value: float | None
    amount: float
    unit: str
    message: str


def _median(values: np.ndarray, fallback: float) -> float:
    finite = values[np.isfinite(values) & (values > 0)]
    return float(np.median(finite)) if finite.size else fallback


def violation_scales(tables: KernelTables) -> np.ndarray:
    """(13,) the amount of each family that counts as one unit of total violation: the
    mission's typical size of what the family bounds. temporal: the median task duration;
    fuel, flight_time, range, altitude: the median UAV's capacity, endurance, range and
    ceiling; gcs_range: the median GCS range; separation: the minimum separation; ground: the
    risk's ground clearance; gcs_capacity and the yes/no families: 1. A bound of 0 falls back
    to 1 of the unit (or 60 s)."""
    scales = np.ones(kernel.N_FAMILIES)
    scales[kernel.TEMPORAL] = _median(np.asarray(tables.task_duration_s), 60.0)
    scales[kernel.FUEL] = _median(np.asarray(tables.uav_fuel_kg), 1.0)
    scales[kernel.FLIGHT_TIME] = _median(np.asarray(tables.uav_max_flight_time_s), 60.0)
    scales[kernel.RANGE] = _median(np.asarray(tables.uav_range_nm), 1.0)
    scales[kernel.ALTITUDE] = _median(np.asarray(tables.uav_max_altitude_ft), 1.0)
    scales[kernel.GCS_RANGE] = _median(np.asarray(tables.gcs_range_nm), 1.0)
    scales[kernel.SEPARATION] = tables.min_separation_nm if tables.min_separation_nm > 0 else 1.0
    scales[kernel.GROUND] = tables.risk_ground_clearance_ft if tables.risk_ground_clearance_ft > 0 else 1.0
    scales.setflags(write=False)
    return scales


def total_violation(violations: np.ndarray, amounts: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """(N,) float64 cv: the sum over families of amount / scale; 0 for a valid plan and at
    least `CV_FLOOR` for an invalid one. violations (N, 13) counts, amounts (N, 13)."""
    cv = (np.asarray(amounts, dtype=np.float64) / scales).sum(axis=1)
    invalid = np.asarray(violations).sum(axis=1) > 0
    return np.where(invalid, np.maximum(cv, CV_FLOOR), 0.0)


def _s(value: float) -> str:
    return f"{value:,.0f} s"


def _uavs_of(assign: np.ndarray, mission: Mission, t: int) -> str:
    ids = [mission.uavs[u].id for u in np.flatnonzero(assign[t])]
    return f" ({', '.join(ids)})" if ids else ""


def describe_log(mission: Mission, assign: np.ndarray, start: np.ndarray, end: np.ndarray,
                 log: np.ndarray) -> list[ViolationInstance]:
    """The instances of a plan's violation log (L, `kernel.LOG_COLUMNS`) in words. assign
    (T, U) bool, start and end (T,) s: the plan's genes and schedule."""
    from common.fitness.evaluator import FAMILIES

    tasks = [t.id for t in mission.tasks]
    uav_ids = [u.id for u in mission.uavs]
    gcs_ids = [g.id for g in mission.ground_stations]
    instances: list[ViolationInstance] = []
    for row in log:
        family = int(row[kernel.LOG_FAMILY])
        which = int(row[kernel.LOG_WHICH])
        ta, tb = int(row[kernel.LOG_TASK_A]), int(row[kernel.LOG_TASK_B])
        ua, ub = int(row[kernel.LOG_UAV_A]), int(row[kernel.LOG_UAV_B])
        g = int(row[kernel.LOG_GCS])
        bound, value = float(row[kernel.LOG_BOUND]), float(row[kernel.LOG_VALUE])
        amount, at_s = float(row[kernel.LOG_AMOUNT]), float(row[kernel.LOG_AT_S])
        named_tasks = [tasks[t] for t in (ta, tb) if t >= 0]
        named_uavs = [uav_ids[u] for u in (ua, ub) if u >= 0]
        graded = True
        at = f" at {_s(at_s)}" if at_s >= 0 else ""
        if family == kernel.TEMPORAL and which == kernel.WINDOW:
            named_uavs = [uav_ids[u] for u in np.flatnonzero(assign[ta])]
            message = (f"{tasks[ta]}{_uavs_of(assign, mission, ta)} ends at {_s(value)}; its window closes at "
                       f"{_s(bound)}: {_s(amount)} late")
        elif family == kernel.TEMPORAL and which == kernel.UNSETTLED:
            message = (f"the UAVs' task orders contradict each other through shared tasks: after every pass the "
                       f"schedule still moves {tasks[ta] if ta >= 0 else 'a task'} by {_s(amount)}")
            bound, value = 0.0, amount
        elif family == kernel.TEMPORAL:
            relation = mission.time_dependencies[which].relation.value
            message = (f"{tasks[ta]} {relation} {tasks[tb]} fails by {_s(amount)}: {tasks[ta]} runs "
                       f"{_s(start[ta])}-{_s(end[ta])}, {tasks[tb]} {_s(start[tb])}-{_s(end[tb])}")
        elif family == kernel.SENSOR and ua < 0:
            message = f"nobody performs {tasks[ta]}"
            graded = False
        elif family == kernel.SENSOR:
            carried = mission.sensor_types[which] if 0 <= which < len(mission.sensor_types) else f"#{which}"
            message = f"{uav_ids[ua]} performs {tasks[ta]} with sensor {carried}, which cannot do it"
            graded = False
        elif family == kernel.VEHICLE:
            relation = mission.vehicle_dependencies[which].relation.value
            message = f"{tasks[ta]} and {tasks[tb]} must be done by {relation} UAVs, and are not"
            graded = False
        elif family == kernel.GCS_TYPE:
            message = f"{uav_ids[ua]} is flown from {gcs_ids[g]}, which cannot fly it"
            graded = False
        elif family == kernel.GCS_CAPACITY:
            message = f"{gcs_ids[g]} flies {value:.0f} UAVs; it takes {bound:.0f}: {amount:.0f} over"
        elif family == kernel.GCS_RANGE:
            message = (f"{uav_ids[ua]} flies {value:,.2f} NM from {gcs_ids[g]}{at}; its range is {bound:,.2f} NM: "
                       f"{amount:,.2f} NM beyond")
        elif family == kernel.PATH:
            leg_from = tasks[ta] if ta >= 0 else "its base"
            leg_to = tasks[tb] if tb >= 0 else "its base"
            message = f"{uav_ids[ua]}'s leg from {leg_from} to {leg_to} crosses a no-fly zone"
            graded = False
        elif family == kernel.ALTITUDE:
            message = (f"{tasks[ta]} is flown at {value:,.0f} ft; {uav_ids[ua]}'s ceiling is {bound:,.0f} ft: "
                       f"{amount:,.0f} ft above")
        elif family == kernel.GROUND:
            message = (f"{uav_ids[ua]} is at {value:,.0f} ft{at} over terrain at {bound:,.0f} ft: "
                       f"{amount:,.0f} ft below")
        elif family == kernel.SEPARATION:
            message = (f"{uav_ids[ua]} and {uav_ids[ub]} come within {value:,.3f} NM{at}; the minimum is "
                       f"{bound:,.3f} NM: {amount:,.3f} NM short")
        elif family == kernel.FUEL:
            message = f"{uav_ids[ua]} burns {value:,.1f} kg; it carries {bound:,.1f} kg: {amount:,.1f} kg over"
        elif family == kernel.FLIGHT_TIME:
            message = f"{uav_ids[ua]} flies {_s(value)}; its endurance is {_s(bound)}: {_s(amount)} over"
        else:  # RANGE
            message = f"{uav_ids[ua]} flies {value:,.1f} NM; its range is {bound:,.1f} NM: {amount:,.1f} NM over"
        instances.append({
            "family": FAMILIES[family],
            "tasks": named_tasks,
            "uavs": named_uavs,
            "gcs": [gcs_ids[g]] if g >= 0 else [],
            "bound": bound if graded else None,
            "value": value if graded else None,
            "amount": amount,
            "unit": FAMILY_UNITS[family],
            "message": message,
        })
    return instances
