"""`wrnsga report`: one self-contained, offline HTML page of a run (issue 14, part 3): the
front's parallel coordinates with brushing, the plans `wrnsga pick` proposes per profile, and
for a chosen plan its map, Gantt chart and the run's convergence (docs/REPORT.md).

`data` collects what the page shows, `figures` builds the plotly figures, `page` writes the HTML.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from collections.abc import Sequence

from common.atomic import write_text_atomic
from wrnsga.report.data import (
    PICK_METHOD,
    PICKS_PER_PROFILE,
    NothingToReportError,
    PlanView,
    ProfilePick,
    ReportData,
    RunDirectoryError,
    collect_report,
    profile_picks,
)
from wrnsga.report.page import PAYLOAD_ELEMENT_ID, REPORT_FORMAT, page_payload, plotly_js, read_payload, render_page

__all__ = [
    "PICK_METHOD",
    "PICKS_PER_PROFILE",
    "REPORT_FORMAT",
    "PAYLOAD_ELEMENT_ID",
    "NothingToReportError",
    "RunDirectoryError",
    "ProfilePick",
    "PlanView",
    "ReportData",
    "ReportResult",
    "collect_report",
    "profile_picks",
    "page_payload",
    "render_page",
    "read_payload",
    "plotly_js",
    "write_report",
]


@dataclass(frozen=True, slots=True)
class ReportResult:
    """What `write_report` wrote: the page, its size and plotly.js's share of it (bytes), the
    valid plans on the parallel coordinates, the plans shown in full, and notes."""

    path: Path
    size_bytes: int
    plotly_js_bytes: int
    n_valid_plans: int
    n_plan_views: int
    notes: tuple[str, ...]


def write_report(run_dir: Path, out: Path, mission: Path | None = None, extra_plans: Sequence[int] = ()) -> ReportResult:
    """Write the report of `run_dir` to `out` atomically (whole or not at all). See
    `collect_report` for the errors."""
    data = collect_report(run_dir, mission, extra_plans)
    page = render_page(page_payload(data))
    write_text_atomic(out, page)
    return ReportResult(out, len(page.encode("utf-8")), len(plotly_js().encode("utf-8")), len(data.indices),
                        len(data.views), data.notes)
