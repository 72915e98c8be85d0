"""Checks shared by the autopilot export tests: an exported mission flies where the plan's
route says, at the altitudes of its flight profiles and tasks, and never into a no-fly zone.

Each check derives what it expects from the mission and the plan (profiles, task zones, bases,
NFZ polygons) or from the trajectory the fitness scores, never from the exporter's own output.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely

from common.fitness.evaluator import Fitness
from common.fitness.trajectory import plan_trajectories
from common.mission.encoding import PROFILE_NAMES, Genomes
from common.reports.autopilot import ItemRole, MavCmd, MavFrame, UavMission

FT_TO_M = 0.3048
DEG_TOL = 1e-6  # ~0.1 m of latitude: the files round to 8 decimals
ALT_TOL_M = 0.01


def task_altitude_ft(fitness: Fitness, task_id: str, uav_id: str) -> float:
    task = fitness.mission.tasks[fitness.mission.task_index(task_id)]
    uav = next(u for u in fitness.mission.uavs if u.id == uav_id)
    return task.altitude_ft if task.altitude_ft is not None else uav.profiles.min_consumption.altitude_ft


def nfz_polygons_xy(fitness: Fitness) -> list[shapely.Polygon]:
    """The mission's no-fly zones as drawn (not grown), in the local plane (NM)."""
    projection = fitness.geometry.projection
    return [shapely.Polygon(projection.to_local(np.asarray(z.ring))) for z in fitness.mission.no_fly_zones]


def assert_legs_clear(fitness: Fitness, lonlat: np.ndarray, where: str) -> None:
    """No straight piece between consecutive positions (N, 2) [lon, lat] meets a no-fly zone."""
    xy = fitness.geometry.projection.to_local(np.asarray(lonlat, dtype=float))
    for zone, nfz in zip(nfz_polygons_xy(fitness), fitness.mission.no_fly_zones):
        for k in range(len(xy) - 1):
            piece = shapely.LineString(xy[k:k + 2]) if np.any(xy[k] != xy[k + 1]) else shapely.Point(xy[k])
            assert not piece.intersects(zone), f"{where}: leg {k} -> {k + 1} enters no-fly zone {nfz.id}"


