"""Sample plans for wire and transport tests (importable from any test: tests/ is on sys.path)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from common.bus.wire import Dims
from common.mission.encoding import Genomes, PlanBatch

if TYPE_CHECKING:
    from common.search.plan_archive import ArchiveSpec

DIMS = Dims(n_tasks=5, n_uavs=3, n_gcs=2, n_sensor_types=2)


def random_plans(n: int, dims: Dims = DIMS, seed: int = 0) -> PlanBatch:
    """`n` plans that satisfy `Genomes.shape_problems` for `dims`."""
    rng = np.random.default_rng(seed)
    genomes = Genomes.empty(n, dims.n_tasks, dims.n_uavs)
    for i in range(n):
        genomes.order[i] = rng.permutation(dims.n_tasks)
        for t in range(dims.n_tasks):
            uavs = rng.choice(dims.n_uavs, size=int(rng.integers(1, dims.n_uavs + 1)), replace=False)
            genomes.assign[i, t, uavs] = True
            genomes.sensor[i, t, uavs] = rng.integers(0, dims.n_sensor_types, size=len(uavs))
            genomes.path_profile[i, t, uavs] = rng.integers(0, 2, size=len(uavs))
        genomes.gcs[i] = rng.integers(0, dims.n_gcs, size=dims.n_uavs)
        genomes.return_profile[i] = rng.integers(0, 2, size=dims.n_uavs)
    objectives = rng.random((n, dims.n_objectives)) * 100
    violations = rng.integers(0, 3, size=n).astype(np.int32)
    cv = violations * (0.5 + rng.random(n))  # graded, and 0 exactly for the valid ones
    return PlanBatch(genomes, objectives, violations, cv)



def valid_plans(n: int, seed: int = 0, dims: Dims = DIMS) -> PlanBatch:
    """`random_plans`' genomes and objectives, every plan valid (no violation, cv 0)."""
    plans = random_plans(n, dims, seed)
    return PlanBatch(plans.genomes, plans.objectives, np.zeros(n, np.int32))

def assert_same_plans(a: PlanBatch, b: PlanBatch) -> None:
    for name, array in a.genomes.as_arrays().items():
        other = b.genomes.as_arrays()[name]
        assert array.dtype == other.dtype and array.shape == other.shape, name
        assert np.array_equal(array, other), name
    assert np.array_equal(a.objectives, b.objectives)
    assert np.array_equal(a.violations, b.violations)
    assert np.array_equal(a.cv, b.cv)


def covered(front: PlanBatch | None, plans: PlanBatch, archive: "ArchiveSpec | None" = None) -> bool:
    """Every valid plan of `plans` is kept in spirit by `front`: in it or weakly dominated by
    one of its plans (the full archive), or, for an epsilon archive (`archive`), in a box weakly
    dominated by the box of one of its plans (an epsilon archive refuses a plan whose box is
    dominated even when no archived plan dominates the plan itself)."""
    valid = plans.take(np.flatnonzero(plans.violations == 0))
    if len(valid) == 0:
        return True
    if front is None or len(front) == 0:
        return False
    mine = front.take(np.flatnonzero(front.violations == 0)).objectives
    theirs = valid.objectives
    if archive is not None and archive.kind.value == "epsilon":
        epsilon, anchors = np.asarray(archive.epsilon), np.asarray(archive.anchors)
        mine, theirs = np.floor((mine - anchors) / epsilon), np.floor((theirs - anchors) / epsilon)
    return bool(np.all(mine[None, :, :] <= theirs[:, None, :] + 1e-9, axis=2).any(axis=1).all())

def archive_of(checkpoint: object) -> "ArchiveSpec":
    """The archive a checkpointed run used (its settings carry the kind and resolutions)."""
    from common.bus.wire import RunSettings
    from common.search.plan_archive import ArchiveKind, ArchiveSpec

    settings = RunSettings.from_plain(checkpoint.settings)  # type: ignore[attr-defined]
    if settings.archive == ArchiveKind.FULL.value or settings.epsilon is None:
        return ArchiveSpec.full()
    return ArchiveSpec(ArchiveKind.EPSILON, settings.epsilon, (0.0,) * 7)
