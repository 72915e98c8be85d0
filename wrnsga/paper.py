"""The paper's published figures for its datasets 1-16, to print next to ours: all-constant
NSGA-II (Table 2, first column) and the combination of geometric NUS, harmonic DUS and
harmonic DGS (Table 5). Mean and standard deviation over its 10 runs; the hypervolumes are on
the paper's own missions and normalisation, so only the directions compare, not the values."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

__all__ = ["PaperFigures", "CONSTANT", "COMBINATION", "paper_dataset"]


@dataclass(frozen=True, slots=True)
class PaperFigures:
    hypervolume: float
    hypervolume_std: float
    generations: float
    generations_std: float


def _table(rows: Mapping[int, tuple[float, float, float, float]]) -> dict[int, PaperFigures]:
    return {dataset: PaperFigures(*figures) for dataset, figures in rows.items()}


CONSTANT = _table({
    1: (0.80, 1e-6, 41, 6), 2: (0.72, 1e-3, 253, 19), 3: (0.69, 0.01, 395, 26), 4: (0.74, 0.02, 593, 46),
    5: (0.68, 0.04, 408, 32), 6: (0.63, 0.04, 697, 38), 7: (0.57, 0.08, 865, 41), 8: (0.40, 0.10, 968, 31),
    9: (0.26, 0.12, 1000, 1), 10: (0.15, 0.08, 1000, 0), 11: (0.05, 0.06, 1000, 0), 12: (1e-3, 2e-3, 1000, 0),
    13: (2e-5, 3e-5, 1000, 0), 14: (0.0, 0.0, 1000, 0), 15: (0.0, 0.0, 1000, 0), 16: (0.0, 0.0, 1000, 0),
})
COMBINATION = _table({
    1: (0.80, 1e-6, 39, 7), 2: (0.71, 4e-3, 203, 12), 3: (0.69, 0.03, 274, 21), 4: (0.74, 0.02, 486, 24),
    5: (0.68, 0.05, 334, 29), 6: (0.63, 0.02, 519, 37), 7: (0.56, 0.10, 703, 41), 8: (0.48, 0.09, 808, 34),
    9: (0.51, 0.08, 876, 31), 10: (0.36, 0.09, 916, 26), 11: (0.28, 0.12, 987, 9), 12: (0.31, 0.07, 998, 3),
    13: (0.26, 0.03, 1000, 1), 14: (0.29, 0.01, 1000, 0), 15: (0.16, 5e-3, 1000, 0), 16: (0.06, 5e-3, 1000, 0),
})


def paper_dataset(dataset: str, mission_file: str) -> int | None:
    """The paper's dataset id of a study's dataset: only a bundled `dataset-NN.json` has one."""
    if not dataset.isdigit() or Path(mission_file).name != f"dataset-{int(dataset):02d}.json":
        return None
    return int(dataset) if int(dataset) in CONSTANT else None
