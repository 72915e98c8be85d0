"""Figures of a run (paper section 4, Figures 7-9): parallel coordinates of the front on
z-scores coloured by clusters, RadViz with the same colours, a map of the mission with a plan's
routes, a Gantt chart of that plan, and convergence curves when the run kept a history.

matplotlib with the Agg backend; every figure is written as PNG and SVG. Clusters are k-means
(`scipy.cluster.vq.kmeans2`, k-means++ seeding from a fixed seed) on the z-scores, so the same
front always gets the same colours.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle, Patch, Polygon as PolygonPatch  # noqa: E402

from common.fitness.evaluator import Fitness  # noqa: E402
from common.fitness.trajectory import UavTrajectory  # noqa: E402
# The data the figures draw lives in run_data, shared with the interactive report; re-exported
# here because callers and tests know these names as `plots.*`.
from wrnsga.run_data import MixHistory, TimeToTarget  # noqa: E402
from wrnsga.run_data import (  # noqa: E402
    CATEGORY_COLOURS,
    CLUSTER_SEED,
    OBJECTIVE_LABELS,
    cluster_labels,
    convergence_series,
    gantt_bars,
    map_extent,
    mission_layers,
    read_history,
    short_name,
    zscores,
)

__all__ = [
    "OBJECTIVE_LABELS",
    "CLUSTER_SEED",
    "PALETTE",
    "zscores",
    "cluster_labels",
    "short_name",
    "save_figure",
    "parallel_coordinates_figure",
    "radviz_figure",
    "map_figure",
    "gantt_figure",
    "convergence_figure",
    "time_to_target_figure",
    "mix_history_figure",
    "read_history",
]

PALETTE = CATEGORY_COLOURS


def save_figure(figure: Figure, out_dir: Path, stem: str) -> list[Path]:
    """Write `figure` as DIR/stem.png (150 dpi) and DIR/stem.svg and close it."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{stem}.png", out_dir / f"{stem}.svg"]
    figure.savefig(paths[0], dpi=150, bbox_inches="tight", facecolor="white")
    figure.savefig(paths[1], bbox_inches="tight", facecolor="white")
    plt.close(figure)
    return paths


def _colour(label: int) -> str:
    return PALETTE[int(label) % len(PALETTE)]


def _cluster_legend(ax: Axes, labels: np.ndarray) -> None:
    for label in np.unique(labels):
        ax.plot([], [], color=_colour(label), lw=3, label=f"cluster {label + 1} ({int((labels == label).sum())})")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=8)


def parallel_coordinates_figure(objectives: np.ndarray, labels: np.ndarray, title: str) -> Figure:
    """Parallel coordinates of plans (N, 7) on z-scores, one line per plan coloured by cluster."""
    z = zscores(objectives)
    figure, ax = plt.subplots(figsize=(9, 4.5))
    x = np.arange(z.shape[1])
    alpha = float(np.clip(15.0 / np.sqrt(max(len(z), 1)), 0.15, 0.8))
    for row, label in zip(z, labels):
        ax.plot(x, row, color=_colour(label), alpha=alpha, lw=1.0)
    for xi in x:
        ax.axvline(float(xi), color="0.75", lw=0.8, zorder=0)
    ax.set_xticks(x, OBJECTIVE_LABELS)
    ax.set_ylabel("z-score (lower is better)")
    ax.set_xlim(-0.2, z.shape[1] - 0.8)
    ax.set_title(title)
    ax.grid(axis="y", color="0.9")
    _cluster_legend(ax, labels)
    return figure


def radviz_positions(objectives: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """RadViz (Hoffman et al.; the paper's Figure 9): objectives min-max scaled to [0, 1] pull
    each plan toward their anchors on the unit circle; returns positions (N, 2), anchors (M, 2)."""
    points = np.asarray(objectives, dtype=np.float64)
    low, high = points.min(axis=0), points.max(axis=0)
    scaled = np.where(high > low, (points - low) / np.where(high > low, high - low, 1.0), 0.0)
    angles = 2 * np.pi * np.arange(points.shape[1]) / points.shape[1] + np.pi / 2
    anchors = np.column_stack([np.cos(angles), np.sin(angles)])
    weight = scaled.sum(axis=1, keepdims=True)
    positions = np.where(weight > 0, scaled @ anchors / np.where(weight > 0, weight, 1.0), 0.0)
    return positions, anchors


def radviz_figure(objectives: np.ndarray, labels: np.ndarray, title: str) -> Figure:
    """RadViz of plans (N, 7) with the parallel-coordinates colours."""
    positions, anchors = radviz_positions(objectives)
    figure, ax = plt.subplots(figsize=(6.5, 6))
    ax.add_patch(Circle((0, 0), 1.0, fill=False, color="0.6"))
    for (ax_x, ax_y), name in zip(anchors, OBJECTIVE_LABELS):
        ax.plot(ax_x, ax_y, "s", color="0.3")
        ax.annotate(name, (ax_x * 1.08, ax_y * 1.08), ha="center", va="center", fontsize=9)
    size = float(np.clip(3000.0 / max(len(positions), 1), 20.0, 90.0))
    ax.scatter(positions[:, 0], positions[:, 1], c=[_colour(label) for label in labels], s=size,
               edgecolors="0.2", linewidths=0.4, zorder=3)
    ax.set_xlim(-1.25, 1.25)
    ax.set_ylim(-1.25, 1.25)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title)
    _cluster_legend(ax, labels)
    return figure


