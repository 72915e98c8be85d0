"""The figure of a study (`DIR/study.png` and `.svg`): per dataset, plain NSGA-II (all
constant) against the paper's best combination, one box and the runs' dots each, for the
hypervolume, the generation of the first valid plan (where the weighted start shows in our
study; symmetric log scale, since it spans 0 to several hundred), the generations to stop (the
paper's claim) and, when the runs have it, the generation reaching 95 % of the reachable
target (docs/MODEL.md, "Time to target"). Runs without a value (no valid plan, target never
reached) are counted above their dataset."""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from wrnsga.plots import plt, save_figure
from wrnsga.study import run_values, study_configurations

__all__ = ["study_figure", "write_study_figure"]

_SERIES = (("constant", "#7f7f7f"), ("combination", "#d62728"))
_JITTER_SEED = 7


def _box(ax: Axes, values: Sequence[Sequence[float]], positions: np.ndarray, colour: str, rng: np.random.Generator) -> None:
    drawn = [(p, v) for p, v in zip(positions, values) if v]
    if not drawn:
        return
    parts = ax.boxplot([v for _, v in drawn], positions=[p for p, _ in drawn], widths=0.32, patch_artist=True,
                       showfliers=False, manage_ticks=False)
    for patch in parts["boxes"]:
        patch.set(facecolor=colour, alpha=0.35, edgecolor=colour)
    for key in ("whiskers", "caps", "medians"):
        for line in parts[key]:
            line.set(color=colour)
    for position, v in drawn:
        ax.scatter(position + rng.uniform(-0.08, 0.08, len(v)), v, s=9, color=colour, zorder=3)


_PANELS = (
    ("hypervolume", "hypervolume\n(normalised per dataset)", False),
    ("first_valid_generation", "generation of the\nfirst valid plan\n(above: runs with none)", True),
    ("generations", "generations\nto stop", False),
    ("ttt_median_95_generation", "generation reaching 95 %\nof the reachable target\n(above: runs that never did)", True),
)


def study_figure(rows: Sequence[Mapping[str, object]], datasets: Sequence[str]) -> Figure:
    """The figure for runs.json's rows, datasets in the given order."""
    combination = [c for c in study_configurations() if c.study == "combination"]
    mixes = {c.label: str(c.mix) for c in combination}
    rng = np.random.default_rng(_JITTER_SEED)
    x = np.arange(len(datasets), dtype=float)
    panels = [p for p in _PANELS if any(row.get(p[0]) is not None for row in rows)]
    figure, axes = plt.subplots(len(panels), 1, figsize=(max(6.0, 0.8 * len(datasets) + 2.0), 3.5 * len(panels)),
                                sharex=True, squeeze=False)
    for ax, (key, label, count_missing) in zip(axes[:, 0], panels):
        for k, (series, colour) in enumerate(_SERIES):
            positions = x + (k - 0.5) * 0.38
            values = [run_values(rows, d, mixes[series], key) for d in datasets]
            _box(ax, values, positions, colour, rng)
            for position, dataset, found in zip(positions, datasets, values):
                missing = len(run_values(rows, dataset, mixes[series], "hypervolume")) - len(found)
                if missing and count_missing:
                    ax.annotate(str(missing), (position, 1.0), xycoords=("data", "axes fraction"),
                                ha="center", va="bottom", fontsize=7, color=colour)
        ax.set_ylabel(label)
        if key != "hypervolume":
            ax.set_yscale("symlog", linthresh=10)
        ax.grid(axis="y", alpha=0.3)
    bottom = axes[-1, 0]
    bottom.set_xticks(x, labels=list(datasets))
    bottom.set_xlabel("dataset")
    handles = [plt.Rectangle((0, 0), 1, 1, facecolor=c, alpha=0.5, edgecolor=c) for _, c in _SERIES]
    top = axes[0, 0]
    top.legend(handles, [f"constant ({mixes['constant']})", f"combination ({mixes['combination']})"],
               loc="upper right", fontsize=8)
    top.set_title("Plain NSGA-II against the paper's best combination, every run", pad=14)
    figure.tight_layout()
    return figure


def write_study_figure(result: Mapping[str, object], out_dir: Path) -> list[Path]:
    """DIR/study.png and DIR/study.svg from runs.json's content."""
    rows: Sequence[Mapping[str, object]] = result["runs"]  # type: ignore[assignment]
    datasets = list(dict.fromkeys(str(r["dataset"]) for r in rows))
    return save_figure(study_figure(rows, datasets), out_dir, "study")
