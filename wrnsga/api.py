"""The Python API: load a mission, score a plan, solve a mission with one island or many.

    import wrnsga
    mission = wrnsga.load_mission("missions/dataset-01.json")
    result = wrnsga.solve(mission, seed=1, max_generations=20)
    result.front.objectives        # (n, 7), columns result.front.objective_names
    result.save("out/")            # exactly what `wrnsga solve --out out/` writes

The command line is a thin layer over these functions.
"""
from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.bus.keys import new_run_id
from common.bus.wire import DEFAULT_ADAPT_EVERY, DEFAULT_CP_SEED_S, DEFAULT_SYNC_TIMEOUT_S, MixMode, RunSettings, TopologyKind
from common.bus.zenoh_config import ZenohSettings
from common.errors import InfeasibleMissionError, PlanError, Problem
from common.fitness.evaluator import OBJECTIVES, Fitness
from common.fitness.parallel import default_threads
from common.fitness.scales import archive_spec_with
from common.files.mission_file import load_mission as _load_mission_file
from common.files.mission_file import refuse_crossings
from common.files.plan_file import load_plan, plan_from_dict, plan_to_dict
from common.lifecycle import stop_on_signals
from common.mission.encoding import Genomes, PlanBatch
from common.mission.model import Mission
from common.reports.outputs import (
    EXACT_HV_MAX_POINTS,
    OutputPaths,
    summary_document,
    write_history,
    write_run_files,
)
from common.search.bounds import check_bounds
from common.search.plan_archive import DEFAULT_ARCHIVE_MAX_PLANS, ArchiveKind
from common.search.strategies import StrategyMix
from common.search.survival import ConstraintRule
from coordinator.outputs import front_of_run, summary_of_run
from coordinator.run import run_coordinator
from coordinator.service import CoordinatorOptions
from coordinator.state import StopRule
from island.engine import Engine, EngineReport, EngineSettings
from island.local import LOOPBACK_LISTEN, LocalIslands
from island.single import run_single_island

__all__ = ["Front", "SolveResult", "load_mission", "evaluate", "solve", "refuse_infeasible"]

MissionLike = Mission | str | os.PathLike[str]
PlanLike = Mapping[str, object] | str | os.PathLike[str] | Genomes

_FITNESS_CACHE_SIZE = 4


def load_mission(path: str | os.PathLike[str]) -> Mission:
    """Read and check a `wrnsga-mission/1` file; raises `MissionError` listing every problem
    (JSON path and what was expected), a task that no plan can fly outside the no-fly zones
    included (`crossing_problems`)."""
    return refuse_crossings(_load_mission_file(Path(path)), str(path))


_fitness_cache: list[tuple[Mission, Fitness]] = []
_fitness_lock = threading.Lock()


def _fitness(mission: Mission) -> Fitness:
    """The mission's fitness tables, kept for the last few missions (building them takes up to
    a few tenths of a second, and a notebook scores many plans of one mission)."""
    with _fitness_lock:
        for known, fitness in _fitness_cache:
            if known is mission:
                return fitness
    fitness = Fitness.of(mission)
    with _fitness_lock:
        _fitness_cache.insert(0, (mission, fitness))
        del _fitness_cache[_FITNESS_CACHE_SIZE:]
    return fitness


def _as_mission(mission: MissionLike) -> Mission:
    return mission if isinstance(mission, Mission) else load_mission(mission)


def _as_genomes(mission: Mission, plan: PlanLike) -> Genomes:
    if isinstance(plan, Genomes):
        return plan
    if isinstance(plan, Mapping):
        return plan_from_dict(mission, plan, "plan")
    return load_plan(mission, Path(plan))


def evaluate(mission: MissionLike, plan: PlanLike) -> dict[str, object]:
    """Check one plan against every constraint and score it: the report `wrnsga evaluate`
    prints (`valid`, `violations` by family with their amounts, cv and every instance named,
    the seven `objectives`, risk factors, per-UAV timeline; docs/FORMATS.md "Violations"). `plan` is a `wrnsga-plan/1` document (dict), its file, or a one-plan Genomes."""
    loaded = _as_mission(mission)
    genomes = _as_genomes(loaded, plan)
    if len(genomes) != 1:
        raise PlanError("plan", [Problem("", f"expected one plan, got {len(genomes)}")])
    return _fitness(loaded).timeline(genomes, 0)


