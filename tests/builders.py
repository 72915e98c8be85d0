"""Small missions and plans built in code, for cases whose numbers can be worked out on paper.

The default mission: one UAV based at (-3, 39.5), one Point task at (-3, 40.5) and one GCS at
(-3, 40.0). The projection is centred on their mean (-3, 40), so base and task lie on its
central meridian and their distance in the plane is the great-circle one: one degree of
latitude, `ONE_DEGREE_NM`.
"""
from __future__ import annotations

import copy
import math

from common.mission.encoding import Genomes
from common.fitness.evaluator import Fitness
from common.files.mission_file import mission_from_dict
from common.mission.model import Mission
from common.files.plan_file import plan_from_dict
from common.geometry.projection import EARTH_RADIUS_NM

ONE_DEGREE_NM = EARTH_RADIUS_NM * math.radians(1.0)

CLIMB = {"speed_kn": 100.0, "rate_ft_min": 1000.0, "fuel_kg_h": 60.0}
DESCENT = {"speed_kn": 120.0, "rate_ft_min": 2000.0, "fuel_kg_h": 20.0}
MIN_CONSUMPTION = {"speed_kn": 120.0, "altitude_ft": 10000.0, "fuel_kg_h": 30.0}
MAX_SPEED = {"speed_kn": 200.0, "altitude_ft": 6000.0, "fuel_kg_h": 90.0}
EOIR = {"type": "EOIR", "fuel_kg_h": 6.0, "cost_per_h": 50.0}


def uav(uid: str = "u1", base: tuple[float, float] = (-3.0, 39.5), **overrides: object) -> dict[str, object]:
    data: dict[str, object] = {
        "id": uid,
        "type": "MALE",
        "base": list(base),
        "fuel_kg": 500.0,
        "cost_per_h": 1000.0,
        "max_flight_time_h": 20.0,
        "range_nm": 1000.0,
        "max_altitude_ft": 25000.0,
        "sensors": [dict(EOIR)],
        "profiles": {
            "climb": dict(CLIMB),
            "descent": dict(DESCENT),
            "min_consumption": dict(MIN_CONSUMPTION),
            "max_speed": dict(MAX_SPEED),
        },
    }
    data.update(overrides)
    return data


def task(tid: str = "t1", at: tuple[float, float] = (-3.0, 40.5), **overrides: object) -> dict[str, object]:
    data: dict[str, object] = {
        "id": tid,
        "kind": "photograph",
        "zone": {"type": "Point", "coordinates": list(at)},
        "sensors": ["EOIR"],
        "duration_s": 1200.0,
    }
    data.update(overrides)
    return data


def station(gid: str = "g1", at: tuple[float, float] = (-3.0, 40.0), **overrides: object) -> dict[str, object]:
    data: dict[str, object] = {
        "id": gid,
        "position": list(at),
        "max_uavs": 4,
        "uav_types": ["MALE"],
        "range_nm": 200.0,
    }
    data.update(overrides)
    return data


def mission_dict(**overrides: object) -> dict[str, object]:
    data: dict[str, object] = {
        "format": "wrnsga-mission/1",
        "name": "hand-computed",
        "uavs": [uav()],
        "ground_stations": [station()],
        "tasks": [task()],
    }
    data.update(copy.deepcopy(overrides))
    return data


def build(data: dict[str, object]) -> Mission:
    return mission_from_dict(data, "<test>")


def walled_in_mission() -> Mission:
    """The default task inside four thin no-fly zones (0.1 NM margin): no route reaches it, so
    each of its two legs (from and to the base) breaks `path`."""
    walls = [
        [[-3.1, 40.4], [-2.9, 40.4], [-2.9, 40.42], [-3.1, 40.42], [-3.1, 40.4]],
        [[-3.1, 40.58], [-2.9, 40.58], [-2.9, 40.6], [-3.1, 40.6], [-3.1, 40.58]],
        [[-3.1, 40.4], [-3.08, 40.4], [-3.08, 40.6], [-3.1, 40.6], [-3.1, 40.4]],
        [[-2.92, 40.4], [-2.9, 40.4], [-2.9, 40.6], [-2.92, 40.6], [-2.92, 40.4]],
    ]
    zones = [{"id": f"w{i}", "polygon": {"type": "Polygon", "coordinates": [ring]}} for i, ring in enumerate(walls)]
    return build(mission_dict(no_fly_zones=zones, settings={"nfz_margin_nm": 0.1}))


def plan(mission: Mission, tasks: dict[str, tuple[list[str], list[str], list[str]]], order: list[str],
         gcs: dict[str, str] | None = None, returns: dict[str, str] | None = None) -> Genomes:
    """A one-plan batch from task -> (uavs, profiles, sensors), the order and per-UAV genes."""
    data = {
        "format": "wrnsga-plan/1",
        "tasks": {t: {"uavs": u, "profiles": p, "sensors": s} for t, (u, p, s) in tasks.items()},
        "order": order,
        "gcs": gcs or {u.id: mission.ground_stations[0].id for u in mission.uavs},
        "return_profiles": returns or {u.id: "min" for u in mission.uavs},
    }
    return plan_from_dict(mission, data, "<test plan>")


def report(mission: Mission, genomes: Genomes) -> dict[str, object]:
    return Fitness.of(mission).timeline(genomes, 0)
