"""The generator's design data (tasks and UAVs as drawn) and the deterministic JSON writer of
the documents it produces (`wrnsga-mission/1`, `wrnsga-plan/1`)."""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import shapely

from .catalog import Site, UavType

__all__ = [
    "Json",
    "DesignTask",
    "DesignUav",
    "round_coordinate",
    "lonlat_list",
    "closed_ring",
    "uav_document",
    "task_document",
    "to_json",
]

Json = dict[str, object]


@dataclass(slots=True)
class DesignTask:
    id: str
    kind: str
    zone_type: str
    coords_lonlat: np.ndarray  # (k, 2)
    sensors: tuple[str, ...]
    duration_s: float
    multi: bool
    altitude_ft: float | None = None
    window: tuple[float, float] | None = None

    @property
    def entry(self) -> np.ndarray:
        if self.zone_type == "Polygon":
            point = shapely.Polygon(self.coords_lonlat).representative_point()
            return np.array([point.x, point.y])
        return self.coords_lonlat[0]

    @property
    def exit(self) -> np.ndarray:
        return self.coords_lonlat[-1] if self.zone_type == "LineString" else self.entry


@dataclass(slots=True)
class DesignUav:
    id: str
    kind: UavType
    base: Site
    sensors: tuple[str, ...]


def round_coordinate(value: float, digits: int = 5) -> float:
    return float(round(float(value), digits))


def lonlat_list(point: np.ndarray) -> list[float]:
    return [round_coordinate(point[0]), round_coordinate(point[1])]


def closed_ring(ring: np.ndarray) -> np.ndarray:
    ring = np.asarray(ring)
    return ring if np.allclose(ring[0], ring[-1]) else np.vstack([ring, ring[:1]])


def uav_document(uav: DesignUav) -> Json:
    kind = uav.kind
    return {
        "id": uav.id,
        "type": kind.name,
        "base": [uav.base.lon, uav.base.lat],
        "fuel_kg": kind.fuel_kg,
        "cost_per_h": kind.cost_per_h,
        "max_flight_time_h": kind.max_flight_time_h,
        "range_nm": kind.range_nm,
        "max_altitude_ft": kind.max_altitude_ft,
        "sensors": [{"type": s.type, "fuel_kg_h": s.fuel_kg_h, "cost_per_h": s.cost_per_h}
                    for s in kind.sensors if s.type in uav.sensors],
        "profiles": {
            "climb": {"speed_kn": kind.climb.speed_kn, "rate_ft_min": kind.climb.rate_ft_min, "fuel_kg_h": kind.climb.fuel_kg_h},
            "descent": {"speed_kn": kind.descent.speed_kn, "rate_ft_min": kind.descent.rate_ft_min, "fuel_kg_h": kind.descent.fuel_kg_h},
            "min_consumption": {"speed_kn": kind.min_consumption.speed_kn, "altitude_ft": kind.min_consumption.altitude_ft,
                                "fuel_kg_h": kind.min_consumption.fuel_kg_h},
            "max_speed": {"speed_kn": kind.max_speed.speed_kn, "altitude_ft": kind.max_speed.altitude_ft,
                          "fuel_kg_h": kind.max_speed.fuel_kg_h},
        },
    }


def task_document(task: DesignTask) -> Json:
    if task.zone_type == "Point":
        coordinates: object = lonlat_list(task.coords_lonlat[0])
    elif task.zone_type == "LineString":
        coordinates = [lonlat_list(p) for p in task.coords_lonlat]
    else:
        coordinates = [[lonlat_list(p) for p in closed_ring(task.coords_lonlat)]]
    out: Json = {
        "id": task.id,
        "kind": task.kind,
        "zone": {"type": task.zone_type, "coordinates": coordinates},
        "sensors": list(task.sensors),
        "duration_s": float(task.duration_s),
        "multi_uav": task.multi,
    }
    if task.altitude_ft is not None:
        out["altitude_ft"] = float(task.altitude_ft)
    if task.window is not None:
        out["window_s"] = [float(task.window[0]), float(task.window[1])]
    return out



def _is_scalar(value: object) -> bool:
    return not isinstance(value, (dict, list))


def _dump(value: object, indent: int) -> str:
    """Compact lists of scalars (coordinates, grid rows) on one line; objects one key a line."""
    pad = "  " * indent
    inner = "  " * (indent + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k, ensure_ascii=False)}: {_dump(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list):
        if not value:
            return "[]"
        if all(_is_scalar(v) for v in value) or all(
            isinstance(v, list) and len(v) <= 2 and all(_is_scalar(w) for w in v) for v in value
        ):
            return json.dumps(value, ensure_ascii=False, separators=(", ", ": "))
        items = [f"{inner}{_dump(v, indent + 1)}" for v in value]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(value, ensure_ascii=False)


def to_json(document: Json) -> str:
    """Deterministic text of a document (same document, same bytes), newline-terminated."""
    return _dump(document, 0) + "\n"
