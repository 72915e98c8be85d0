"""How the planner scales past the paper's 16 tasks: for generated missions of the bundled kind
(`wrnsga generate --tasks N --uavs M`), the time to generate the mission, the precompute of
the fitness tables, random plans evaluated per second (one thread), and a default short solve
(seed 1, capped in seconds): seconds and generations to its first valid plan, how it stopped,
its front and the archive's widenings.

    python bench/scaling.py [--sizes 16/8,32/14,48/20,64/26,96/40] [--seed 1] [--solve-s 30]
                            [--json PATH]

Missions are generated in a temporary folder and not kept (96 tasks is ~0.3 MB).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from fitness import plans_per_second  # noqa: E402

import wrnsga  # noqa: E402
from common.files.mission_file import load_mission  # noqa: E402
from common.search.uniform import uniform_genomes  # noqa: E402
from island.engine import EngineReport  # noqa: E402
from missions.generator import generate_mission, write_dataset  # noqa: E402
from wrnsga.api import (  # noqa: E402
    _fitness as solve_fitness,  # the tables wrnsga.solve reuses for this mission
)

DEFAULT_SIZES = "16/8,32/14,48/20,64/26,96/40"
RANDOM_PLANS = 2000


def _sizes(text: str) -> list[tuple[int, int]]:
    return [(int(t), int(u)) for t, u in (part.split("/") for part in text.split(","))]


def measure(tasks: int, uavs: int, seed: int, solve_s: float, folder: Path) -> dict[str, object]:
    began = time.perf_counter()
    generated = generate_mission(tasks, uavs, seed)
    generate_s = time.perf_counter() - began
    path = folder / f"generated-{tasks}-{uavs}.json"
    write_dataset(generated, path, path.with_name(path.name.replace(".json", ".plan.json")))
    mission = load_mission(path)
    began = time.perf_counter()
    fitness = solve_fitness(mission)
    precompute_s = time.perf_counter() - began
    planted = wrnsga.evaluate(mission, path.with_name(path.name.replace(".json", ".plan.json")))
    assert planted["valid"], "the planted plan is not valid"
    random_plans = uniform_genomes(fitness.space, RANDOM_PLANS, np.random.default_rng(seed))
    rate = plans_per_second(fitness, random_plans)

    first_valid_at: list[float] = []
    search_began: list[float] = []

    def on_generation(engine: object, report: EngineReport) -> None:
        if not search_began:
            search_began.append(time.perf_counter())
        if report.first_valid_generation is not None and not first_valid_at:
            first_valid_at.append(time.perf_counter())

    # The cap counts from the call, precompute included: the tables are built already (cached).
    result = wrnsga.solve(mission, seed=seed, time_limit_s=solve_s, on_generation=on_generation)
    summary = result.summary
    archive = summary["archive"]
    return {
        "tasks": tasks,
        "uavs": uavs,
        "attempt": generated.attempt,
        "profile_flips": generated.generated.get("profile_flips", 0),
        "file_bytes": path.stat().st_size,
        "generate_s": round(generate_s, 2),
        "precompute_s": round(precompute_s, 2),
        "random_plans_per_s": round(rate),
        "solve_cap_s": solve_s,
        # Seconds of search (after the precompute) to the generation that held the first valid plan.
        "first_valid_s": None if not first_valid_at else round(first_valid_at[0] - search_began[0], 2),
        "first_valid_generation": summary["first_valid_generation"],
        "generations": summary["generations"],
        "stopped_by": summary["stopped_by"],
        "front_size": len(result.front),
        "widenings": [w["step"] for w in archive.get("widenings", [])],  # type: ignore[union-attr]
    }


def table(rows: list[dict[str, object]]) -> str:
    header = ("| tasks/UAVs | generate s | precompute s | random plans/s | first valid s | first valid gen "
              "| generations | stopped by | front | widenings at |")
    lines = [header, "|" + "---|" * (header.count("|") - 1)]
    for r in rows:
        first_s = "-" if r["first_valid_s"] is None else f"{r['first_valid_s']:.1f}"
        first_g = "-" if r["first_valid_generation"] is None else str(r["first_valid_generation"])
        widenings = ",".join(str(s) for s in r["widenings"]) or "-"  # type: ignore[attr-defined]
        lines.append(f"| {r['tasks']}/{r['uavs']} | {r['generate_s']:.1f} | {r['precompute_s']:.2f} | "
                     f"{r['random_plans_per_s']:,} | {first_s} | {first_g} | {r['generations']} | "
                     f"{r['stopped_by']} | {r['front_size']} | {widenings} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default=DEFAULT_SIZES, help="tasks/UAVs pairs, comma-separated")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--solve-s", type=float, default=30.0, help="cap of each solve, seconds")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for tasks, uavs in _sizes(args.sizes):
            rows.append(measure(tasks, uavs, args.seed, args.solve_s, Path(folder)))
            print(json.dumps(rows[-1]), flush=True)
    print(table(rows))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"seed": args.seed, "solve_cap_s": args.solve_s, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
