"""The WRNSGA-II engine of one island (paper section 3.3, Figure 5), transport-free.

One `step()` is one generation. Generation 0 draws `offspring_size` weighted random plans (the
paper's lambda individuals), evaluates them and keeps the best `population_size` (mu). Every
later generation draws 2 x lambda parents by tournament on (rank, crowding), makes lambda
children (`common.search.variation.vary`: crossover, weighted mutation, repair), evaluates them with
any immigrants, and keeps the best mu of parents + children + immigrants by constrained NSGA-II
survival (`common.search.nsga2`). Identical plans (same `Genomes.keys()`) enter a pool once; the newer
copy is kept, and newer plans win full ties, so that equally bad invalid plans drift.

Archive and stopping rule (docs/MODEL.md, "Archives and stopping"):
  * `settings.archive` "epsilon" (the default): the archive is an epsilon-dominance archive of
    the valid plans evaluated so far (`common.search.plan_archive`), with resolutions
    `settings.epsilon` (None: the mission's defaults, `common.fitness.scales`). A generation
    makes PROGRESS when a plan entered a box that was not occupied (epsilon-progress); a better
    plan inside an occupied box is kept but is no progress. Past `settings.archive_max_plans`
    plans it doubles every resolution (a widening, no progress; `archive_summary()`).
  * "full" (the paper's archive): the non-dominated set of every valid plan evaluated so far
    (elitist: a plan leaves only when a newcomer dominates it), one plan per distinct objective
    vector (a newcomer equal in all seven objectives to an archived plan does not enter, so
    plans that differ only in genes that fly the same do not churn it). A generation makes
    progress when the archive's set of plan keys after it differs from the one before it,
    which with the incumbent rule is exactly "some newcomer entered the archive".
  * `stalled_generations` counts the consecutive generations, up to and including the latest,
    without progress, counted only once a valid plan exists (a run without a valid plan never
    converges; it runs to `max_generations`, as in the paper's datasets 15-16).
  * `converged` once stalled_generations >= stall_generations; the run is `finished` when it has
    converged or its generation index reached max_generations.
  * `archive_log()` lists every plan that ever entered the archive with the generations it
    entered and left: the archive at any generation, for hypervolume over time on any bounds.

Invalid plans (`settings.constraints`, docs/MODEL.md section 5): "count" (the paper's rule,
the default) ranks them by violation count in survival and tournaments, "cv" by their total
constraint violation (Deb's rule); valid plans beat invalid ones either way. Restart
(`settings.restart_after` N > 0): while the archive holds no valid plan and the population's
best (by that rule) has not improved for N generations, the next generation keeps the best
max(1, mu // 10) survivors and redraws the rest: lambda // 3 mutants of those and
lambda - lambda // 3 weighted random plans (Borg's restart); `restarts` counts them.
Seeding (`settings.cp_seed_s` > 0): when generation 0's random draw holds no valid plan, the
greedy and CP-SAT seed plans of `common.feasibility.seed` join it before survival (docs/MODEL.md
section 12); they come from their own generator and CP-SAT's deterministic time, so a seeded
run is as reproducible as an unseeded one, and an unseeded run is unchanged.

Randomness comes only from the engine's `numpy.random.default_rng(seed)`; `snapshot()` and
`restore()` carry its state so a restored engine continues bit-identically.

`survival` (keyword of `Engine`) swaps the survival step for another rule
(`common.search.survival`; `bench/peers.py` plugs pymoo's NSGA-III and AGE-MOEA2 in); the
default is NSGA-II's. Only the default can be snapshotted: another rule's state (a running
normalisation, its own generator) is not plain data.
"""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from common.mission.encoding import Genomes, PlanBatch
from common.errors import WrnsgaError
from common.search.bounds import field_problems
from common.search.nsga2 import tournament
from common.search.pareto import plan_keys, unique_rows
from common.search.plan_archive import (
    DEFAULT_ARCHIVE_MAX_PLANS,
    ArchiveKind,
    ArchiveLog,
    ArchiveSpec,
    PlanArchive,
    Widening,
)
from common.search.stall import StallRule
from common.search.strategies import StrategyKind, StrategyMix
from common.search.survival import ConstraintRule, Survival, nsga2_survival
from common.search.variation import OPERATORS, random_population, vary

if TYPE_CHECKING:
    from common.feasibility.seed import SeedResult
    from common.fitness.evaluator import Fitness

