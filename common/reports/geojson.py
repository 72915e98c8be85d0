"""A plan's routes as GeoJSON (RFC 7946): one LineString Feature per used UAV, [lon, lat] via
the mission's projection, altitude (ft MSL) as a third coordinate, times and profiles in the
properties so that ordinary GIS tools can show and filter them."""
from __future__ import annotations

from common.mission.encoding import Genomes
from common.fitness.evaluator import Fitness
from common.fitness.trajectory import UavTrajectory, plan_trajectories

__all__ = ["GEOJSON_FORMAT", "trajectory_feature", "plan_feature_collection"]

GEOJSON_FORMAT = "wrnsga-routes/1"


def _rounded(values: list[float], digits: int) -> list[float]:
    return [round(float(v), digits) for v in values]


def trajectory_feature(fitness: Fitness, flight: UavTrajectory) -> dict[str, object]:
    """One UAV's flight as a GeoJSON Feature: LineString [lon, lat, alt_ft]; properties: uav,
    gcs, takeoff_s, landing_s, times_s (one per vertex, s since mission start) and the legs
    (task flown to, profile, departure and arrival s) and tasks (start and end s)."""
    points = flight.points
    lonlat = fitness.geometry.projection.to_lonlat(points[:, 1:3])
    coordinates = [[round(float(lon), 7), round(float(lat), 7), round(float(z), 1)]
                   for (lon, lat), z in zip(lonlat, points[:, 3])]
    legs = [
        {"to": s.task or "base", "profile": s.profile, "departure_s": float(s.points[0, 0]),
         "arrival_s": float(s.points[-1, 0])}
        for s in flight.segments if s.kind == "leg"
    ]
    tasks = [
        {"task": s.task, "start_s": float(s.points[0, 0]), "end_s": float(s.points[-1, 0])}
        for s in flight.segments if s.kind == "task"
    ]
    waits = [
        {"after": s.task, "start_s": float(s.points[0, 0]), "end_s": float(s.points[-1, 0])}
        for s in flight.segments if s.kind == "wait"
    ]
    return {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": coordinates},
        "properties": {
            "uav": flight.uav,
            "gcs": flight.gcs,
            "takeoff_s": flight.takeoff_s,
            "landing_s": flight.landing_s,
            "profiles": [leg["profile"] for leg in legs],
            "legs": legs,
            "tasks": tasks,
            "waits": waits,
            "times_s": _rounded(list(points[:, 0]), 1),
            "altitude_unit": "ft MSL",
        },
    }


def plan_feature_collection(fitness: Fitness, genomes: Genomes, i: int = 0,
                            properties: dict[str, object] | None = None) -> dict[str, object]:
    """Plan i's routes as a FeatureCollection; `properties` (e.g. the plan's index and
    objectives) are stored as the collection's foreign member `properties`."""
    flights = plan_trajectories(fitness, genomes, i)
    return {
        "type": "FeatureCollection",
        "features": [trajectory_feature(fitness, flight) for flight in flights],
        "properties": {"format": GEOJSON_FORMAT, "mission": fitness.mission.name, **(properties or {})},
    }
