"""What a design attempt is asked to make: the counts (a `TableRow`), how hard the mission is
(`level`, the relation pool, dependencies, windows) and where its random draws come from.

Two kinds: `table1_spec(dataset_id, seed)`, the paper's 16 datasets exactly as they were always
drawn (the bundled files depend on every figure here), and `sized_spec(tasks, uavs, seed)`, a
mission of the bundled kind at any size, at dataset 16's level of difficulty with its counts
scaled with the task and UAV counts.
"""
from __future__ import annotations

from dataclasses import dataclass

from common.mission.model import Relation

from .table1 import TABLE_1, TableRow

__all__ = ["MAX_TASKS", "MAX_UAVS", "MIN_TASKS", "MIN_UAVS", "DesignSpec", "sized_spec", "table1_spec"]

_RELATIONS_EASY = (Relation.BEFORE, Relation.MEETS)
_RELATIONS_MID = (Relation.BEFORE, Relation.MEETS, Relation.STARTS, Relation.DURING)
_RELATIONS_ALL = tuple(Relation)

# Sized missions: ids t01..t99 and u01..u99 keep two digits; the region has 8 station sites.
MIN_TASKS, MAX_TASKS = 2, 99
MIN_UAVS, MAX_UAVS = 2, 99
_MAX_GCS = 8
# Entropy prefix of a sized mission's draws, unlike any (dataset id, seed, attempt) of Table 1.
_SIZED_STREAM = 20_2006


@dataclass(frozen=True, slots=True)
class DesignSpec:
    """One kind of design attempt.

    entropy: the draws of attempt a come from `numpy.random.default_rng([*entropy, a])`.
    level: 0 (dataset 1) .. 1 (dataset 16); scales station slack, no-fly zone sizes, windows.
    relations: the relation pool; `first_relations` the number of leading dependencies whose
    relation is not drawn but taken in turn (`relation_offset` + attempt + i), so that a large
    mission has every relation. window_slack_s: None = the bundled rule (from `level`), else the
    (low, high) range of each windowed task's own slack either side of the schedule.
    """

    name: str
    row: TableRow
    entropy: tuple[int, ...]
    level: float
    radius_nm: float
    relations: tuple[Relation, ...]
    first_relations: int
    relation_offset: int
    pair_tries: int
    three_uav_tasks: bool
    load_share: float
    shared_tasks_in_one_order: bool
    max_delays: int
    vehicle_dependencies: int
    window_slack_s: tuple[float, float] | None
    generated: dict[str, int]

    def relation(self, i: int, attempt: int, draw: int | None) -> Relation:
        """The relation of dependency i: taken in turn for the first ones, else pool[draw]."""
        if i < self.first_relations or draw is None:
            return self.relations[(self.relation_offset + attempt + i) % len(self.relations)]
        return self.relations[draw]


def table1_spec(dataset_id: int, seed: int) -> DesignSpec:
    """Table 1's dataset `dataset_id`, drawn as the bundled files were (do not change a figure)."""
    pool = _RELATIONS_EASY if dataset_id <= 4 else (_RELATIONS_MID if dataset_id <= 8 else _RELATIONS_ALL)
    return DesignSpec(
        name=f"dataset-{dataset_id:02d} (Table 1 of the paper)",
        row=TABLE_1[dataset_id],
        entropy=(dataset_id, seed),
        level=(dataset_id - 1) / 15.0,
        radius_nm=38.0 + 5.5 * (dataset_id - 1),
        relations=pool,
        first_relations=1,
        relation_offset=dataset_id,
        pair_tries=60,
        three_uav_tasks=dataset_id >= 6,
        load_share=0.5,
        shared_tasks_in_one_order=False,
        max_delays=1 + dataset_id // 4,
        vehicle_dependencies=0 if dataset_id < 4 else 1 + (dataset_id - 4) // 4,
        window_slack_s=None,
        generated={"dataset": dataset_id, "seed": seed},
    )


def sized_spec(tasks: int, uavs: int, seed: int) -> DesignSpec:
    """A mission of `tasks` tasks and `uavs` UAVs at dataset 16's level: a quarter of the tasks
    multi-UAV, 3 in 10 in a time dependency (every relation once the count reaches 7), about a
    sixth in a vehicle dependency, windows of a few minutes to half an hour either side of the
    planted schedule on 90 % of the tasks."""
    if not MIN_TASKS <= tasks <= MAX_TASKS or not MIN_UAVS <= uavs <= MAX_UAVS:
        raise ValueError(f"tasks must lie in [{MIN_TASKS}, {MAX_TASKS}] and uavs in [{MIN_UAVS}, {MAX_UAVS}], "
                         f"got {tasks} tasks, {uavs} UAVs")
    row = TableRow(
        tasks=tasks,
        multi_uav=min(round(0.25 * tasks), uavs // 2),
        uavs=uavs,
        gcs=min(_MAX_GCS, 2 + uavs // 8),
        nfz=2 + tasks // 8,
        time_dependencies=max(1, min(round(0.3 * tasks), tasks // 2)),
    )
    return DesignSpec(
        name=f"generated: {tasks} tasks, {uavs} UAVs (seed {seed})",
        row=row,
        entropy=(_SIZED_STREAM, tasks, uavs, seed),
        level=1.0,
        radius_nm=38.0 + 5.5 * min(tasks - 1, 16),
        relations=_RELATIONS_ALL,
        first_relations=len(_RELATIONS_ALL),
        relation_offset=0,
        # Each dependency delays the schedule that the next must fit: tens of them need more tries.
        pair_tries=600,
        three_uav_tasks=True,
        load_share=0.35,
        shared_tasks_in_one_order=True,
        max_delays=1 + tasks // 4,
        vehicle_dependencies=max(1, min(tasks // 4, 4 + tasks // 24)),
        window_slack_s=(180.0, 1800.0),
        generated={"tasks": tasks, "uavs": uavs, "seed": seed},
    )