class Front:
    """The non-dominated plans of a run.

    objectives: (n, 7) float64, columns `objective_names` (front.csv's names: cost,
    makespan_s, risk_pct, uavs, fuel_kg, flight_time_s, distance_nm), NaN risk for invalid
    plans; violations: (n,) int32 (0 = valid); `front["fuel_kg"]` is one column; `plans` the
    plans as `wrnsga-plan/1` documents (built on first use).
    """

    objective_names: tuple[str, ...] = OBJECTIVES

    def __init__(self, mission: Mission, batch: PlanBatch) -> None:
        self.mission = mission
        self.batch = batch
        self._plans: list[dict[str, object]] | None = None

    def __len__(self) -> int:
        return len(self.batch)

    @property
    def objectives(self) -> np.ndarray:
        return self.batch.objectives

    @property
    def violations(self) -> np.ndarray:
        return self.batch.violations

    @property
    def valid(self) -> np.ndarray:
        """(n,) bool: which plans violate no constraint."""
        return self.batch.violations == 0

    def __getitem__(self, name: str) -> np.ndarray:
        """The (n,) column of one objective, by its front.csv name."""
        if name not in self.objective_names:
            raise KeyError(f"{name!r}: objectives are {', '.join(self.objective_names)}")
        return self.batch.objectives[:, self.objective_names.index(name)]

    @property
    def plans(self) -> list[dict[str, object]]:
        if self._plans is None:
            self._plans = [plan_to_dict(self.mission, self.batch.genomes, i) for i in range(len(self.batch))]
        return self._plans

    def __repr__(self) -> str:
        return f"Front({len(self)} plans, {int(self.valid.sum())} valid)"


@dataclass(frozen=True, slots=True)
class SolveResult:
    """What `solve` found: the front, summary.json's document and history.json's."""

    fitness: Fitness
    batch: PlanBatch
    summary: dict[str, object]
    history: dict[str, object]

    @property
    def front(self) -> Front:
        return Front(self.fitness.mission, self.batch)

    @property
    def found_valid(self) -> bool:
        return bool(len(self.batch)) and bool((self.batch.violations == 0).any())

    def save(self, out_dir: str | os.PathLike[str]) -> OutputPaths:
        """Write front.json, front.csv, summary.json and history.json to `out_dir`, exactly as
        `wrnsga solve --out` does; returns the paths of the first three."""
        out = Path(out_dir)
        paths = write_run_files(out, self.fitness, self.batch, self.summary)
        write_history(out, self.history)
        return paths


def refuse_infeasible(fitness: Fitness, budget_s: float, source: str) -> None:
    """Raise `InfeasibleMissionError` if CP-SAT proves within `budget_s` deterministic seconds
    that no plan of the mission can be valid; an undecided check lets the search run."""
    from common.feasibility.check import Feasibility, check_feasibility

    report = check_feasibility(fitness, budget_s)
    if report.status is Feasibility.INFEASIBLE:
        raise InfeasibleMissionError(source, list(report.conflicts))


def _mix(strategies: StrategyMix | str | None) -> StrategyMix | None:
    if strategies is None or isinstance(strategies, StrategyMix):
        return strategies
    return StrategyMix.parse(strategies)


def _constraint_rule(constraints: ConstraintRule | str) -> ConstraintRule:
    try:
        return ConstraintRule(constraints)
    except ValueError:
        raise ValueError(f"constraints must be count or cv, got {constraints!r}") from None


