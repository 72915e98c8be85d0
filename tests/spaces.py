"""Search spaces for operator tests, built directly with the `SearchSpace` constructor (no
mission file): random but consistent ones, and a tiny hand-written one for exact checks."""
from __future__ import annotations

from typing import Literal

import numpy as np

from common.search.space import SearchSpace

__all__ = ["PrecedenceKind", "make_space", "tiny_space"]

PrecedenceKind = Literal["none", "acyclic", "cyclic"]


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def make_space(
    n_tasks: int,
    n_uavs: int,
    n_gcs: int,
    n_sensor_types: int,
    seed: int,
    multi_uav_share: float = 0.3,
    precedences: "PrecedenceKind | np.ndarray" = "acyclic",
    n_uav_types: int = 3,
) -> SearchSpace:
    """A random SearchSpace: bases, task entries and GCSs uniform in a 6 x 6 box (distances in
    60 NM units, Euclidean); each UAV carries each sensor type with probability 0.6 (at least
    one), each task accepts each type with probability 0.4 (at least one), so some tasks may
    have no capable UAV; UAVs get one of `n_uav_types` types and each GCS accepts each type with
    probability 0.5, so some UAVs may have no accepting GCS.

    precedences: "none"; "acyclic" (about T/2 pairs consistent with a hidden random order);
    "cyclic" (those plus a 3-cycle, when T >= 3); or an explicit (K, 2) array of task indices.
    """
    rng = np.random.default_rng(seed)
    n_t, n_u, n_g, n_s = n_tasks, n_uavs, n_gcs, n_sensor_types
    carries = rng.random((n_u, n_s)) < 0.6
    carries[np.arange(n_u), rng.integers(0, n_s, n_u)] = True
    accepts = rng.random((n_t, n_s)) < 0.4
    accepts[np.arange(n_t), rng.integers(0, n_s, n_t)] = True
    sensor_ok = accepts[:, None, :] & carries[None, :, :]
    bases = rng.random((n_u, 2)) * 6.0
    entries = rng.random((n_t, 2)) * 6.0
    stations = rng.random((n_g, 2)) * 6.0
    task_distance = np.linalg.norm(entries[:, None, :] - bases[None, :, :], axis=2)
    gcs_distance = np.linalg.norm(bases[:, None, :] - stations[None, :, :], axis=2)
    uav_type = rng.integers(0, n_uav_types, n_u)
    gcs_types = rng.random((n_g, n_uav_types)) < 0.5
    gcs_accepts = gcs_types[:, uav_type].T.reshape(n_u, n_g)
    multi_uav = rng.random(n_t) < multi_uav_share

    if isinstance(precedences, np.ndarray):
        pairs = np.asarray(precedences, np.int64).reshape(-1, 2)
    elif precedences == "none" or n_t < 2:
        pairs = np.zeros((0, 2), np.int64)
    else:
        hidden = rng.permutation(n_t)
        chosen = []
        for _ in range(max(1, n_t // 2)):
            i, j = sorted(rng.choice(n_t, 2, replace=False))
            chosen.append((hidden[i], hidden[j]))
        if precedences == "cyclic" and n_t >= 3:
            a, b, c = rng.choice(n_t, 3, replace=False)
            chosen += [(a, b), (b, c), (c, a)]
        pairs = np.array(chosen, np.int64).reshape(-1, 2)

    return SearchSpace(
        n_tasks=n_t,
        n_uavs=n_u,
        n_gcs=n_g,
        n_sensor_types=n_s,
        multi_uav=_ro(multi_uav),
        sensor_ok=_ro(sensor_ok),
        capable=_ro(sensor_ok.any(axis=2)),
        task_distance=_ro(task_distance),
        gcs_distance=_ro(gcs_distance),
        gcs_accepts=_ro(gcs_accepts),
        precedences=_ro(pairs),
    )


def tiny_space() -> SearchSpace:
    """3 tasks, 3 UAVs, 2 GCSs, 2 sensor types (0 = EOIR, 1 = SAR), worked by hand:

    UAV 0 carries EOIR, UAV 1 EOIR and SAR, UAV 2 SAR.
    task 0 (single, EOIR): UAVs 0, 1 capable; distances 1, 2 (UAV 2 at 3, incapable).
    task 1 (multi, EOIR or SAR): all capable; distances 1, 2, 4.
    task 2 (single, no sensor type accepted): nobody capable; distances 1, 2, 3.
    GCS 0 accepts UAVs 0 and 1, GCS 1 accepts UAVs 1 only; UAV 2 has no accepting GCS.
    GCS distances: UAV 0 (1, 3), UAV 1 (2, 1), UAV 2 (1, 1).
    Precedence: task 2 before task 0.
    """
    carries = np.array([[1, 0], [1, 1], [0, 1]], bool)
    accepts = np.array([[1, 0], [1, 1], [0, 0]], bool)
    sensor_ok = accepts[:, None, :] & carries[None, :, :]
    return SearchSpace(
        n_tasks=3,
        n_uavs=3,
        n_gcs=2,
        n_sensor_types=2,
        multi_uav=_ro(np.array([False, True, False])),
        sensor_ok=_ro(sensor_ok),
        capable=_ro(sensor_ok.any(axis=2)),
        task_distance=_ro(np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 4.0], [1.0, 2.0, 3.0]])),
        gcs_distance=_ro(np.array([[1.0, 3.0], [2.0, 1.0], [1.0, 1.0]])),
        gcs_accepts=_ro(np.array([[True, False], [True, True], [False, False]])),
        precedences=_ro(np.array([[2, 0]], np.int64)),
    )
