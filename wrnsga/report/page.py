"""The report as one self-contained HTML file: plotly.js inline (from the plotly package, no
CDN), the page's own CSS and script inline, and everything it shows as one JSON document in a
`<script type="application/json">` element (`wrnsga-report/1`, see docs/REPORT.md).

Nothing is fetched when the page opens: no script, style sheet, font or MathJax; the figures
avoid the plotly traces that load map tiles or topojson (geo, map) for that reason.
"""
from __future__ import annotations

import html
import json
import re
from collections.abc import Mapping
from importlib import resources

import numpy as np
import plotly.graph_objects as go
import plotly.io as pio
import plotly.offline

from common.fitness.evaluator import OBJECTIVES
from wrnsga.report import figures
from wrnsga.report.data import PICK_METHOD, PICKS_PER_PROFILE, PlanView, ReportData
from wrnsga.run_data import OBJECTIVE_AXIS_LABELS, map_extent, short_name

__all__ = ["REPORT_FORMAT", "PAYLOAD_ELEMENT_ID", "page_payload", "render_page", "read_payload", "plotly_js"]

REPORT_FORMAT = "wrnsga-report/1"
PAYLOAD_ELEMENT_ID = "report-data"
_PAYLOAD_PATTERN = re.compile(
    rf'<script type="application/json" id="{PAYLOAD_ELEMENT_ID}">(?P<json>.*?)</script>', re.DOTALL)
_SUMMARY_KEYS = ("mission_file", "seed", "n_islands", "generations", "evaluations", "wall_time_s", "stopped_by",
                 "valid_plans")


def _figure_json(figure: object) -> dict[str, object]:
    """A plotly figure as plain JSON data ({"data": [...], "layout": {...}})."""
    # plotly.io's JSON is what plotly.js reads; lists (not numpy arrays) were passed in, so no
    # base64 typed arrays appear and the payload stays readable by tests and by people.
    data = json.loads(pio.to_json(figure, validate=False))
    assert isinstance(data, dict)
    return data


def _view_payload(view: PlanView, title: str) -> dict[str, object]:
    return {
        "index": view.index,
        "valid": view.valid,
        "violations": view.violations,
        "objectives": dict(view.objectives),
        "reasons": list(view.reasons),
        "plan": dict(view.plan),
        "routes": _figure_json(go.Figure(figures.route_traces(view.flights)))["data"],
        "gantt": _figure_json(figures.gantt_figure(view.flights, f"{title}: plan {view.index} timeline")),
    }


def page_payload(data: ReportData) -> dict[str, object]:
    """The JSON document the page embeds (`wrnsga-report/1`):

    * `table`: the front's valid plans, `index` (N,) and one list (N,) per objective, exactly
      front.csv's numbers; `clusters` (N,) their cluster ids;
    * `picks`: per profile and rank, what `wrnsga pick --json` lists (index, score, objectives,
      explanation) plus `profile` and `rank`;
    * `plans`: by index (as a string), the plans the page shows in full: objectives, validity,
      why they are there, the `wrnsga-plan/1` document, route traces and Gantt figure;
      `order` the order of the plan selector;
    * `figures`: the parallel coordinates (whose axis values the page takes from `table`: the
      objectives are in the page once), the map without routes and the convergence figure (or
      null);
    * `run`, `notes`: the run's summary in a few numbers, what was left out and why.
    """
    title = short_name(data.mission_name)
    parcoords = _figure_json(figures.parallel_coordinates_figure(
        data.objectives, data.clusters, f"{title}: {len(data.indices)} non-dominated valid plans"))
    for dimension in parcoords["data"][0]["dimensions"]:  # type: ignore[index]
        dimension["values"] = []  # filled from `table` by the page: the objectives go in once
    flights = [flight for view in data.views for flight in view.flights]
    extent = map_extent(data.layers, flights)
    summary = data.summary or {}
    return {
        "format": REPORT_FORMAT,
        "title": title,
        "mission": data.mission_name,
        "run": {"dir": str(data.run_dir), **{key: summary[key] for key in _SUMMARY_KEYS if key in summary}},
        "n_plans": data.n_plans,
        "objectives": list(OBJECTIVES),
        "labels": [OBJECTIVE_AXIS_LABELS[name] for name in OBJECTIVES],
        "table": {"index": data.indices.astype(int).tolist(),
                  **{name: data.objectives[:, m].tolist() for m, name in enumerate(OBJECTIVES)}},
        "clusters": np.asarray(data.clusters).astype(int).tolist(),
        "pick": {"k": PICKS_PER_PROFILE, "method": PICK_METHOD.value},
        "picks": [{"profile": p.profile.value, "rank": p.rank, **p.pick.as_dict()} for p in data.picks],
        "order": [view.index for view in data.views],
        "plans": {str(view.index): _view_payload(view, title) for view in data.views},
        "figures": {
            "parcoords": parcoords,
            "map": _figure_json(figures.map_figure(data.layers, extent, f"{title}: map")),
            "convergence": None if data.history is None else _figure_json(
                figures.convergence_figure(data.history, f"{title}: convergence")),
        },
        "notes": list(data.notes),
    }


def _script_json(payload: Mapping[str, object]) -> str:
    """JSON safe inside a <script> element: '<', '>' and '&' escaped, so that no string of the
    mission (a name with '</script>') can end the element or open a comment."""
    text = json.dumps(payload, separators=(",", ":"), allow_nan=False, ensure_ascii=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def plotly_js() -> str:
    """plotly.js as shipped inside the plotly package (minified, ~4.6 MB)."""
    return plotly.offline.get_plotlyjs()


def _asset(name: str) -> str:
    return resources.files("wrnsga.report").joinpath(name).read_text(encoding="utf-8")


def render_page(payload: Mapping[str, object]) -> str:
    """The whole HTML document for `payload` (see `page_payload`)."""
    values = {
        "TITLE": html.escape(f"wrnsga report: {payload.get('title', '')}"),
        "CSS": _asset("page.css"),
        "PLOTLY_JS": plotly_js(),
        "PAYLOAD_ID": PAYLOAD_ELEMENT_ID,
        "PAYLOAD": _script_json(payload),
        "PAGE_JS": _asset("page.js"),
    }
    # one pass over the template's markers: text put in (plotly.js, the payload) is never
    # scanned again, so a marker-like string inside it stays as it is
    return re.sub(r"@@([A-Z_]+)@@", lambda match: values[match.group(1)], _asset("page.html"))


def read_payload(page: str) -> dict[str, object]:
    """The `wrnsga-report/1` document embedded in a page written by `render_page`. Raises
    ValueError when the page holds none."""
    match = _PAYLOAD_PATTERN.search(page)
    if match is None:
        raise ValueError(f'no <script type="application/json" id="{PAYLOAD_ELEMENT_ID}"> element in the page')
    data = json.loads(match.group("json"))
    if not isinstance(data, dict) or data.get("format") != REPORT_FORMAT:
        raise ValueError(f"the embedded document is not {REPORT_FORMAT}")
    return data
