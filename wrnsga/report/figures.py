"""The report's interactive figures, built with plotly from `wrnsga.run_data`'s data (the same
numbers `wrnsga plot` draws with matplotlib): parallel coordinates of the front (the paper's
Figure 7, with a brush on every axis), the mission map with a plan's routes, the plan's Gantt
chart and the convergence curves.

Figures carry no plotly template (`template=None`): the default one adds ~6 KB of styling to
every figure, and the page holds two figures per embedded plan. Numbers are rounded to what a
figure can show (0.001 NM, 0.1 min, 1 ft) for the same reason; the objective table is not.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from common.fitness.evaluator import OBJECTIVES
from common.fitness.trajectory import UavTrajectory
from wrnsga.run_data import (
    CATEGORY_COLOURS,
    OBJECTIVE_AXIS_LABELS,
    GanttBar,
    MissionLayers,
    convergence_series,
    gantt_bars,
)

__all__ = [
    "TERRAIN_MAX_CELLS",
    "parallel_coordinates_figure",
    "map_figure",
    "route_traces",
    "gantt_figure",
    "convergence_figure",
]

TERRAIN_MAX_CELLS = 120  # terrain shading at most this many cells a side: a backdrop, not data
FONT = dict(family="sans-serif", size=12)  # the system's font: nothing is fetched
LEG_COLOURS = {"min": "#9ecae1", "max": "#3182bd"}  # as `wrnsga plot`'s Gantt chart
TASK_COLOUR = "#31a354"
# light, low to high: a backdrop under the routes (plotly's "earth" draws high ground blue)
TERRAIN_COLOURS = [[0.0, "#f4f6ec"], [0.5, "#dccfa8"], [1.0, "#a88a62"]]


def _layout(title: str, **extra: object) -> dict[str, object]:
    """The layout every figure shares, updated by `extra`."""
    layout: dict[str, object] = dict(title=dict(text=title, x=0.01), template=None, font=FONT,
                                     paper_bgcolor="white", plot_bgcolor="white", margin=dict(l=60, r=20, t=50, b=50))
    layout.update(extra)
    return layout


def _colour(k: int) -> str:
    return CATEGORY_COLOURS[int(k) % len(CATEGORY_COLOURS)]


def _discrete_colourscale(n: int) -> list[list[object]]:
    """A step colourscale giving integer k in [0, n) colour k (for cmin -0.5, cmax n - 0.5)."""
    steps: list[list[object]] = []
    for k in range(max(n, 1)):
        steps += [[k / max(n, 1), _colour(k)], [(k + 1) / max(n, 1), _colour(k)]]
    return steps


def parallel_coordinates_figure(objectives: np.ndarray, clusters: np.ndarray, title: str) -> go.Figure:
    """One line per plan (objectives (N, 7) in `OBJECTIVES` order) on seven axes in the files'
    units, coloured by cluster (N,); every axis can be brushed (plotly's `constraintrange`)."""
    points = np.asarray(objectives, dtype=np.float64).reshape(-1, len(OBJECTIVES))
    dimensions = []
    for m, name in enumerate(OBJECTIVES):
        dimension: dict[str, object] = dict(label=OBJECTIVE_AXIS_LABELS[name], values=points[:, m].tolist())
        if name == "uavs":  # a count: integer ticks only
            dimension["tickvals"] = sorted({int(round(v)) for v in points[:, m]})
        dimensions.append(dimension)
    n_clusters = int(clusters.max()) + 1 if len(clusters) else 1
    line = dict(color=np.asarray(clusters).astype(int).tolist(), colorscale=_discrete_colourscale(n_clusters),
                cmin=-0.5, cmax=n_clusters - 0.5, showscale=False)
    figure = go.Figure(go.Parcoords(dimensions=dimensions, line=line, labelangle=0, labelside="top"))
    figure.update_layout(**_layout(title, margin=dict(l=70, r=70, t=90, b=30), height=480))
    return figure


def _ring_trace(ring: np.ndarray, name: str, legendgroup: str, first: bool, **style: object) -> go.Scatter:
    xy = np.round(np.asarray(ring, dtype=np.float64), 3)
    return go.Scatter(x=xy[:, 0].tolist(), y=xy[:, 1].tolist(), mode="lines", name=name, legendgroup=legendgroup,
                      showlegend=first, hoverinfo="skip", **style)


def _terrain_trace(layers: MissionLayers) -> go.Heatmap | None:
    if layers.terrain_ft is None or layers.terrain_extent_nm is None:
        return None
    grid = np.asarray(layers.terrain_ft)
    step = max(1, int(np.ceil(max(grid.shape) / TERRAIN_MAX_CELLS)))
    west, east, south, north = layers.terrain_extent_nm
    ny, nx = grid.shape
    xs = np.linspace(west, east, nx)[::step]
    ys = np.linspace(south, north, ny)[::step]
    return go.Heatmap(z=np.round(grid[::step, ::step]).astype(int).tolist(), x=np.round(xs, 3).tolist(),
                      y=np.round(ys, 3).tolist(), colorscale=TERRAIN_COLOURS, opacity=0.6, name="terrain",
                      colorbar=dict(title=dict(text="terrain (ft)"), len=0.6, x=1.02),
                      hovertemplate="terrain %{z} ft<extra></extra>")


def map_figure(layers: MissionLayers, extent: tuple[float, float, float, float], title: str) -> go.Figure:
    """The mission's map without routes, in its local plane (NM east and north of the centre):
    terrain shading, no-fly zones (filled) and their grown margin (dashed), GCSs and their range
    (dotted circles), tasks (zones, entry squares), UAV bases. `extent` (x_min, x_max, y_min,
    y_max) frames it; add `route_traces` for a plan."""
    traces: list[go.BaseTraceType] = []
    terrain = _terrain_trace(layers)
    if terrain is not None:
        traces.append(terrain)
    for k, (ring, grown) in enumerate(zip(layers.nfz_rings, layers.grown_nfz_rings)):
        traces.append(_ring_trace(grown, "NFZ margin", "nfz-margin", k == 0, line=dict(color="red", dash="dash", width=1)))
        traces.append(_ring_trace(ring, "no-fly zone", "nfz", k == 0, fill="toself", fillcolor="rgba(255,0,0,0.3)",
                                  line=dict(color="red", width=1.5)))
    polygons = [t for t in layers.tasks if t.ring is not None]
    for k, task in enumerate(polygons):
        assert task.ring is not None
        traces.append(_ring_trace(task.ring, "task zone", "task-zone", k == 0, fill="toself",
                                  fillcolor="rgba(0,153,0,0.25)", line=dict(color="green", width=1)))
    lines = [t for t in layers.tasks if t.ring is None and len(t.path) > 1]
    for k, task in enumerate(lines):
        traces.append(_ring_trace(task.path, "task line", "task-line", k == 0,
                                  line=dict(color="rgba(0,153,0,0.6)", width=4)))
    entries = np.round(np.array([t.entry for t in layers.tasks]).reshape(-1, 2), 3)
    traces.append(go.Scatter(
        x=entries[:, 0].tolist(), y=entries[:, 1].tolist(), mode="markers+text", name="task",
        marker=dict(symbol="square", color="green", size=9), text=[t.id for t in layers.tasks],
        textposition="bottom right", textfont=dict(color="darkgreen", size=10),
        customdata=[t.kind for t in layers.tasks], hovertemplate="%{text} (%{customdata})<extra></extra>"))
    stations = np.round(np.array([xy for _, xy, _ in layers.stations]).reshape(-1, 2), 3)
    traces.append(go.Scatter(
        x=stations[:, 0].tolist(), y=stations[:, 1].tolist(), mode="markers+text", name="GCS",
        marker=dict(symbol="triangle-up", color="purple", size=11), text=[s for s, _, _ in layers.stations],
        textposition="top right", textfont=dict(color="purple", size=10),
        customdata=[r for _, _, r in layers.stations], hovertemplate="%{text}, range %{customdata} NM<extra></extra>"))
    bases = np.round(np.array([xy for _, xy in layers.bases]).reshape(-1, 2), 3)
    traces.append(go.Scatter(
        x=bases[:, 0].tolist(), y=bases[:, 1].tolist(), mode="markers+text", name="UAV base",
        marker=dict(symbol="circle", color="black", size=8), text=[u for u, _ in layers.bases],
        textposition="top left", textfont=dict(size=10), hovertemplate="base of %{text}<extra></extra>"))
    # GCS ranges as shapes: a circle is four numbers, not a polyline
    shapes = [dict(type="circle", xref="x", yref="y", x0=round(float(xy[0] - r), 3), x1=round(float(xy[0] + r), 3),
                   y0=round(float(xy[1] - r), 3), y1=round(float(xy[1] + r), 3),
                   line=dict(color="purple", dash="dot", width=1), layer="below")
              for _, xy, r in layers.stations]
    x_min, x_max, y_min, y_max = extent
    figure = go.Figure(traces)
    figure.update_layout(**_layout(
        title, height=620, shapes=shapes, legend=dict(x=1.12, y=1, xanchor="left"),
        xaxis=dict(title=dict(text="east (NM)"), range=[x_min, x_max], showgrid=True, gridcolor="#eee", zeroline=False),
        yaxis=dict(title=dict(text="north (NM)"), range=[y_min, y_max], scaleanchor="x", scaleratio=1,
                   showgrid=True, gridcolor="#eee", zeroline=False)))
    return figure


def route_traces(flights: Sequence[UavTrajectory]) -> list[go.Scatter]:
    """One line per used UAV (colour k for the k-th flight), hover: time (min) and altitude (ft)."""
    traces = []
    for k, flight in enumerate(flights):
        points = flight.points
        traces.append(go.Scatter(
            x=np.round(points[:, 1], 3).tolist(), y=np.round(points[:, 2], 3).tolist(), mode="lines",
            name=f"{flight.uav} (GCS {flight.gcs})", line=dict(color=_colour(k), width=2.5),
            customdata=np.column_stack([np.round(points[:, 0] / 60, 1), np.round(points[:, 3])]).tolist(),
            hovertemplate=f"{flight.uav}: %{{customdata[0]}} min, %{{customdata[1]}} ft<extra></extra>"))
    return traces


def _bar_hover(bar: GanttBar) -> str:
    span = f"{bar.start_min:.1f}-{bar.end_min:.1f} min"
    if bar.kind == "leg":
        return f"{bar.uav}: leg to {bar.task or 'base'} ({bar.profile}), {span}"
    if bar.kind == "task":
        return f"{bar.uav}: task {bar.task}, {span}"
    return f"{bar.uav}: waiting after {bar.task}, {span}"


def gantt_figure(flights: Sequence[UavTrajectory], title: str) -> go.Figure:
    """A plan's timeline, one row per used UAV: legs (light: min consumption, dark: max speed),
    tasks (green, labelled) and airborne waits (hatched), minutes since mission start."""
    bars = gantt_bars(flights)
    groups: list[tuple[str, list[GanttBar], dict[str, object]]] = [
        ("leg, min consumption", [b for b in bars if b.kind == "leg" and b.profile != "max"],
         dict(marker=dict(color=LEG_COLOURS["min"]), width=0.5)),
        ("leg, max speed", [b for b in bars if b.kind == "leg" and b.profile == "max"],
         dict(marker=dict(color=LEG_COLOURS["max"]), width=0.5)),
        ("task", [b for b in bars if b.kind == "task"],
         dict(marker=dict(color=TASK_COLOUR, line=dict(color="black", width=0.5)), width=0.7,
              textposition="inside", insidetextanchor="middle", textfont=dict(color="white"))),
        ("waiting", [b for b in bars if b.kind == "wait"],
         dict(marker=dict(color="white", line=dict(color="#808080", width=1), pattern=dict(shape="/", fgcolor="#808080")),
              width=0.5)),
    ]
    traces = []
    for name, group, style in groups:
        traces.append(go.Bar(
            name=name, orientation="h", y=[b.uav for b in group], base=[round(b.start_min, 2) for b in group],
            x=[round(b.end_min - b.start_min, 2) for b in group],
            text=[b.task or "" for b in group] if name == "task" else None,
            hovertext=[_bar_hover(b) for b in group], hoverinfo="text", **style))
    uavs = [f.uav for f in flights]
    figure = go.Figure(traces)
    figure.update_layout(**_layout(
        title, barmode="overlay", height=150 + 45 * max(len(uavs), 1),
        legend=dict(orientation="h", x=1, xanchor="right", y=1.02, yanchor="bottom"),
        xaxis=dict(title=dict(text="minutes since mission start"), showgrid=True, gridcolor="#eee", zeroline=False),
        yaxis=dict(categoryorder="array", categoryarray=uavs, autorange="reversed")))
    return figure


def convergence_figure(history: Sequence[Mapping[str, object]], title: str) -> go.Figure:
    """Front size (and the approximate hypervolume where measured) over generations, one line
    per island, as `wrnsga plot`'s convergence figure."""
    series = convergence_series(history)
    has_hv = any(s.hypervolumes for s in series)
    figure = make_subplots(rows=1, cols=2 if has_hv else 1, horizontal_spacing=0.12)
    for k, island in enumerate(series):
        figure.add_trace(go.Scatter(x=list(island.generations), y=list(island.front_sizes), mode="lines",
                                    name=island.island, legendgroup=island.island, line=dict(color=_colour(k))), 1, 1)
        if has_hv and island.hypervolumes:
            figure.add_trace(go.Scatter(x=list(island.hypervolume_generations), y=list(island.hypervolumes),
                                        mode="lines+markers" if len(island.hypervolumes) < 30 else "lines",
                                        name=island.island, legendgroup=island.island, showlegend=False,
                                        line=dict(color=_colour(k))), 1, 2)
    figure.update_layout(**_layout(title, height=380))
    figure.update_xaxes(title_text="generation", showgrid=True, gridcolor="#eee")
    figure.update_yaxes(title_text="non-dominated valid plans", showgrid=True, gridcolor="#eee", row=1, col=1)
    if has_hv:
        figure.update_yaxes(title_text="hypervolume (approx., own bounds)", showgrid=True, gridcolor="#eee", row=1, col=2)
    return figure
