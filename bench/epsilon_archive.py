"""Micro-benchmark: EpsilonArchive.update of ~300 archived points with batches of 300, 7 objectives.

Run: python bench_archive.py
"""

from __future__ import annotations

import time

import numpy as np

from epsilon_archive import EpsilonArchive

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


def main() -> None:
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
    print(f"numpy {np.__version__}; archive n={len(archive)}, k={N_OBJECTIVES}, "
          f"epsilon={epsilon:.4f}, batch m={BATCH}, {REPEATS} updates per scenario")
    for name, batches in scenarios.items():
        seconds, accepted, progress = time_updates(archive, batches)
        print(f"  {name}:\n    median {1e3 * np.median(seconds):.3f} ms, "
              f"p95 {1e3 * np.percentile(seconds, 95):.3f} ms, min {1e3 * seconds.min():.3f} ms; "
              f"mean accepted {accepted:.1f}/{BATCH}, progress rate {progress:.2f}")
    empty = EpsilonArchive(archive.epsilon, archive.anchors)
    seconds, accepted, _ = time_updates(empty, scenarios["fresh front samples (replacements and new boxes)"])
    print(f"  cold start (empty archive, fresh front samples):\n    median "
          f"{1e3 * np.median(seconds):.3f} ms, p95 {1e3 * np.percentile(seconds, 95):.3f} ms; "
          f"mean accepted {accepted:.1f}/{BATCH}")


if __name__ == "__main__":
    main()
