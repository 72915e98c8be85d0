"""The check every autopilot export passes before anything is written (docs/EXPORTS.md, "What
an export checks"): the plan re-scored against the mission it is exported with, every straight
piece the exported items fly (legs, task lines, survey lanes, loiters' approaches) against the
no-fly zones grown by their margin, and every item's altitude against the terrain.

The model's own checks (docs/MODEL.md, section 5) score the flight the fitness times; this one
reads the items QGC, WPL and KML files are written from, so that what leaves the planner is
what was checked, whatever the exporter added (survey lanes, the take-off climb-out).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from common.fitness.evaluator import FAMILIES, Fitness
from common.mission.encoding import Genomes
from common.reports.autopilot import METRES_PER_FOOT, ItemRole, MissionItem, UavMission

__all__ = ["EDGE_TOLERANCE_NM", "TERRAIN_TOLERANCE_FT", "FlightCheck", "FlightProblem", "check_flights"]

# Routes run along the grown zones' edges and through their vertices; a round trip through
# latitude and longitude moves a point by far less than this (1e-4 NM is 0.19 m).
EDGE_TOLERANCE_NM = 1e-4
# Items are placed at altitudes interpolated in floats; landing is at the terrain itself.
TERRAIN_TOLERANCE_FT = 1.0
# Families whose violation makes a flight unsafe to hand to an autopilot whatever the operator
# intends, and why.
_UNSAFE = {"path": "it flies through a no-fly zone or has no route", "ground": "it flies under the terrain"}
# DE-9IM: the open segment meets the zone's interior.
_CROSSES_INTERIOR = "T********"


@dataclass(frozen=True, slots=True)
class FlightProblem:
    """Why a plan is refused: the UAV and the mission item (MAVLink sequence number, item k of
    `UavMission.items` being k + 1) where one is at fault, what that item is, the no-fly zone
    it enters (if that is the fault) and what is wrong."""

    uav: str | None
    item: int | None
    what: str
    zone: str | None
    message: str

    def __str__(self) -> str:
        where = f"UAV '{self.uav}'" if self.uav is not None else "plan"
        if self.item is not None:
            where += f", mission item {self.item} ({self.what})"
        elif self.what:
            where += f" ({self.what})"
        return f"{where}: {self.message}"


@dataclass(frozen=True, slots=True)
class FlightCheck:
    """The outcome: problems refuse the export; warnings are said and the export goes on."""

    problems: tuple[FlightProblem, ...]
    warnings: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.problems


def _describe(fitness: Fitness, item: MissionItem, previous: MissionItem | None) -> str:
    """What the straight piece ending at `item` is, as a user reads the plan."""
    task = item.task
    if item.role is ItemRole.TAKEOFF:
        return "take-off"
    if item.role is ItemRole.LAND:
        return "landing at the base"
    if item.role is ItemRole.LEG:
        return f"leg to task '{task}'" if task is not None else "leg home"
    if item.role is ItemRole.WAIT:
        return f"wait after task '{task}'"
    within = previous is not None and previous.task == task and previous.role in (ItemRole.TASK_PATH, ItemRole.TASK_LOITER)
    if not within:
        return f"entry of task '{task}'"
    zone_type = fitness.mission.tasks[fitness.mission.task_index(str(task))].zone.type if task is not None else ""
    if item.role is ItemRole.TASK_LOITER:
        return f"loiter of task '{task}'"
    return {"LineString": f"line of task '{task}'", "Polygon": f"survey lane of task '{task}'"}.get(zone_type, f"task '{task}'")


def _shrunk_zones(fitness: Fitness) -> list[shapely.Polygon]:
    """The grown zones shrunk by `EDGE_TOLERANCE_NM`, prepared for many tests."""
    zones = [zone.buffer(-EDGE_TOLERANCE_NM) for zone in fitness.geometry.grown_nfz]
    for zone in zones:
        shapely.prepare(zone)
    return zones


def _zone_checks(fitness: Fitness, flight: UavMission, zones: list[shapely.Polygon]) -> list[FlightProblem]:
    """Every straight piece between positional items (from home on) against `zones` (the grown
    zones, `_shrunk_zones`): a piece enters a zone when its interior meets the zone's."""
    if not zones:
        return []
    geometry = fitness.geometry
    ids = [n.id for n in fitness.mission.no_fly_zones]
    margin = fitness.mission.settings.nfz_margin_nm
    grown = f"grown by its {margin:g} NM margin" if margin > 0 else "(margin 0)"
    to_xy = geometry.projection.to_local
    home_lat, home_lon, _ = flight.home
    previous_xy = to_xy(np.array([home_lon, home_lat]))
    previous_item: MissionItem | None = None
    problems: list[FlightProblem] = []
    for k, item in enumerate(flight.items):
        if not item.positional:
            continue
        xy = to_xy(np.array([item.longitude_deg, item.latitude_deg]))
        # A climb or a loiter over one point is a point: inside or not.
        still = bool(np.allclose(xy, previous_xy, rtol=0.0, atol=1e-12))
        piece = shapely.Point(xy) if still else shapely.LineString([previous_xy, xy])
        for zone, zone_id in zip(zones, ids):
            if shapely.contains_properly(zone, piece) if still else shapely.relate_pattern(piece, zone, _CROSSES_INTERIOR):
                a_lon, a_lat = geometry.projection.to_lonlat(previous_xy)
                problems.append(FlightProblem(
                    flight.uav, k + 1, _describe(fitness, item, previous_item), zone_id,
                    f"the segment ({float(a_lon):.5f}, {float(a_lat):.5f}) -> ({item.longitude_deg:.5f}, "
                    f"{item.latitude_deg:.5f}) enters no-fly zone '{zone_id}' {grown}",
                ))
        previous_xy, previous_item = xy, item
    return problems


