"""A UAV's autopilot mission as a `QGC WPL 110` waypoint file, the plain-text mission format
that ArduPilot's Mission Planner, MAVProxy, pymavlink and QGroundControl load (MAVLink's "File
Formats" page; docs/EXPORTS.md).

Line 0 is the home position (the base, MAV_FRAME_GLOBAL, altitude m AMSL, current = 1); line k
is mission item k (the same item as doJumpId k of the UAV's `.plan`). Fields are tab-separated:
index, current, frame, command, param1-4, latitude, longitude, altitude, autocontinue. No
comment lines: pymavlink skips `#` lines, but other loaders reject them.
"""
from __future__ import annotations

import math
from pathlib import Path

from common.atomic import write_text_atomic
from common.reports.autopilot import MavCmd, MavFrame, MissionItem, UavMission, file_names

__all__ = ["WPL_HEADER", "WAYPOINTS_SUFFIX", "waypoint_line", "waypoint_text", "write_waypoint_files"]

WPL_HEADER = "QGC WPL 110"
# The extension Mission Planner and QGroundControl offer for this format.
WAYPOINTS_SUFFIX = ".waypoints"


def _number(value: float, digits: int) -> str:
    """Fixed-point text; NaN as `nan` (MAVLink's "use the current value"), which QGroundControl
    writes and pymavlink, Mission Planner and QGroundControl read."""
    return "nan" if math.isnan(value) else f"{value:.{digits}f}"


def waypoint_line(index: int, current: bool, frame: int, command: int, params: tuple[float, float, float, float],
                  latitude_deg: float, longitude_deg: float, altitude_m: float) -> str:
    """One WPL line (without its newline): latitude and longitude to 8 decimals (about 1 mm),
    params and altitude to 6."""
    fields = [str(index), "1" if current else "0", str(frame), str(command)]
    fields += [_number(p, 6) for p in params]
    fields += [_number(latitude_deg, 8), _number(longitude_deg, 8), _number(altitude_m, 6), "1"]
    return "\t".join(fields)


def _item_line(index: int, item: MissionItem) -> str:
    return waypoint_line(index, False, int(item.frame), int(item.command), item.params,
                         item.latitude_deg, item.longitude_deg, item.altitude_m)


def waypoint_text(flight: UavMission) -> str:
    """The whole WPL file of one UAV (newline-terminated lines)."""
    lat, lon, alt_m = flight.home
    lines = [WPL_HEADER,
             waypoint_line(0, True, int(MavFrame.GLOBAL), int(MavCmd.NAV_WAYPOINT), (0.0, 0.0, 0.0, 0.0), lat, lon, alt_m)]
    lines += [_item_line(k, item) for k, item in enumerate(flight.items, start=1)]
    return "\n".join(lines) + "\n"


def write_waypoint_files(directory: Path, flights: list[UavMission]) -> list[Path]:
    """Write `<uav>.waypoints` for every mission into `directory` (created if missing), each
    atomically; returns the paths in mission order."""
    return [write_text_atomic(Path(directory) / name, waypoint_text(flight))
            for flight, name in zip(flights, file_names(flights, WAYPOINTS_SUFFIX))]