__all__ = [
    "SNAPSHOT_FORMAT",
    "EngineSettings",
    "EngineReport",
    "EngineOrderError",
    "StallRule",
    "Engine",
]

SNAPSHOT_FORMAT = "wrnsga-engine/1"


class EngineOrderError(WrnsgaError):
    """An engine method called before the state it needs exists (e.g. `front()` before `step()`),
    or a snapshot that does not fit."""


@dataclass(frozen=True, slots=True)
class EngineSettings:
    """Run parameters; defaults are the paper's (30 + 300, 10 % mutation, stop after 10
    generations without progress or 1000 generations, binary tournament). archive and epsilon
    (seven resolutions in `OBJECTIVES` order, or None for the mission's defaults): see the
    module docstring. archive_max_plans: the epsilon archive widens its boxes whenever it holds
    more plans (0: never; `common.search.plan_archive`)."""

    population_size: int = 30
    offspring_size: int = 300
    mutation_rate: float = 0.1
    stall_generations: int = 10
    max_generations: int = 1000
    tournament_size: int = 2
    archive: ArchiveKind = ArchiveKind.EPSILON
    epsilon: tuple[float, ...] | None = None
    constraints: ConstraintRule = ConstraintRule.COUNT
    restart_after: int = 0
    """Generations without a better invalid best before a restart; 0: never restart."""
    #: Deterministic seconds of CP-SAT for seed plans added to generation 0 when its random draw
    #: holds no valid plan (`common.feasibility`, docs/MODEL.md section 12); 0 (the paper's
    #: engine) draws generation 0 at random only. The CLI and API default to 2.
    cp_seed_s: float = 0.0
    archive_max_plans: int = DEFAULT_ARCHIVE_MAX_PLANS

    def __post_init__(self) -> None:
        problems = field_problems(self)  # every bound, from common/search/bounds.py
        try:
            object.__setattr__(self, "constraints", ConstraintRule(self.constraints))
        except ValueError:
            problems.append(f"constraints must be count or cv, got {self.constraints!r}")
        try:
            object.__setattr__(self, "archive", ArchiveKind(self.archive))
        except ValueError:
            problems.append(f"archive must be epsilon or full, got {self.archive!r}")
        if self.epsilon is not None:
            object.__setattr__(self, "epsilon", tuple(float(e) for e in self.epsilon))
            if len(self.epsilon) != 7:
                problems.append(f"epsilon must be 7 resolutions, got {list(self.epsilon)}")
        if problems:
            raise ValueError("; ".join(problems))

    def as_dict(self) -> dict[str, object]:
        """Plain data (JSON and msgpack): the archive kind as its name, epsilon as a list."""
        plain = asdict(self)
        plain["archive"] = self.archive.value
        plain["constraints"] = self.constraints.value
        plain["epsilon"] = None if self.epsilon is None else list(self.epsilon)
        return plain


@dataclass(frozen=True, slots=True)
class EngineReport:
    """State after the latest generation.

    generation: index of the latest generation (0 = initial population); evaluations: plans
    evaluated so far (children and immigrants included); front_size: plans in `front()`;
    valid_plans: valid plans in the current population; first_valid_generation: the generation
    that evaluated the first valid plan (None: none yet); stalled_generations, converged,
    front_changed: see the module docstring.
    """

    generation: int
    evaluations: int
    front_size: int
    valid_plans: int
    first_valid_generation: int | None
    stalled_generations: int
    converged: bool
    front_changed: bool
    restarts: int = 0


