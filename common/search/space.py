"""What the weighted generator needs to know of a mission: which genes are valid, and the
distances that drive DUS and DGS (paper section 3.2, docs/MODEL.md "The weighted random generator")."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.arrays import read_only

from common.mission.model import Mission, Relation
from common.geometry.projection import geodesic_nm

__all__ = ["DISTANCE_UNIT_NM", "SearchSpace"]

# DUS and DGS distances enter the strategies in degrees of latitude (docs/MODEL.md).
DISTANCE_UNIT_NM = 60.0



@dataclass(frozen=True, slots=True)
class SearchSpace:
    """Gene domains of one mission. Shapes: T tasks, U UAVs, G GCSs, S sensor types.

    multi_uav (T,) bool; sensor_ok (T, U, S) bool: UAV u carries sensor s and s can do task t;
    capable (T, U) bool: the paper's xi; task_distance (T, U): base of u to entry of t, and
    gcs_distance (U, G): base of u to GCS g, both in units of 60 NM; gcs_accepts (U, G) bool;
    precedences (K, 2) int: task a must come before task b in the order (before, meets).
    """

    n_tasks: int
    n_uavs: int
    n_gcs: int
    n_sensor_types: int
    multi_uav: np.ndarray
    sensor_ok: np.ndarray
    capable: np.ndarray
    task_distance: np.ndarray
    gcs_distance: np.ndarray
    gcs_accepts: np.ndarray
    precedences: np.ndarray

    @classmethod
    def of(cls, mission: Mission) -> "SearchSpace":
        sensor_types = mission.sensor_types
        n_t, n_u, n_g, n_s = len(mission.tasks), len(mission.uavs), len(mission.ground_stations), len(sensor_types)
        carries = np.array([[u.sensor(s) is not None for s in sensor_types] for u in mission.uavs], bool).reshape(n_u, n_s)
        accepts = np.array([[s in t.sensors for s in sensor_types] for t in mission.tasks], bool).reshape(n_t, n_s)
        sensor_ok = accepts[:, None, :] & carries[None, :, :]
        bases = np.array([u.base for u in mission.uavs], float).reshape(n_u, 2)
        entries = np.array([t.zone.entry for t in mission.tasks], float).reshape(n_t, 2)
        stations = np.array([g.position for g in mission.ground_stations], float).reshape(n_g, 2)
        task_distance = geodesic_nm(entries[:, None, :], bases[None, :, :]) / DISTANCE_UNIT_NM
        gcs_distance = geodesic_nm(bases[:, None, :], stations[None, :, :]) / DISTANCE_UNIT_NM
        gcs_accepts = np.array(
            [[u.type in g.uav_types for g in mission.ground_stations] for u in mission.uavs], bool
        ).reshape(n_u, n_g)
        index = {t.id: i for i, t in enumerate(mission.tasks)}
        precedences = np.array(
            [
                (index[d.a], index[d.b])
                for d in mission.time_dependencies
                if d.relation in (Relation.BEFORE, Relation.MEETS)
            ],
            dtype=np.int64,
        ).reshape(-1, 2)
        return cls(
            n_tasks=n_t,
            n_uavs=n_u,
            n_gcs=n_g,
            n_sensor_types=n_s,
            multi_uav=read_only(np.array([t.multi_uav for t in mission.tasks], bool).reshape(n_t)),
            sensor_ok=read_only(sensor_ok),
            capable=read_only(sensor_ok.any(axis=2)),
            task_distance=read_only(task_distance),
            gcs_distance=read_only(gcs_distance),
            gcs_accepts=read_only(gcs_accepts),
            precedences=read_only(precedences),
        )