def _terrain_checks(fitness: Fitness, flight: UavMission) -> list[FlightProblem]:
    """Every positional item at or above the mission's terrain (sea level without one)."""
    items = [(k, item) for k, item in enumerate(flight.items) if item.positional]
    if not items:
        return []
    lonlat = np.array([[item.longitude_deg, item.latitude_deg] for _, item in items])
    ground_ft = fitness.terrain.elevation_ft(lonlat)
    problems: list[FlightProblem] = []
    previous: MissionItem | None = None
    for (k, item), ground in zip(items, ground_ft):
        altitude_ft = item.altitude_m / METRES_PER_FOOT
        if altitude_ft < float(ground) - TERRAIN_TOLERANCE_FT:
            problems.append(FlightProblem(
                flight.uav, k + 1, _describe(fitness, item, previous), None,
                f"its altitude {item.altitude_m:.1f} m AMSL is below the terrain there ({float(ground) * METRES_PER_FOOT:.1f} m)",
            ))
        previous = item
    return problems


def check_flights(fitness: Fitness, genomes: Genomes, i: int, flights: list[UavMission],
                  claimed_valid: bool | None = None) -> FlightCheck:
    """Check plan i of `genomes`, exported as `flights` (`plan_missions`), against the mission
    of `fitness`. Refused: a plan that the re-scoring finds breaking `path` or `ground`; a plan
    claimed valid (`claimed_valid`, front.json's `valid`) that the mission finds invalid; any
    item's straight piece entering a grown no-fly zone; any item under the terrain. Warned: a
    plan breaking other constraints (exported as planned), and a mission without terrain."""
    problems: list[FlightProblem] = []
    warnings: list[str] = []
    violations = fitness.evaluate(genomes).violations[i]
    broken = {family: int(n) for family, n in zip(FAMILIES, violations) if n}
    named = ", ".join(f"{family} ({n})" for family, n in broken.items())
    unsafe = [why for family, why in _UNSAFE.items() if family in broken]
    if unsafe:
        problems.append(FlightProblem(None, None, "re-scored against the mission", None,
                                      f"it breaks {named}: {' and '.join(unsafe)}"))
    elif broken and claimed_valid:
        problems.append(FlightProblem(None, None, "re-scored against the mission", None,
                                      f"the front says it is valid, the mission finds it breaks {named}: "
                                      f"was it solved against another mission?"))
    elif broken:
        warnings.append(f"the plan breaks {named} (see `wrnsga evaluate`); its flights are exported as planned")
    zones = _shrunk_zones(fitness)
    for flight in flights:
        problems += _zone_checks(fitness, flight, zones)
        problems += _terrain_checks(fitness, flight)
    if fitness.mission.terrain is None:
        warnings.append("the mission has no terrain: altitudes are from sea level (take-off and landing at 0 m AMSL); "
                        "give `mission build` a --dem for altitudes above the real ground")
    return FlightCheck(tuple(problems), tuple(warnings))