def solve(
    mission: MissionLike,
    *,
    islands: int = 1,
    in_process: bool = False,
    seed: int = 0,
    strategies: StrategyMix | str | None = None,
    max_generations: int = 1000,
    stall_generations: int = 10,
    archive: ArchiveKind | str = ArchiveKind.EPSILON,
    epsilon: Mapping[str, float] | None = None,
    archive_max_plans: int = DEFAULT_ARCHIVE_MAX_PLANS,
    population_size: int = 30,
    offspring_size: int = 300,
    mutation_rate: float = 0.1,
    constraints: ConstraintRule | str = ConstraintRule.COUNT,
    restart_after: int = 0,
    migration_interval: int = 5,
    migrants: int = 3,
    report_interval: int = 1,
    topology: TopologyKind | str = TopologyKind.RING,
    sync: bool = False,
    sync_timeout_s: float = DEFAULT_SYNC_TIMEOUT_S,
    mixes: MixMode | str = MixMode.FIXED,
    adapt_every: int = DEFAULT_ADAPT_EVERY,
    stall_rounds: int | None = None,
    time_limit_s: float | None = None,
    cp_seed_s: float = DEFAULT_CP_SEED_S,
    restart: bool = True,
    exact_hypervolume: bool = False,
    threads: int | None = None,
    on_generation: Callable[[Engine, EngineReport], None] | None = None,
    stop_event: threading.Event | None = None,
    run_id: str | None = None,
) -> SolveResult:
    """Search `mission` (a Mission or its file) for non-dominated plans with WRNSGA-II.

    islands=1 runs one engine in this process (`on_generation(engine, report)` after each
    generation; Ctrl-C ends the run early and keeps what it found). islands > 1 runs the island
    model on this machine: a coordinator and `islands` island processes over loopback Zenoh
    (`in_process`: threads instead), migrating every `migration_interval` generations;
    `stop_event` set, SIGINT or SIGTERM stop it cleanly and `restart` replaces island processes
    that die. Every `report_interval` generations is an island's report tick: it reports then
    only when its front changed, else a heartbeat every 5th tick (docs/PROTOCOL.md; larger:
    fewer messages for the coordinator of many islands, and `stall_rounds` counts ticks of that
    many generations; sync runs report at epochs). `time_limit_s` bounds either (seconds
    of wall time, mission precomputation included). `threads`: plans scored side by side by
    each island (None: the cores this process may use divided among the local islands, at
    least 1); the front does not depend on it.

    archive: "epsilon" (default; resolutions from the mission, any replaced by `epsilon`, e.g.
    {"makespan_s": 300}) or "full" (the paper's archive and rule). An epsilon archive that
    holds more than `archive_max_plans` plans (0: no cap) doubles every resolution until it holds
    at most that many (summary["archive"]: the final resolutions and each widening, by
    generation; island model: every island's archive and the global one). The run stops after
    `stall_generations` generations (island model: `stall_rounds` rounds of the global archive)
    without progress, or at `max_generations`.

    constraints: how invalid plans rank, "count" (the paper's rule, default) or "cv" (Deb's
    rule over the graded amounts, docs/MODEL.md section 5); restart_after N > 0: a run without
    a valid plan whose best has not improved for N generations keeps its best tenth and redraws
    the rest (0: never). Every island of the island model uses both.

    strategies: a StrategyMix or "nus,dus,dgs" (e.g. "geometric,harmonic,harmonic"); None is
    the paper's best mix on one island, and a distinct mix per island (the paper's best first)
    in the island model. Same mission, settings and seed: the same front on one island.

    sync (island model): the reproducible mode (docs/PROTOCOL.md, "Sync mode"): islands migrate
    and report at fixed epochs and use migrants, and the coordinator fronts, in slot order, so
    the same mission, settings, seed and island count give the same front, threads or
    processes alike; `stall_rounds` then counts epochs. A wait longer than `sync_timeout_s`
    (a lost or stuck island) lets the run go on, and summary["reproducibility"] says where it
    stopped being reproducible. One island is reproducible anyway.
    mixes (island model): "fixed" (each island keeps its slot's mix) or "adaptive": every
    `adapt_every` rounds (sync: epochs) the island whose plans hold the least of the global
    archive switches to a mix drawn by credit (docs/MODEL.md, "Adaptive mixes");
    summary["islands"][k]["mix_history"] lists each island's mixes by generation.
    cp_seed_s: deterministic seconds of CP-SAT (docs/MODEL.md, "The constraint-programming
    seed"): first a check that some plan can be valid at all (if not, `InfeasibleMissionError`
    names the constraints in conflict, before any search), then seed plans put into generation 0
    (each island seeds itself, with its own seed; the seed gets cp_seed_s per 16 tasks). 0 turns both off: the paper's random start.
    Raises `MissionError` for a bad mission file (a task line through a no-fly zone included,
    as `load_mission`; a `Mission` object that has one is solved, every plan breaking `path`),
    ValueError for bad settings.
    """
    # Every bound first (common/search/bounds.py): a bad setting fails at once, naming its
    # keyword, not after the mission's precompute (seconds on a large mission).
    check_bounds({
        "islands": islands, "max_generations": max_generations, "stall_generations": stall_generations,
        "population_size": population_size, "offspring_size": offspring_size, "mutation_rate": mutation_rate,
        "migration_interval": migration_interval, "migrants": migrants, "report_interval": report_interval,
        "sync_timeout_s": sync_timeout_s, "adapt_every": adapt_every, "stall_rounds": stall_rounds,
        "time_limit_s": time_limit_s, "epsilon": epsilon, "restart_after": restart_after, "threads": threads,
        "cp_seed_s": cp_seed_s, "archive_max_plans": archive_max_plans,
    })
    began = time.perf_counter()
    loaded = _as_mission(mission)
    fitness = _fitness(loaded)
    precompute_s = time.perf_counter() - began
    mix = _mix(strategies)
    spec = archive_spec_with(fitness, archive, epsilon)
    settings = EngineSettings(
        population_size=population_size,
        offspring_size=offspring_size,
        mutation_rate=mutation_rate,
        stall_generations=stall_generations,
        max_generations=max_generations,
        archive=spec.kind,
        epsilon=spec.epsilon if spec.kind is ArchiveKind.EPSILON else None,
        constraints=_constraint_rule(constraints),
        restart_after=restart_after,
        cp_seed_s=cp_seed_s,
        archive_max_plans=archive_max_plans,
    )
    try:
        mix_mode = MixMode(mixes)
    except ValueError:
        raise ValueError(f"mixes must be fixed or adaptive, got {mixes!r}") from None
    if mix_mode is MixMode.ADAPTIVE and islands == 1:
        raise ValueError("mixes='adaptive' needs the island model (islands > 1): one island has no one to compare with")
    island_threads = default_threads(islands) if threads is None else threads
    if settings.cp_seed_s > 0:
        refuse_infeasible(fitness, settings.cp_seed_s, loaded.source or loaded.name)
    if islands == 1:
        run = run_single_island(
            fitness, mix or StrategyMix.paper_best(), settings, seed,
            mission_file=loaded.source, on_generation=on_generation,
            exact_hv_max_points=None if exact_hypervolume else EXACT_HV_MAX_POINTS, precompute_s=precompute_s,
            time_limit_s=time_limit_s, threads=island_threads,
        )
        summary = summary_document(run.front, run.summary)
        return SolveResult(fitness, run.front, summary, run.history_document())
    run_settings = RunSettings(
        **settings.as_dict(),  # type: ignore[arg-type]  # EngineSettings' fields, by name
        migration_interval=migration_interval,
        migrants=migrants,
        report_interval=report_interval,
        topology=TopologyKind(topology),
        sync=sync,
        sync_timeout_s=sync_timeout_s,
        mixes=mix_mode,
        adapt_every=adapt_every,
    )
    options = CoordinatorOptions(
        run_id=run_id or new_run_id(),
        zenoh=ZenohSettings(listen=(LOOPBACK_LISTEN,)),
        settings=run_settings,
        seed=seed,
        mix=None if mix is None or mix == StrategyMix.paper_best() else mix,
        rule=StopRule(
            expected_islands=islands,
            stall_rounds=stall_rounds if stall_rounds is not None else stall_generations,
            time_limit_s=time_limit_s,
            grace_s=60.0,
            join_timeout_s=120.0,
        ),
    )
    stop = stop_event or threading.Event()
    all_gone = threading.Event()
    local = LocalIslands(islands, options.run_id, in_process, all_gone, restart=restart, threads=island_threads)
    try:
        with stop_on_signals(stop):
            coordinated = run_coordinator(fitness, options, stop, on_ready=local.start, give_up=all_gone)
    finally:
        local.finish(timeout_s=15.0)
    if local.errors:
        raise local.errors[0]
    result = coordinated.result
    summary = summary_of_run(fitness, loaded.source, coordinated.settings, seed, result)
    summary["precompute_s"] = precompute_s
    return SolveResult(fitness, front_of_run(fitness, result), summary, coordinated.history)