class Engine:
    """WRNSGA-II on one island: `step()` in a loop until `finished`; `front()`, `emigrants(k)`,
    `immigrate(genomes)`, `report()` between steps; `snapshot()` / `restore()` for checkpoints.
    `threads` score each generation's plans side by side (`common.fitness.parallel`): any count
    gives the same run bit for bit."""

    def __init__(
        self, fitness: "Fitness", mix: StrategyMix, settings: EngineSettings, seed: int,
        *, survival: Survival = nsga2_survival, threads: int = 1,
    ) -> None:
        from common.fitness.scales import archive_spec_for  # builds the defaults from the mission
        self._fitness = fitness
        self._survival = survival
        if threads < 1:
            raise ValueError(f"threads must be at least 1, got {threads}")
        self._threads = threads  # evaluation threads: the same plans and scores for any count
        self._space = fitness.space
        self._mix = mix
        self._settings = settings
        self._seed = int(seed)
        self._rng = np.random.default_rng(self._seed)
        self._generation = -1
        self._evaluations = 0
        self._population: PlanBatch | None = None  # survivors, best first
        self._rank = np.zeros(0, dtype=np.int64)
        self._crowding = np.zeros(0)
        self._archive_spec = archive_spec_for(fitness, settings.archive, settings.epsilon)
        self._archive = PlanArchive(self._archive_spec, settings.archive_max_plans)
        self._log = ArchiveLog()
        self._population_keys: list[bytes] = []  # aligned with the population's rows
        self._immigrants: list[Genomes] = []
        self._stall = StallRule(settings.stall_generations)
        self._best_invalid = np.inf  # the best ranking key while no valid plan exists
        self._since_better = 0  # generations since it improved
        self._restarts = 0
        self._seeding: SeedResult | None = None

    # -- properties ---------------------------------------------------------------------------
    @property
    def settings(self) -> EngineSettings:
        return self._settings

    @property
    def mix(self) -> StrategyMix:
        return self._mix

    def set_mix(self, mix: StrategyMix) -> None:
        """Breed the next generations with `mix` (an adaptive run's switch, docs/MODEL.md
        "Adaptive mixes"). Only the weighted tables that `random_population`, `vary` and the
        repair draw from change: population, archive, stall counter and generator stay, so the
        search goes on where it is instead of restarting. Call it between steps; a snapshot taken
        afterwards carries the new mix."""
        self._mix = mix

    @property
    def archive_spec(self) -> ArchiveSpec:
        """The archive's kind and resolutions, resolved from the mission once (the ones it began
        with; `archive_summary` has the widened ones)."""
        return self._archive_spec

    def archive_summary(self, names: Sequence[str]) -> dict[str, object]:
        """summary.json's `archive`: kind, resolutions, and for an epsilon archive its cap, final
        resolutions and widenings (docs/MODEL.md, "Archives and stopping")."""
        return self._archive.as_summary(names)

    @property
    def seed(self) -> int:
        return self._seed

    @property
    def seeding(self) -> SeedResult | None:
        """Generation 0's seed plans and their cost (None: seeding off or not run yet)."""
        return self._seeding

    @property
    def generation(self) -> int:
        """Index of the latest generation; -1 before the first `step()`."""
        return self._generation

    @property
    def finished(self) -> bool:
        """Converged (stopping rule) or max_generations reached. `step()` may still be called."""
        return self._generation >= 0 and (
            self._stall.converged or self._generation >= self._settings.max_generations
        )

    # -- the generation -----------------------------------------------------------------------
    def _evaluate(self, genomes: Genomes) -> PlanBatch:
        evaluation = self._fitness.evaluate(genomes, self._threads)
        self._evaluations += len(genomes)
        return PlanBatch(
            genomes,
            np.asarray(evaluation.objectives, dtype=np.float64),
            np.asarray(evaluation.total, dtype=np.int32),
            np.asarray(evaluation.cv, dtype=np.float64),
        )

    def _ranking(self, batch: PlanBatch) -> np.ndarray:
        """What survival and tournaments rank invalid plans by: the count or cv (0: valid)."""
        return batch.cv if self._settings.constraints is ConstraintRule.CV else batch.violations

    def _restart_due(self) -> bool:
        after = self._settings.restart_after
        return after > 0 and self._archive_front() is None and self._since_better >= after

    def _restart_children(self, population: PlanBatch) -> tuple[PlanBatch, Genomes]:
        """The elites a restart keeps and the plans it draws (see the module docstring)."""
        settings = self._settings
        elites = population.take(slice(0, max(1, settings.population_size // 10)))
        n_mutants = settings.offspring_size // 3
        parents = elites.genomes.take(self._rng.integers(0, len(elites), size=n_mutants))
        mutants = OPERATORS["mutation"](self._space, self._mix, parents, parents, settings.mutation_rate, self._rng)
        drawn = random_population(self._space, self._mix, settings.offspring_size - n_mutants, self._rng)
        self._restarts += 1
        self._since_better = 0
        return elites, Genomes.concat([mutants, drawn])

    def _track_best(self) -> None:
        """Feed the restart rule with the population's best ranking key."""
        assert self._population is not None
        best = float(self._ranking(self._population).min()) if len(self._population) else np.inf
        if best < self._best_invalid:
            self._best_invalid = best
            self._since_better = 0
        else:
            self._since_better += 1
    def _seed_plans(self) -> Genomes:
        """Generation 0's CP-SAT and greedy seed plans (`common.feasibility.seed`), asked for only
        when the random draw holds no valid plan: where it does, seeds that all share the
        fastest legs crowd the population (dataset 4, seed 1: hypervolume 0.550 against 0.604
        unseeded on shared bounds, stopped at generation 201 against 385). From a generator of
        their own, after the draw, so the random part stays the unseeded run's."""
        from common.feasibility.seed import seed_plans

        self._seeding = seed_plans(self._fitness, self._settings.cp_seed_s, self._seed)
        return self._seeding.genomes

    def _take_immigrants(self) -> list[Genomes]:
        immigrants, self._immigrants = self._immigrants, []
        return immigrants

    def step(self) -> EngineReport:
        """Run one generation and report on it; the first call builds generation 0."""
        settings = self._settings
        if self._population is None:
            newcomers = [random_population(self._space, self._mix, settings.offspring_size, self._rng)]
            newcomers += self._take_immigrants()
            fresh = self._evaluate(Genomes.concat(newcomers) if len(newcomers) > 1 else newcomers[0])
            if settings.cp_seed_s > 0 and not (fresh.violations == 0).any():
                fresh = PlanBatch.concat([fresh, self._evaluate(self._seed_plans())])
            pool, pool_keys = fresh, plan_keys(fresh.genomes)
        elif self._restart_due():
            elites, drawn = self._restart_children(self._population)
            elite_keys = self._population_keys[: len(elites)]
            newcomers = [drawn, *self._take_immigrants()]
            fresh = self._evaluate(Genomes.concat(newcomers) if len(newcomers) > 1 else drawn)
            fresh_keys = plan_keys(fresh.genomes)
            pool = PlanBatch.concat([fresh, elites])
            pool_keys = fresh_keys + elite_keys
        else:
            population = self._population
            n = settings.offspring_size
            pick_a = tournament(self._rank, self._crowding, n, self._rng, settings.tournament_size)
            pick_b = tournament(self._rank, self._crowding, n, self._rng, settings.tournament_size)
            children = vary(
                self._space,
                self._mix,
                population.genomes.take(pick_a),
                population.genomes.take(pick_b),
                settings.mutation_rate,
                self._rng,
            )
            newcomers = [children, *self._take_immigrants()]
            fresh = self._evaluate(Genomes.concat(newcomers) if len(newcomers) > 1 else children)
            fresh_keys = plan_keys(fresh.genomes)
            pool = PlanBatch.concat([fresh, population])  # newer first: they win full ties
            pool_keys = fresh_keys + self._population_keys
        unique = unique_rows(pool_keys)
        if unique.size < len(pool):
            pool = pool.take(unique)
            pool_keys = [pool_keys[i] for i in unique]
        survivors = self._survival(pool.objectives, self._ranking(pool), settings.population_size)
        keep = survivors.indices
        self._population = pool.take(keep)
        self._population_keys = [pool_keys[i] for i in keep]
        self._rank, self._crowding = survivors.rank, survivors.crowding
        self._generation += 1
        self._update_archive(fresh)
        self._track_best()
        return self.report()

    def _update_archive(self, fresh: PlanBatch) -> None:
        """Archive update of either kind (see the module docstring); feeds the stopping rule."""
        valid = np.flatnonzero(fresh.violations == 0)
        change = self._archive.offer(fresh.take(valid), self._generation) if valid.size else None
        front = self._archive.front()
        self._stall.update(self._generation, front is not None, change is not None and change.progress)
        if change is None or not (change.entered or change.progress or change.widened):
            return
        assert front is not None
        if self._archive.spec.kind is ArchiveKind.FULL:  # its change, not the whole front
            assert change.entering is not None
            left = [] if change.leaving is None else plan_keys(change.leaving.genomes)
            self._log.record_change(self._generation, self._evaluations, change.entering.objectives,
                                    plan_keys(change.entering.genomes), left)
        else:
            self._log.record(self._generation, self._evaluations, front.objectives, plan_keys(front.genomes))

    def archive_log(self) -> dict[str, object]:
        """Every plan that entered the archive: objectives (n, 7), the generation it entered and
        the one it left (-1: still in), and per logged generation its evaluation count
        (docs/MODEL.md, "Time to target")."""
        return self._log.document()

    # -- queries ------------------------------------------------------------------------------
    def _require_started(self, what: str) -> PlanBatch:
        if self._population is None:
            raise EngineOrderError(f"Engine.{what}() needs a generation: call step() first")
        return self._population

    def front(self) -> PlanBatch:
        """The archive's plans (full: in the order they entered; epsilon: in the order of their
        boxes); with no valid plan yet, the current population's least-violating plans by the
        run's rule: the fewest violations, or the least cv (objectives of those mean nothing)."""
        population = self._require_started("front")
        archive = self._archive.front()
        if archive is not None:
            return archive
        ranking = self._ranking(population)
        return population.take(np.flatnonzero(ranking == ranking.min()))

    def population(self) -> PlanBatch:
        """The current population (mu plans), best first by survival order."""
        return self._require_started("population")

    def emigrants(self, k: int) -> PlanBatch:
        """The k best plans of the current population by survival order (fewer if it is smaller)."""
        if k < 0:
            raise ValueError(f"k must be >= 0, got {k}")
        return self._require_started("emigrants").take(slice(0, k))

    def immigrate(self, genomes: Genomes) -> None:
        """Queue plans from elsewhere: they are evaluated here (their numbers never trusted) and
        join the next survival. Shapes must fit this mission."""
        space = self._space
        problems = genomes.shape_problems(space.n_tasks, space.n_uavs, space.n_gcs, space.n_sensor_types)
        if problems:
            raise ValueError("immigrants do not fit this mission: " + "; ".join(problems))
        if len(genomes):
            self._immigrants.append(genomes.copy())

    def report(self) -> EngineReport:
        population = self._require_started("report")
        return EngineReport(
            generation=self._generation,
            evaluations=self._evaluations,
            front_size=len(self.front()),
            valid_plans=int((population.violations == 0).sum()),
            first_valid_generation=self._stall.first_valid_step,
            stalled_generations=self._stall.stalled,
            converged=self._stall.converged,
            front_changed=self._stall.changed,
            restarts=self._restarts,
        )

    # -- checkpoints --------------------------------------------------------------------------
    def snapshot(self) -> dict[str, object]:
        """Plain, msgpack-able data: numbers, strings, lists, dicts and bytes (arrays as dtype,
        shape and raw bytes; the RNG state as JSON text, its integers exceed 64 bits). Raises
        EngineOrderError with a survival other than NSGA-II's (its state is not plain data)."""
        if self._survival is not nsga2_survival:
            raise EngineOrderError(
                f"Engine.snapshot() needs the default NSGA-II survival, this engine runs {self._survival!r}"
            )
        pending = Genomes.concat(self._immigrants) if self._immigrants else None
        archived = self._archive_front()
        return {
            "format": SNAPSHOT_FORMAT,
            "settings": self._settings.as_dict(),
            "mix": list(self._mix.as_tuple()),
            "seed": self._seed,
            "rng": json.dumps(self._rng.bit_generator.state),
            "generation": self._generation,
            "evaluations": self._evaluations,
            "stall": {
                "stalled": self._stall.stalled,
                "first_valid_generation": self._stall.first_valid_step,
                "changed": self._stall.changed,
            },
            "restart": {
                "best": None if not np.isfinite(self._best_invalid) else self._best_invalid,
                "since_better": self._since_better,
                "restarts": self._restarts,
            },
            "population": None if self._population is None else _batch_to_plain(self._population),
            "rank": _array_to_plain(self._rank),
            "crowding": _array_to_plain(self._crowding),
            "archive": None if archived is None else _batch_to_plain(archived),
            "archive_log": self._log.to_plain(),
            "archive_widenings": [w.as_summary() for w in self._archive.widenings],
            "immigrants": None if pending is None else _genomes_to_plain(pending),
        }

    def _archive_front(self) -> PlanBatch | None:
        return self._archive.front()

    @classmethod
    def restore(cls, fitness: "Fitness", snapshot: dict[str, object]) -> "Engine":
        """An engine that continues exactly where `snapshot()` was taken (same fitness mission)."""
        if snapshot.get("format") != SNAPSHOT_FORMAT:
            raise EngineOrderError(f"expected an engine snapshot {SNAPSHOT_FORMAT!r}, got {snapshot.get('format')!r}")
        # Snapshots from before the archive's cap never widened (as the wire reads such settings).
        settings = EngineSettings(**{"archive_max_plans": 0, **snapshot["settings"]})  # type: ignore[arg-type, dict-item]
        mix = StrategyMix(*(StrategyKind(k) for k in snapshot["mix"]))  # type: ignore[union-attr,attr-defined]
        engine = cls(fitness, mix, settings, int(snapshot["seed"]))  # type: ignore[arg-type,call-overload]
        engine._rng.bit_generator.state = json.loads(str(snapshot["rng"]))
        engine._generation = int(snapshot["generation"])  # type: ignore[arg-type,call-overload]
        engine._evaluations = int(snapshot["evaluations"])  # type: ignore[arg-type,call-overload]
        stall = snapshot["stall"]
        assert isinstance(stall, dict)
        engine._stall.stalled = int(stall["stalled"])
        engine._stall.first_valid_step = stall["first_valid_generation"]
        engine._stall.changed = bool(stall["changed"])
        restart = snapshot.get("restart")  # absent from snapshots before restarts: none yet
        if isinstance(restart, dict):
            engine._best_invalid = np.inf if restart["best"] is None else float(restart["best"])
            engine._since_better = int(restart["since_better"])
            engine._restarts = int(restart["restarts"])
        population = snapshot["population"]
        if population is not None:
            engine._population = _batch_from_plain(population)  # type: ignore[arg-type]
            engine._population_keys = plan_keys(engine._population.genomes)
            space = engine._space
            problems = engine._population.genomes.shape_problems(
                space.n_tasks, space.n_uavs, space.n_gcs, space.n_sensor_types
            )
            if problems:
                raise EngineOrderError("snapshot does not fit this mission: " + "; ".join(problems))
        engine._rank = _array_from_plain(snapshot["rank"])  # type: ignore[arg-type]
        engine._crowding = _array_from_plain(snapshot["crowding"])  # type: ignore[arg-type]
        if snapshot["archive"] is not None:
            archived = _batch_from_plain(snapshot["archive"])  # type: ignore[arg-type]
            widenings = [Widening.from_summary(w) for w in snapshot.get("archive_widenings") or ()]  # type: ignore[attr-defined]
            engine._archive.restore(archived, widenings)  # full: re-entered in their order
        if snapshot.get("archive_log") is not None:
            engine._log = ArchiveLog.from_plain(snapshot["archive_log"])  # type: ignore[arg-type]
        if snapshot["immigrants"] is not None:
            engine._immigrants = [_genomes_from_plain(snapshot["immigrants"])]  # type: ignore[arg-type]
        return engine


# -- plain-data codecs of arrays (dtype, shape, bytes) ----------------------------------------
def _array_to_plain(a: np.ndarray) -> dict[str, object]:
    a = np.ascontiguousarray(a)
    return {"dtype": a.dtype.str, "shape": list(a.shape), "data": a.tobytes()}


def _array_from_plain(d: dict[str, object]) -> np.ndarray:
    shape = tuple(int(s) for s in d["shape"])  # type: ignore[union-attr,attr-defined]
    return np.frombuffer(bytes(d["data"]), dtype=np.dtype(str(d["dtype"]))).reshape(shape).copy()  # type: ignore[arg-type,call-overload]


def _genomes_to_plain(g: Genomes) -> dict[str, object]:
    return {name: _array_to_plain(a) for name, a in g.as_arrays().items()}


def _genomes_from_plain(d: dict[str, object]) -> Genomes:
    return Genomes.from_arrays({name: _array_from_plain(v) for name, v in d.items()})  # type: ignore[arg-type]


def _batch_to_plain(b: PlanBatch) -> dict[str, object]:
    return {
        "genomes": _genomes_to_plain(b.genomes),
        "objectives": _array_to_plain(b.objectives),
        "violations": _array_to_plain(b.violations),
        "cv": _array_to_plain(b.cv),
    }


def _batch_from_plain(d: dict[str, object]) -> PlanBatch:
    return PlanBatch(
        _genomes_from_plain(d["genomes"]),  # type: ignore[arg-type]
        _array_from_plain(d["objectives"]),  # type: ignore[arg-type]
        _array_from_plain(d["violations"]),  # type: ignore[arg-type]
        _array_from_plain(d["cv"]) if d.get("cv") is not None else None,  # type: ignore[arg-type]  # absent: the count
    )
