"""Uniformly drawn genomes: the baseline that the weighted generator is measured against.

Every gene is drawn uniformly over its whole domain, knowing nothing of the mission beyond its
sizes: one UAV per single-UAV task, a uniform non-empty subset of UAVs per multi-UAV task, any
sensor type, any profile, any order, any GCS.
"""
from __future__ import annotations

import numpy as np

from common.mission.encoding import Genomes
from common.search.space import SearchSpace

__all__ = ["uniform_genomes"]


def uniform_genomes(space: SearchSpace, n: int, rng: np.random.Generator) -> Genomes:
    """n uniformly random plans for `space` (see the module docstring)."""
    n_t, n_u = space.n_tasks, space.n_uavs
    assign = np.zeros((n, n_t, n_u), dtype=np.bool_)
    single = rng.integers(n_u, size=(n, n_t))
    assign[np.arange(n)[:, None], np.arange(n_t)[None, :], single] = True
    multi = np.flatnonzero(space.multi_uav)
    if multi.size:
        subsets = rng.random((n, multi.size, n_u)) < 0.5
        empty = ~subsets.any(axis=2)
        # An empty draw is redrawn as one uniform UAV, which keeps every non-empty subset equally likely
        # up to the tiny weight of singletons.
        subsets[empty] = False
        rows, tasks = np.nonzero(empty)
        subsets[rows, tasks, rng.integers(n_u, size=rows.size)] = True
        assign[:, multi, :] = subsets
    sensor = rng.integers(max(space.n_sensor_types, 1), size=(n, n_t, n_u)).astype(np.int8)
    genomes = Genomes(
        assign=assign,
        path_profile=rng.integers(2, size=(n, n_t, n_u)).astype(np.uint8),
        sensor=sensor,
        order=np.argsort(rng.random((n, n_t)), axis=1).astype(np.int16),
        gcs=rng.integers(max(space.n_gcs, 1), size=(n, n_u)).astype(np.int16),
        return_profile=rng.integers(2, size=(n, n_u)).astype(np.uint8),
    )
    return genomes.canonical()