def map_figure(fitness: Fitness, flights: Sequence[UavTrajectory], title: str) -> Figure:
    """The mission in its local plane (NM east/north of the centre): terrain shading, no-fly
    zones (and their grown margin), GCS ranges, bases, tasks and the plan's routes per UAV."""
    layers = mission_layers(fitness)
    figure, ax = plt.subplots(figsize=(8, 7))
    if layers.terrain_ft is not None:
        shade = ax.imshow(layers.terrain_ft, origin="lower", extent=layers.terrain_extent_nm, cmap="terrain",
                          alpha=0.55, zorder=0)
        figure.colorbar(shade, ax=ax, shrink=0.6, label="terrain (ft)")
    for ring, grown in zip(layers.nfz_rings, layers.grown_nfz_rings):
        ax.add_patch(PolygonPatch(grown, closed=True, fc="none", ec="red", ls="--", lw=0.8))
        ax.add_patch(PolygonPatch(ring, closed=True, fc=(1, 0, 0, 0.3), ec="red", lw=1.2))
    for station_id, xy, range_nm in layers.stations:
        ax.add_patch(Circle((float(xy[0]), float(xy[1])), range_nm, fill=False, ec="purple", ls=":", lw=1))
        ax.plot(*xy, "^", color="purple", ms=9)
        ax.annotate(station_id, tuple(xy), xytext=(4, 4), textcoords="offset points", color="purple", fontsize=8)
    for task in layers.tasks:
        if task.ring is not None:
            ax.add_patch(PolygonPatch(task.ring, closed=True, fc=(0, 0.6, 0, 0.25), ec="green"))
        elif len(task.path) > 1:
            ax.plot(task.path[:, 0], task.path[:, 1], color="green", lw=3, alpha=0.6)
        ax.plot(*task.entry, "s", color="green", ms=7)
        ax.annotate(task.id, tuple(task.entry), xytext=(4, -10), textcoords="offset points", color="darkgreen", fontsize=8)
    for uav_id, xy in layers.bases:
        ax.plot(*xy, "o", color="black", ms=7)
        ax.annotate(uav_id, tuple(xy), xytext=(-12, 6), textcoords="offset points", fontsize=8)
    for k, flight in enumerate(flights):
        points = flight.points
        ax.plot(points[:, 1], points[:, 2], color=_colour(k), lw=1.8, label=f"{flight.uav} (GCS {flight.gcs})")
    x_min, x_max, y_min, y_max = map_extent(layers, flights)
    ax.set_xlim(x_min, x_max)
    ax.set_ylim(y_min, y_max)
    ax.set_aspect("equal")
    ax.set_xlabel("east (NM)")
    ax.set_ylabel("north (NM)")
    ax.set_title(title)
    if flights:
        ax.legend(loc="upper left", bbox_to_anchor=(1.18, 1.0), frameon=False, fontsize=8)
    return figure


