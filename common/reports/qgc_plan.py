"""A UAV's autopilot mission as a QGroundControl `.plan` file (JSON; QGroundControl's
developer guide, "Plan File Format": plan version 1, mission version 2, geoFence version 2,
rallyPoints version 2), the mission's no-fly zones as exclusion fences (docs/EXPORTS.md)."""
from __future__ import annotations

import json
import math
from enum import IntEnum
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from common.atomic import write_text_atomic
from common.mission.model import Mission
from common.reports.autopilot import MavFrame, MissionItem, UavMission, file_names

__all__ = [
    "PLAN_FILE_VERSION",
    "MISSION_VERSION",
    "GEOFENCE_VERSION",
    "FENCE_POLYGON_VERSION",
    "RALLY_POINTS_VERSION",
    "MAV_TYPE_FIXED_WING",
    "Firmware",
    "AltitudeMode",
    "simple_item",
    "geofence",
    "plan_document",
    "write_plan_files",
]

PLAN_FILE_VERSION = 1
MISSION_VERSION = 2
GEOFENCE_VERSION = 2
FENCE_POLYGON_VERSION = 1
# Version 2 (points as [lat, lon, alt] relative to home) is what every QGroundControl release
# reads; the exports carry no rally point, so nothing is lost by not using version 3's frames.
RALLY_POINTS_VERSION = 2
# MAV_TYPE of the mission's UAVs: the paper's MALE, HALE, UCAV and URAV are fixed wings.
MAV_TYPE_FIXED_WING = 1


class Firmware(IntEnum):
    """MAV_AUTOPILOT values a plan can be written for (mission.firmwareType)."""

    GENERIC = 0
    ARDUPILOT = 3
    PX4 = 12


class AltitudeMode(IntEnum):
    """QGroundControl's AltitudeMode of an item (QGroundControlQmlGlobal::AltMode). The exports
    write ABSOLUTE (MAV_FRAME_GLOBAL, metres AMSL) only."""

    MIXED = 0
    RELATIVE = 1
    ABSOLUTE = 2
    CALC_ABOVE_TERRAIN = 3
    TERRAIN_FRAME = 4
    NONE = 5


def _json_number(value: float) -> float | None:
    """NaN (MAVLink's "use the current value") as JSON null, as QGroundControl writes it."""
    return None if math.isnan(value) else round(float(value), 8)


def simple_item(item: MissionItem, jump_id: int) -> dict[str, object]:
    """One mission item as a QGroundControl SimpleItem: params are MISSION_ITEM's param1-4,
    x (latitude deg), y (longitude deg), z (altitude m AMSL in MAV_FRAME_GLOBAL). Items with a
    position also carry QGroundControl's own Altitude (m, as in params[6]), AltitudeMode and
    AMSLAltAboveTerrain (null: only the CALC_ABOVE_TERRAIN mode uses it)."""
    params: list[float | None] = [_json_number(p) for p in item.params]
    if item.positional:
        params += [round(item.latitude_deg, 8), round(item.longitude_deg, 8), round(item.altitude_m, 2)]
    else:
        params += [0, 0, 0]
    document: dict[str, object] = {
        "type": "SimpleItem",
        "autoContinue": True,
        "command": int(item.command),
        "doJumpId": jump_id,
        "frame": int(item.frame),
        "params": params,
    }
    if item.positional:
        assert item.frame == MavFrame.GLOBAL, "the exports write absolute altitudes only"
        document["Altitude"] = round(item.altitude_m, 2)
        document["AltitudeMode"] = int(AltitudeMode.ABSOLUTE)
        document["AMSLAltAboveTerrain"] = None
    return document


def geofence(mission: Mission) -> dict[str, object]:
    """The mission's no-fly zones (as drawn, without the planning margin) as exclusion polygons:
    [lat, lon] vertices, clockwise as the format asks, the closing vertex left out."""
    polygons = []
    for zone in mission.no_fly_zones:
        # sign -1: exterior clockwise in (lon, lat), that is on a north-up map.
        ring = orient(shapely.Polygon(zone.ring), sign=-1.0).exterior.coords
        vertices = np.asarray(ring)[:-1]
        polygons.append({
            "inclusion": False,
            "polygon": [[round(float(lat), 8), round(float(lon), 8)] for lon, lat in vertices],
            "version": FENCE_POLYGON_VERSION,
        })
    return {"circles": [], "polygons": polygons, "version": GEOFENCE_VERSION}


def plan_document(mission: Mission, flight: UavMission, firmware: Firmware = Firmware.GENERIC) -> dict[str, object]:
    """The `.plan` document of one UAV: its items numbered from doJumpId 1 (the same numbers as
    its WPL file's lines), the base as plannedHomePosition [lat, lon, alt m AMSL], cruise and
    hover speed its min_consumption speed (m/s), the NFZs as geofence, no rally point."""
    lat, lon, alt_m = flight.home
    return {
        "fileType": "Plan",
        "version": PLAN_FILE_VERSION,
        "groundStation": "QGroundControl",
        "mission": {
            "version": MISSION_VERSION,
            "firmwareType": int(firmware),
            "vehicleType": MAV_TYPE_FIXED_WING,
            "globalPlanAltitudeMode": int(AltitudeMode.ABSOLUTE),
            "cruiseSpeed": round(flight.cruise_speed_m_s, 3),
            "hoverSpeed": round(flight.cruise_speed_m_s, 3),
            "plannedHomePosition": [round(lat, 8), round(lon, 8), round(alt_m, 2)],
            "items": [simple_item(item, k) for k, item in enumerate(flight.items, start=1)],
        },
        "geoFence": geofence(mission),
        "rallyPoints": {"points": [], "version": RALLY_POINTS_VERSION},
    }


def write_plan_files(directory: Path, mission: Mission, flights: list[UavMission],
                     firmware: Firmware = Firmware.GENERIC) -> list[Path]:
    """Write `<uav>.plan` for every mission into `directory` (created if missing), each
    atomically; returns the paths in mission order."""
    paths = []
    for flight, name in zip(flights, file_names(flights, ".plan")):
        text = json.dumps(plan_document(mission, flight, firmware), indent=2, allow_nan=False) + "\n"
        paths.append(write_text_atomic(Path(directory) / name, text))
    return paths