def assert_mission_follows_plan(fitness: Fitness, genomes: Genomes, i: int, missions: Sequence[UavMission]) -> None:
    """Every item of every UAV's mission is where and as high as plan i flies (see module doc)."""
    mission = fitness.mission
    projection = fitness.geometry.projection
    flights = plan_trajectories(fitness, genomes, i)
    assert [m.uav for m in missions] == [f.uav for f in flights]
    uav_index = {u.id: k for k, u in enumerate(mission.uavs)}
    for flight, exported in zip(flights, missions):
        uav = mission.uavs[uav_index[flight.uav]]
        items = exported.items
        where = f"{flight.uav}"
        assert items[0].command == MavCmd.NAV_TAKEOFF and items[-1].command == MavCmd.NAV_LAND
        base_lon, base_lat = uav.base
        base_m = float(flight.points[0, 3]) * FT_TO_M
        for item in (items[0], items[-1]):
            assert abs(item.latitude_deg - base_lat) < DEG_TOL and abs(item.longitude_deg - base_lon) < DEG_TOL
        assert abs(items[-1].altitude_m - base_m) < ALT_TOL_M
        assert abs(exported.home[2] - base_m) < ALT_TOL_M
        starts = [it.start_s for it in items]
        assert starts == sorted(starts), f"{where}: items out of time order"
        assert all(it.frame == (MavFrame.GLOBAL if it.positional else MavFrame.MISSION) for it in items)

        # Legs: their inner vertices are exactly the LEG waypoints, in order, at their altitudes.
        legs = [s for s in flight.segments if s.kind == "leg"]
        leg_items = [it for it in items if it.role == ItemRole.LEG]
        expected_unique = []
        for leg in legs:
            # A vertex repeating the one before (same x, y, z) is one waypoint.
            points = [p for k, p in enumerate(leg.points) if k == 0 or np.any(np.abs(p[1:] - leg.points[k - 1][1:]) > 1e-9)]
            cruise_ft = uav.profiles.cruise(PROFILE_NAMES.index(leg.profile)).altitude_ft
            expected_unique += [(point, leg, cruise_ft) for point in points[1:-1]]
        assert len(leg_items) == len(expected_unique), f"{where}: {len(leg_items)} leg waypoints for {len(expected_unique)} route vertices"
        for item, (point, leg, cruise_ft) in zip(leg_items, expected_unique):
            lon, lat = projection.to_lonlat(point[1:3])
            assert abs(item.longitude_deg - lon) < DEG_TOL and abs(item.latitude_deg - lat) < DEG_TOL, where
            assert abs(item.altitude_m - point[3] * FT_TO_M) < ALT_TOL_M, where
            ends_ft = [leg.points[0, 3], leg.points[-1, 3], cruise_ft]
            assert min(ends_ft) * FT_TO_M - ALT_TOL_M <= item.altitude_m <= max(ends_ft) * FT_TO_M + ALT_TOL_M
        # A leg flown level between two waypoints is flown at its profile's altitude.
        for (a, (pa, leg_a, cruise_ft)), (b, (pb, leg_b, _)) in zip(
                zip(leg_items, expected_unique), zip(leg_items[1:], expected_unique[1:])):
            if leg_a is leg_b and abs(a.altitude_m - b.altitude_m) < 1e-9:
                assert abs(a.altitude_m - cruise_ft * FT_TO_M) < ALT_TOL_M, f"{where}: level flight off the profile"

        # Tasks: at the task's altitude; a Point's loiter on the point; a line's vertices on
        # the line; a survey inside the zone; each task's time as long as the plan says.
        for segment in (s for s in flight.segments if s.kind == "task"):
            task = mission.tasks[mission.task_index(segment.task)]
            own = [it for it in items if it.task == task.id and it.role in (ItemRole.TASK_PATH, ItemRole.TASK_LOITER)]
            assert own, f"{where}: no item for task {task.id}"
            altitude_m = task_altitude_ft(fitness, task.id, flight.uav) * FT_TO_M
            assert all(abs(it.altitude_m - altitude_m) < ALT_TOL_M for it in own), f"{where}: {task.id} altitude"
            start_s, end_s = float(segment.points[0, 0]), float(segment.points[-1, 0])
            assert abs(own[0].start_s - start_s) < 1e-6 and abs(own[-1].end_s - end_s) < 1e-3, f"{where}: {task.id} times"
            lonlat = np.array([[it.longitude_deg, it.latitude_deg] for it in own])
            if task.zone.type == "Point":
                assert len(own) == 1 and own[0].command == MavCmd.NAV_LOITER_TIME
                assert np.all(np.abs(lonlat - task.zone.coordinates[0]) < DEG_TOL)
                assert abs(own[0].params[0] - (end_s - start_s)) < 1e-6
            elif task.zone.type == "LineString":
                assert np.allclose(lonlat, np.asarray(task.zone.coordinates), atol=DEG_TOL)
            else:
                zone = shapely.Polygon(task.zone.coordinates).buffer(DEG_TOL)
                assert all(zone.covers(shapely.Point(p)) for p in lonlat), f"{where}: survey leaves {task.id}"
                assert np.all(np.abs(lonlat[0] - task.zone.entry) < DEG_TOL)
                assert np.all(np.abs(lonlat[-1] - task.zone.entry) < DEG_TOL)

        # Airborne waits: a loiter as long as the wait, where and as high as the UAV waits.
        waits = [s for s in flight.segments if s.kind == "wait"]
        wait_items = [it for it in items if it.role == ItemRole.WAIT]
        assert len(wait_items) == len(waits)
        for item, wait in zip(wait_items, waits):
            assert abs(item.params[0] - (wait.points[-1, 0] - wait.points[0, 0])) < 1e-6
            assert abs(item.altitude_m - wait.points[0, 3] * FT_TO_M) < ALT_TOL_M

        path = [[base_lon, base_lat]] + [[it.longitude_deg, it.latitude_deg] for it in items if it.positional]
        assert_legs_clear(fitness, np.asarray(path), where)