def gantt_figure(flights: Sequence[UavTrajectory], title: str) -> Figure:
    """A plan's timeline: one row per UAV; legs (light: min-consumption profile, dark: max
    speed), tasks (green, labelled) and airborne waits (hatched), in minutes."""
    figure, ax = plt.subplots(figsize=(9, 0.7 * max(len(flights), 1) + 1.5))
    styles = {"min": ("#9ecae1", None), "max": ("#3182bd", None)}
    for bar in gantt_bars(flights):
        start, width = bar.start_min, bar.end_min - bar.start_min
        if bar.kind == "leg":
            colour, hatch = styles.get(bar.profile or "min", styles["min"])
            ax.barh(bar.row, width, left=start, height=0.5, color=colour, hatch=hatch, ec="white")
        elif bar.kind == "task":
            ax.barh(bar.row, width, left=start, height=0.7, color="#31a354", ec="black", lw=0.5)
            ax.text(start + width / 2, bar.row, bar.task or "", ha="center", va="center", fontsize=7, color="white")
        else:
            ax.barh(bar.row, width, left=start, height=0.5, color="white", hatch="///", ec="0.5")
    ax.set_yticks(range(len(flights)), [f.uav for f in flights])
    ax.invert_yaxis()
    ax.set_xlabel("minutes since mission start")
    handles = [
        Patch(color=styles["min"][0], label="leg, min consumption"),
        Patch(color=styles["max"][0], label="leg, max speed"),
        Patch(color="#31a354", label="task"),
        Patch(fc="white", hatch="///", ec="0.5", label="waiting"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=8)
    ax.set_axisbelow(True)
    ax.grid(axis="x", color="0.9")
    ax.set_title(title)
    return figure


def time_to_target_figure(curve: TimeToTarget, title: str) -> Figure:
    """The archive's hypervolume over generations (or rounds) with the 90, 95 and 99 % targets
    of its final value and where the run first reached each."""
    figure, ax = plt.subplots(figsize=(7, 4))
    ax.step(curve.steps, curve.hypervolumes, where="post", color=_colour(0), label="archive")
    final = float(curve.hypervolumes[-1])
    for k, (target, step) in enumerate(curve.reached.items()):
        colour = _colour(k + 1)
        ax.axhline(target * final, color=colour, linestyle=":", linewidth=1)
        if step is not None:
            ax.axvline(step, color=colour, linestyle="--", linewidth=1,
                       label=f"{target:.0%} of final at {curve.unit.split()[0].rstrip('s')} {step}")
    ax.set_xlabel(curve.unit.split(" (")[0])
    ax.set_ylabel("hypervolume (approx., final archive's bounds, ref. 1.1)")
    ax.legend(frameon=False, fontsize=8, loc="lower right")
    ax.set_title(title)
    return figure


def convergence_figure(history: Sequence[Mapping[str, object]], title: str) -> Figure:
    """Front size (and hypervolume, when recorded) over generations, one line per island
    (`island` key; absent: one global line)."""
    series = convergence_series(history)
    has_hv = any(s.hypervolumes for s in series)
    figure, axes = plt.subplots(1, 2 if has_hv else 1, figsize=(10 if has_hv else 6, 4), squeeze=False)
    for k, island in enumerate(series):
        axes[0, 0].plot(island.generations, island.front_sizes, color=_colour(k), label=island.island)
        if has_hv and island.hypervolumes:
            axes[0, 1].plot(island.hypervolume_generations, island.hypervolumes, color=_colour(k),
                            marker="." if len(island.hypervolumes) < 30 else None, label=island.island)
    axes[0, 0].set_xlabel("generation")
    axes[0, 0].set_ylabel("non-dominated valid plans")
    if has_hv:
        axes[0, 1].set_xlabel("generation")
        axes[0, 1].set_ylabel("hypervolume (approx., own bounds)")
    axes[0, 0].legend(frameon=False, fontsize=8)
    figure.suptitle(title)
    return figure


def mix_history_figure(histories: Sequence[MixHistory], title: str) -> Figure:
    """An adaptive run's strategy mixes over generations: one row per island, a coloured band
    per mix it ran (one colour per mix across islands, labelled nus,dus,dgs in the legend)."""
    mixes = sorted({mix for h in histories for _, mix in h.steps})
    # tab20, tab20b and tab20c: 60 distinct colours (the 10-colour palette would repeat after 10
    # mixes, and an adaptive run easily tries 40); only a run that tried over 60 mixes repeats one.
    colours = [plt.get_cmap(name)(k) for name in ("tab20", "tab20b", "tab20c") for k in range(20)]
    colour = {mix: colours[k % len(colours)] for k, mix in enumerate(mixes)}
    figure, ax = plt.subplots(figsize=(10, 0.5 * len(histories) + 1.5 + 0.1 * len(mixes)))
    for row, history in enumerate(histories):
        ends = [g for g, _ in history.steps[1:]] + [history.generations]
        for (start, mix), end in zip(history.steps, ends):
            ax.broken_barh([(start, max(end - start, 0.5))], (row - 0.35, 0.7), facecolors=colour[mix],
                           edgecolors="white", linewidth=0.5)
    ax.set_yticks(range(len(histories)), [f"{h.island} (slot {h.slot})" for h in histories])
    ax.invert_yaxis()
    ax.set_xlabel("generation")
    ax.set_xlim(0, max(h.generations for h in histories))
    handles = [Patch(color=colour[mix], label=mix) for mix in mixes]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=3, frameon=False, fontsize=7,
              title="mix (nus,dus,dgs)", title_fontsize=8)
    ax.set_title(title)
    return figure
