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
        for (a, (_, leg_a, cruise_ft)), (b, (_, leg_b, _)) in zip(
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
            assert own[0].command == MavCmd.NAV_WAYPOINT, f"{where}: {task.id} starts with a waypoint at its entry"
            if task.zone.type == "Point":
                assert [it.command for it in own] == [MavCmd.NAV_WAYPOINT, MavCmd.NAV_LOITER_TIME]
                assert np.all(np.abs(lonlat - task.zone.coordinates[0]) < DEG_TOL)
                assert abs(own[1].params[0] - (end_s - start_s)) < 1e-6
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

        # Speeds: the speed in force on the way to each item (the last DO_CHANGE_SPEED before
        # it) is the model's: the task's (min_consumption) inside a task and while waiting,
        # else climb or descent speed while the altitude changes, else the leg's profile.
        u = uav_index[flight.uav]
        speed_m_s, previous_m, previous_task = None, base_m, None
        for item in items[1:]:
            if item.command == MavCmd.DO_CHANGE_SPEED:
                speed_m_s = item.params[1]
                continue
            inside_task = item.role in (ItemRole.TASK_LOITER, ItemRole.WAIT) or (
                item.role == ItemRole.TASK_PATH and previous_task == item.task)
            if inside_task:
                expected_kn = uav.profiles.min_consumption.speed_kn
            elif item.altitude_m > previous_m + 1e-6:
                expected_kn = uav.profiles.climb.speed_kn
            elif item.altitude_m < previous_m - 1e-6:
                expected_kn = uav.profiles.descent.speed_kn
            else:
                gene = (int(genomes.return_profile[i][u]) if item.task is None
                        else int(genomes.path_profile[i][mission.task_index(item.task), u]))
                expected_kn = uav.profiles.cruise(gene).speed_kn
            assert speed_m_s is not None and abs(speed_m_s - expected_kn * 1852 / 3600) < 1e-6, \
                f"{where}: flies to item {item.role.value} {item.task} at {speed_m_s} m/s, not {expected_kn} kn"
            previous_m = item.altitude_m
            previous_task = item.task if item.role in (ItemRole.TASK_PATH, ItemRole.TASK_LOITER) else None

        path = [[base_lon, base_lat]] + [[it.longitude_deg, it.latitude_deg] for it in items if it.positional]
        assert_legs_clear(fitness, np.asarray(path), where)


# --- QGroundControl's plan format, from its developer guide ("Plan File Format") -------------

MAV_CMDS = {16: "NAV_WAYPOINT", 19: "NAV_LOITER_TIME", 20: "NAV_RETURN_TO_LAUNCH", 21: "NAV_LAND",
            22: "NAV_TAKEOFF", 178: "DO_CHANGE_SPEED"}
MAV_AUTOPILOT = {0, 3, 12}  # generic, ArduPilot, PX4
MAV_FRAMES = {0, 2, 3}  # GLOBAL (AMSL), MISSION (no position), GLOBAL_RELATIVE_ALT


def _number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _lat_lon(pair: object) -> bool:
    return (isinstance(pair, list) and len(pair) >= 2 and all(_number(v) for v in pair)
            and -90 <= pair[0] <= 90 and -180 <= pair[1] <= 180)


def plan_format_problems(document: object) -> list[str]:
    """What in `document` (a parsed .plan) breaks the documented format: the required keys and
    their types at every level, the documented versions, SimpleItem fields (7 params with
    latitude, longitude and altitude in params 5-7, doJumpId numbered from 1, known commands and
    frames, QGroundControl's Altitude / AltitudeMode / AMSLAltAboveTerrain all or none), geofence
    polygons of [lat, lon] vertices wound clockwise and rally points."""
    problems: list[str] = []

    def need(ok: bool, message: str) -> None:
        if not ok:
            problems.append(message)

    if not isinstance(document, dict):
        return ["the document is not a JSON object"]
    need(document.get("fileType") == "Plan", "fileType must be \"Plan\"")
    need(document.get("version") == 1, "version must be 1")
    need(isinstance(document.get("groundStation"), str), "groundStation must be a string")
    mission = document.get("mission")
    if not isinstance(mission, dict):
        return problems + ["mission must be an object"]
    need(mission.get("version") == 2, "mission.version must be 2")
    need(mission.get("firmwareType") in MAV_AUTOPILOT, "mission.firmwareType must be a MAV_AUTOPILOT value")
    need(isinstance(mission.get("vehicleType"), int), "mission.vehicleType must be a MAV_TYPE value")
    need(isinstance(mission.get("globalPlanAltitudeMode"), int), "mission.globalPlanAltitudeMode must be an integer")
    for key in ("cruiseSpeed", "hoverSpeed"):
        need(_number(mission.get(key)) and mission.get(key) > 0, f"mission.{key} must be a positive number")
    home = mission.get("plannedHomePosition")
    need(_lat_lon(home) and len(home) == 3, "mission.plannedHomePosition must be [lat, lon, alt]")
    items = mission.get("items")
    if not isinstance(items, list) or not items:
        return problems + ["mission.items must be a non-empty list"]
    for k, item in enumerate(items):
        where = f"mission.items[{k}]"
        if not isinstance(item, dict):
            problems.append(f"{where} is not an object")
            continue
        need(item.get("type") == "SimpleItem", f"{where}.type must be SimpleItem")
        need(isinstance(item.get("autoContinue"), bool), f"{where}.autoContinue must be a boolean")
        need(item.get("command") in MAV_CMDS, f"{where}.command {item.get('command')!r} is not a command the exports use")
        need(item.get("doJumpId") == k + 1, f"{where}.doJumpId must be {k + 1}")
        need(item.get("frame") in MAV_FRAMES, f"{where}.frame {item.get('frame')!r} is not a MAV_FRAME the exports use")
        params = item.get("params")
        if not (isinstance(params, list) and len(params) == 7 and all(p is None or _number(p) for p in params)):
            problems.append(f"{where}.params must be 7 numbers or nulls")
            continue
        altitude_keys = [key in item for key in ("Altitude", "AltitudeMode", "AMSLAltAboveTerrain")]
        need(all(altitude_keys) or not any(altitude_keys), f"{where}: Altitude, AltitudeMode, AMSLAltAboveTerrain: all or none")
        if item.get("frame") != 2:
            need(_lat_lon(params[4:6]), f"{where}.params[4:6] must be latitude and longitude")
            need(_number(params[6]), f"{where}.params[6] must be the altitude")
            if all(altitude_keys):
                need(item["Altitude"] == params[6], f"{where}.Altitude must equal params[6]")
                need(isinstance(item["AltitudeMode"], int), f"{where}.AltitudeMode must be an integer")
                need(item["AMSLAltAboveTerrain"] is None or _number(item["AMSLAltAboveTerrain"]),
                     f"{where}.AMSLAltAboveTerrain must be a number or null")
    fence = document.get("geoFence")
    if not isinstance(fence, dict):
        return problems + ["geoFence must be an object"]
    need(fence.get("version") == 2, "geoFence.version must be 2")
    need(isinstance(fence.get("circles"), list), "geoFence.circles must be a list")
    for k, polygon in enumerate(fence.get("polygons", None) or []):
        where = f"geoFence.polygons[{k}]"
        need(isinstance(polygon.get("inclusion"), bool), f"{where}.inclusion must be a boolean")
        need(polygon.get("version") == 1, f"{where}.version must be 1")
        vertices = polygon.get("polygon")
        if not (isinstance(vertices, list) and len(vertices) >= 3 and all(_lat_lon(v) and len(v) == 2 for v in vertices)):
            problems.append(f"{where}.polygon must be 3 or more [lat, lon] vertices")
            continue
        ring = shapely.LinearRing([(lon, lat) for lat, lon in vertices])
        need(not ring.is_ccw, f"{where}.polygon must be wound clockwise")
    need(isinstance(fence.get("polygons"), list), "geoFence.polygons must be a list")
    rally = document.get("rallyPoints")
    need(isinstance(rally, dict) and isinstance(rally.get("points"), list) and isinstance(rally.get("version"), int),
         "rallyPoints must be {points: [...], version: N}")
    return problems
