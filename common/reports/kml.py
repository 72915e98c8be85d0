"""A plan's autopilot missions as KML 2.2 for Google Earth (docs/EXPORTS.md): per UAV a Folder
with its flight as a timed gx:Track (absolute altitudes in metres AMSL) and a placemark per task
it performs (with the TimeSpan it performs it in), plus the task zones and the no-fly zones.

Written with the standard library's xml.etree: the document is a fixed, shallow tree, and the
KML test parses it back with fastkml and validates it against the OGC and Google schemas.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np

from common.atomic import write_bytes_atomic
from common.mission.model import Mission, Task
from common.reports.autopilot import ItemRole, UavMission

__all__ = ["KML_NS", "GX_NS", "DEFAULT_START", "kml_time", "kml_document", "kml_bytes", "write_kml"]

KML_NS = "http://www.opengis.net/kml/2.2"
GX_NS = "http://www.google.com/kml/ext/2.2"
# Mission time 0 when the operator gives no start: an obviously conventional date that keeps
# the output reproducible (Google Earth's time slider shows times relative to it).
DEFAULT_START = datetime(2000, 1, 1, tzinfo=timezone.utc)

ET.register_namespace("", KML_NS)
ET.register_namespace("gx", GX_NS)

# KML colours are aabbggrr. Distinct, opaque line colours for the UAVs, reused in turn.
_UAV_COLOURS = ("ff0080ff", "ffff8000", "ff00c000", "ffc000c0", "ff00ffff", "ffffff00", "ff8080ff", "ff404040")
_NFZ_LINE, _NFZ_FILL = "ff0000ff", "660000ff"
_TASK_LINE, _TASK_FILL = "ff00ff00", "4000ff00"
_TASK_ROLES = (ItemRole.TASK_PATH, ItemRole.TASK_LOITER)


def _k(tag: str) -> str:
    return f"{{{KML_NS}}}{tag}"


def _sub(parent: ET.Element, tag: str, text: str | None = None, ns: str = KML_NS) -> ET.Element:
    element = ET.SubElement(parent, f"{{{ns}}}{tag}")
    if text is not None:
        element.text = text
    return element


def kml_time(start: datetime, seconds: float) -> str:
    """Mission time (s since start) as a KML dateTime in UTC, to the millisecond."""
    moment = (start + timedelta(seconds=float(seconds))).astimezone(timezone.utc)
    return moment.strftime("%Y-%m-%dT%H:%M:%S.") + f"{moment.microsecond // 1000:03d}Z"


def _coordinates(lonlat_alt: np.ndarray) -> str:
    """KML coordinates: `lon,lat[,alt]` tuples separated by spaces (degrees, metres)."""
    return " ".join(",".join(f"{v:.8f}" if k < 2 else f"{v:.2f}" for k, v in enumerate(row)) for row in lonlat_alt)


def _style(document: ET.Element, style_id: str, line: str, width: str, fill: str | None) -> None:
    style = _sub(document, "Style")
    style.set("id", style_id)
    line_style = _sub(style, "LineStyle")
    _sub(line_style, "color", line)
    _sub(line_style, "width", width)
    if fill is not None:
        _sub(_sub(style, "PolyStyle"), "color", fill)


def _placemark(parent: ET.Element, name: str, description: str, style: str) -> ET.Element:
    placemark = _sub(parent, "Placemark")
    _sub(placemark, "name", name)
    _sub(placemark, "description", description)
    _sub(placemark, "styleUrl", f"#{style}")
    return placemark


def _ground_geometry(placemark: ET.Element, zone_type: str, lonlat: np.ndarray) -> None:
    """A zone drawn on the ground (clampToGround; lines and rings follow the terrain)."""
    if zone_type == "Point":
        _sub(_sub(placemark, "Point"), "coordinates", _coordinates(lonlat[:1]))
        return
    if zone_type == "LineString":
        line = _sub(placemark, "LineString")
        _sub(line, "tessellate", "1")
        _sub(line, "coordinates", _coordinates(lonlat))
        return
    polygon = _sub(placemark, "Polygon")
    _sub(polygon, "tessellate", "1")
    ring = _sub(_sub(polygon, "outerBoundaryIs"), "LinearRing")
    _sub(ring, "coordinates", _coordinates(lonlat))


def _task_text(task: Task) -> str:
    parts = [f"{task.kind}, {task.zone.type}", f"duration {task.duration_s:.0f} s",
             f"sensors {', '.join(task.sensors)}"]
    if task.window_s is not None:
        parts.append(f"window {task.window_s[0]:.0f}-{task.window_s[1]:.0f} s")
    if task.altitude_ft is not None:
        parts.append(f"altitude {task.altitude_ft:.0f} ft AMSL")
    return "; ".join(parts)


def _uav_folder(document: ET.Element, mission: Mission, flight: UavMission, style: str, start: datetime) -> None:
    folder = _sub(document, "Folder")
    _sub(folder, "name", flight.uav)
    _sub(folder, "description", f"GCS {flight.gcs}; take-off {flight.takeoff_s:.0f} s, landing "
                                f"{flight.landing_s:.0f} s after mission start; {len(flight.items)} mission items")
    track_mark = _placemark(folder, f"{flight.uav} flight", "the autopilot mission's path with the plan's times "
                            "(altitudes in metres above mean sea level)", style)
    track = _sub(track_mark, "Track", ns=GX_NS)
    _sub(track, "altitudeMode", "absolute")
    for time_s in flight.track[:, 0]:
        _sub(track, "when", kml_time(start, time_s))
    for _, lon, lat, alt_m in flight.track:
        _sub(track, "coord", f"{lon:.8f} {lat:.8f} {alt_m:.2f}", ns=GX_NS)
    tasks = {t.id: t for t in mission.tasks}
    for task_id in dict.fromkeys(i.task for i in flight.items if i.role in _TASK_ROLES and i.task):
        items = [i for i in flight.items if i.task == task_id and i.role in _TASK_ROLES]
        begin, end = min(i.start_s for i in items), max(i.end_s for i in items)
        mark = _sub(folder, "Placemark")
        _sub(mark, "name", f"{task_id} by {flight.uav}")
        _sub(mark, "description", f"{_task_text(tasks[task_id])}; performed {begin:.0f}-{end:.0f} s, "
                                  f"at {items[0].altitude_m:.0f} m AMSL")
        span = _sub(mark, "TimeSpan")
        _sub(span, "begin", kml_time(start, begin))
        _sub(span, "end", kml_time(start, end))
        _sub(mark, "styleUrl", f"#{style}")
        points = np.array([[i.longitude_deg, i.latitude_deg, i.altitude_m] for i in items])
        geometry = _sub(mark, "Point" if len(np.unique(points, axis=0)) == 1 else "LineString")
        _sub(geometry, "altitudeMode", "absolute")
        _sub(geometry, "coordinates", _coordinates(points[:1] if geometry.tag == _k("Point") else points))


def kml_document(mission: Mission, flights: Sequence[UavMission], title: str,
                 start: datetime = DEFAULT_START) -> ET.Element:
    """The KML tree: Document (named `title`) > styles, Folder "No-fly zones", Folder "Tasks",
    then one Folder per UAV. `start` is the calendar time of mission time 0 (timezone-aware)."""
    root = ET.Element(_k("kml"))
    document = _sub(root, "Document")
    _sub(document, "name", title)
    _sub(document, "description", f"mission {mission.name}; mission time 0 = {kml_time(start, 0.0)}")
    _style(document, "nfz", _NFZ_LINE, "2", _NFZ_FILL)
    _style(document, "task", _TASK_LINE, "2", _TASK_FILL)
    styles = {flight.uav: f"uav-{k}" for k, flight in enumerate(flights)}
    for k, flight in enumerate(flights):
        _style(document, styles[flight.uav], _UAV_COLOURS[k % len(_UAV_COLOURS)], "3", None)
    zones = _sub(document, "Folder")
    _sub(zones, "name", "No-fly zones")
    for nfz in mission.no_fly_zones:
        mark = _placemark(zones, nfz.id, f"no-fly zone as drawn; plans keep {mission.settings.nfz_margin_nm:g} NM clear of it",
                          "nfz")
        _ground_geometry(mark, "Polygon", np.asarray(nfz.ring, dtype=float))
    performers: dict[str, list[str]] = {}
    for flight in flights:
        for item in flight.items:
            if item.role in _TASK_ROLES and item.task and flight.uav not in performers.setdefault(item.task, []):
                performers[item.task].append(flight.uav)
    tasks = _sub(document, "Folder")
    _sub(tasks, "name", "Tasks")
    for task in mission.tasks:
        by = ", ".join(performers.get(task.id, [])) or "nobody"
        mark = _placemark(tasks, task.id, f"{_task_text(task)}; by {by}", "task")
        _ground_geometry(mark, task.zone.type, np.asarray(task.zone.coordinates, dtype=float).reshape(-1, 2))
    for flight in flights:
        _uav_folder(document, mission, flight, styles[flight.uav], start)
    return root


def kml_bytes(root: ET.Element) -> bytes:
    """The KML tree as an indented UTF-8 document with its XML declaration."""
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def write_kml(path: Path, mission: Mission, flights: Sequence[UavMission], title: str,
              start: datetime = DEFAULT_START) -> Path:
    """Write the KML of `flights` to `path` atomically; returns `path`."""
    return write_bytes_atomic(Path(path), kml_bytes(kml_document(mission, flights, title, start)))
