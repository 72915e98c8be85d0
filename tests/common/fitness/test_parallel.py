"""A batch scored on several threads equals the serial kernel's scores bit for bit."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from common.files.mission_file import load_mission
from common.files.plan_file import load_plan
from common.fitness import kernel
from common.fitness.evaluator import Fitness
from common.fitness.parallel import MIN_PLANS_PER_THREAD, default_threads, plan_slices
from common.mission.encoding import Genomes
from common.search.strategies import StrategyMix
from common.search.uniform import uniform_genomes
from common.search.variation import random_population

MISSIONS = Path(__file__).resolve().parents[3] / "missions"


def test_slices_cover_the_batch_in_order_and_never_split_it_too_fine() -> None:
    """300 plans on 2 threads: 0-150 and 150-300; 10 plans are too few to split; 7 threads over
    100 plans: 7 slices of 14 or 15 plans, contiguous, covering every plan once."""
    assert plan_slices(300, 2) == [slice(0, 150), slice(150, 300)]
    assert plan_slices(10, 4) == [slice(0, 10)]
    assert plan_slices(2 * MIN_PLANS_PER_THREAD, 8) == [slice(0, MIN_PLANS_PER_THREAD), slice(MIN_PLANS_PER_THREAD, 16)]
    seven = plan_slices(100, 7)
    assert len(seven) == 7 and {s.stop - s.start for s in seven} <= {14, 15}
    assert [s.start for s in seven[1:]] == [s.stop for s in seven[:-1]] and seven[0].start == 0 and seven[-1].stop == 100
    assert plan_slices(0, 2) == [slice(0, 0)]


def test_default_threads_divides_the_cores_among_the_islands() -> None:
    """At least one thread per island, never more than the cores this process may use."""
    cores = default_threads(1)
    assert cores >= 1
    assert default_threads(2) == max(1, cores // 2)
    assert default_threads(10 * cores) == 1


def _serial(fitness: Fitness, genomes: Genomes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernel over the whole batch in one call, as before threads."""
    objectives = np.zeros((len(genomes), kernel.N_OBJECTIVES))
    violations = np.zeros((len(genomes), kernel.N_FAMILIES), dtype=np.int32)
    amounts = np.zeros((len(genomes), kernel.N_FAMILIES))
    kernel.evaluate_batch(fitness.tables, *fitness._genes(genomes), objectives, violations, amounts)
    return objectives, violations, amounts


@pytest.mark.parametrize("dataset", [1, 8, 16])
def test_threads_score_a_batch_exactly_as_the_serial_kernel(dataset: int) -> None:
    """Uniform random plans, weighted random plans and the bundled valid plan (so that risk,
    computed for valid plans only, is compared too), shuffled together: objectives, violations and
    amounts on 2, 3 and 7 threads are the serial kernel's, byte for byte (NaN risks included)."""
    path = MISSIONS / f"dataset-{dataset:02d}.json"
    mission = load_mission(path)
    fitness = Fitness.of(mission)
    rng = np.random.default_rng(dataset)
    valid = load_plan(mission, path.with_name(path.name.replace(".json", ".plan.json")))
    batch = Genomes.concat([
        uniform_genomes(fitness.space, 120, rng),
        random_population(fitness.space, StrategyMix.paper_best(), 120, rng),
        *[valid] * 20,
    ])
    batch = batch.take(rng.permutation(len(batch)))
    objectives, violations, amounts = _serial(fitness, batch)
    assert (violations.sum(axis=1) == 0).sum() >= 20  # risk is compared on real figures
    for threads in (2, 3, 7):
        scored = fitness.evaluate(batch, threads)
        assert scored.objectives.tobytes() == objectives.tobytes(), threads
        assert scored.violations.tobytes() == violations.tobytes(), threads
        assert scored.amounts.tobytes() == amounts.tobytes(), threads
