"""The epsilon archive's update cost: an archive of ~300 points in 7 objectives offered batches
of 300 newcomers (an island's offspring), in scenarios from a late run (almost all rejected) to
a front being swept, and from an empty archive.

    python bench/epsilon_archive.py [--json PATH]

Bar: well under a generation's fitness time (dataset 16: ~80 ms for 300 plans).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common.search.epsilon_archive import EpsilonArchive  # noqa: E402

N_OBJECTIVES = 7
BATCH = 300
TARGET_SIZE = 300
REPEATS = 300


def front_points(rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 7) points on the positive unit sphere: a mutually non-dominated front."""
    directions = np.abs(rng.standard_normal((count, N_OBJECTIVES)))
    return directions / np.linalg.norm(directions, axis=1, keepdims=True)


def archive_of_size(rng: np.random.Generator, target: int) -> EpsilonArchive:
    """Archive on the sphere front whose epsilon is tuned until it holds about `target` points."""
    pool = front_points(rng, 20_000)
    low, high = 0.01, 1.0
    for _ in range(30):
        epsilon = np.sqrt(low * high)
        archive = EpsilonArchive(np.full(N_OBJECTIVES, epsilon), np.zeros(N_OBJECTIVES))
        archive.update(pool)
        if abs(len(archive) - target) <= 5:
            break
        low, high = (epsilon, high) if len(archive) > target else (low, epsilon)
    return archive


def time_updates(archive: EpsilonArchive, batches: list[np.ndarray]) -> tuple[np.ndarray, float, float]:
    """Seconds per update (each on a fresh copy of `archive`), mean accepted, mean progress."""
    seconds = np.empty(len(batches))
    accepted = progress = 0
    for index, batch in enumerate(batches):
        trial = archive.copy()
        start = time.perf_counter()
        result = trial.update(batch)
        seconds[index] = time.perf_counter() - start
        accepted += result.n_accepted
        progress += result.progress
    return seconds, accepted / len(batches), progress / len(batches)


def main() -> dict[str, object]:
    rng = np.random.default_rng(2024)
    archive = archive_of_size(rng, TARGET_SIZE)
    epsilon = archive.epsilon[0]
    late_batches = [
        archive.objectives[rng.integers(0, len(archive), BATCH)]
        + np.abs(rng.normal(0.0, 0.3 * epsilon, (BATCH, N_OBJECTIVES)))
        for _ in range(REPEATS)
    ]
    scenarios = {
        "late run (archive members + noise, mostly rejected)": late_batches,
        "late run + one newcomer 1000 boxes away (16-bit box comparisons)": [
            np.vstack([batch[:-1], np.full((1, N_OBJECTIVES), 1000 * epsilon)])
            for batch in late_batches
        ],
        "late run + one newcomer 1e10 boxes away (64-bit box comparisons)": [
            np.vstack([batch[:-1], np.full((1, N_OBJECTIVES), 1e10 * epsilon)])
            for batch in late_batches
        ],
        "fresh front samples (replacements and new boxes)": [
            front_points(rng, BATCH) for _ in range(REPEATS)
        ],
        "improving front (0.9x scaled samples, archive swept)": [
            0.9 * front_points(rng, BATCH) for _ in range(REPEATS)
        ],
    }
    rows = []
    for name, batches in scenarios.items():
        seconds, accepted, progress = time_updates(archive, batches)
        rows.append({"scenario": name, "median_ms": 1e3 * float(np.median(seconds)),
                     "p95_ms": 1e3 * float(np.percentile(seconds, 95)), "accepted": accepted, "progress_rate": progress})
    empty = EpsilonArchive(archive.epsilon, archive.anchors)
    seconds, accepted, progress = time_updates(empty, scenarios["fresh front samples (replacements and new boxes)"])
    rows.append({"scenario": "cold start (empty archive, fresh front samples)", "median_ms": 1e3 * float(np.median(seconds)),
                 "p95_ms": 1e3 * float(np.percentile(seconds, 95)), "accepted": accepted, "progress_rate": progress})
    print(f"archive n={len(archive)}, k={N_OBJECTIVES}, batch m={BATCH}, {REPEATS} updates per scenario "
          f"(numpy {np.__version__})")
    print(f"{'scenario':<68} {'median ms':>9} {'p95 ms':>7} {'accepted':>8} {'progress':>8}")
    for row in rows:
        print(f"{row['scenario']:<68} {row['median_ms']:>9.3f} {row['p95_ms']:>7.3f} {row['accepted']:>8.1f} "
              f"{row['progress_rate']:>8.2f}")
    return {"archive_size": len(archive), "batch": BATCH, "repeats": REPEATS, "rows": rows}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", type=Path, help="write the figures here")
    arguments = parser.parse_args()
    figures = main()
    if arguments.json:
        arguments.json.write_text(json.dumps(figures, indent=2) + "\n")
