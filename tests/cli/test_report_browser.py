"""The report in a real browser: Debian's chromium, headless, driven by playwright, opens the
page from a file:// URL with networking off. No console error or uncaught exception, no
request besides the page itself, seven parallel-coordinates axes drawn, brushing an axis with
the mouse filters the plans, and choosing another plan redraws its map and Gantt chart.

Skipped only when /usr/bin/chromium is absent (`apt-get install chromium`; .ci/run installs it).
"""
from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import Page, sync_playwright
from typer.testing import CliRunner

from common.fitness.evaluator import OBJECTIVES
import wrnsga
from wrnsga.cli import app
from wrnsga.report import read_payload

CHROMIUM = Path("/usr/bin/chromium")
MISSION = Path(__file__).resolve().parents[2] / "missions" / "dataset-01.json"
LOAD_TIMEOUT_MS = 60_000  # parsing 5 MB of plotly.js on a busy 2-core machine

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(),
                       reason=f"needs Debian's chromium at {CHROMIUM} (apt-get install chromium; .ci/run installs it)"),
]


@dataclass
class LoadedPage:
    """The report open in chromium, with what the browser said while loading and using it."""

    page: Page
    payload: dict[str, Any]
    url: str
    console_errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)


@pytest.fixture(scope="module")
def report_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The report of a small real run (dataset 1, five generations)."""
    run = tmp_path_factory.mktemp("run")
    wrnsga.solve(MISSION, seed=1, max_generations=5).save(run)
    out = run / "report.html"
    result = CliRunner().invoke(app, ["report", str(run), "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture(scope="module")
def loaded(report_file: Path) -> Iterator[LoadedPage]:
    """The page loaded once per module, offline, until it marks itself ready."""
    with sync_playwright() as playwright:
        # no network at all: offline emulation fails every request (with a console error), and
        # no host name resolves in case anything bypassed it
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                                             args=["--host-resolver-rules=MAP * ~NOTFOUND"])
        context = browser.new_context(offline=True, viewport={"width": 1280, "height": 900})
        page = context.new_page()
        url = report_file.resolve().as_uri()
        state = LoadedPage(page, read_payload(report_file.read_text(encoding="utf-8")), url)
        page.on("console", lambda message: state.console_errors.append(message.text) if message.type == "error" else None)
        page.on("pageerror", lambda error: state.console_errors.append(f"uncaught: {error}"))
        page.on("requestfailed", lambda request: state.console_errors.append(f"request failed: {request.url}"))
        page.on("request", lambda request: state.requests.append(request.url))
        page.goto(url)
        # "true" when every figure is drawn, "failed" as soon as anything threw (page.js)
        page.wait_for_selector("body[data-ready]", state="attached", timeout=LOAD_TIMEOUT_MS)
        ready = page.get_attribute("body", "data-ready")
        assert ready == "true", f"the page failed to draw: {state.console_errors}"
        yield state
        browser.close()


def test_page_loads_offline_without_console_errors(loaded: LoadedPage) -> None:
    """Loading and drawing every figure logs no console error and throws nothing, and the page
    asks for nothing but itself."""
    assert loaded.console_errors == []
    assert loaded.requests == [loaded.url]


def test_parallel_coordinates_are_drawn_with_seven_axes(loaded: LoadedPage) -> None:
    """The SVG of the parallel coordinates has seven axis groups titled with the objectives and
    their units, and the lines' WebGL canvases are there."""
    page = loaded.page
    drawn = page.evaluate("""() => ({
        axes: document.querySelectorAll('#parcoords svg .parcoords .y-axis').length,
        titles: Array.from(document.querySelectorAll('#parcoords .axis-title')).map(e => e.textContent),
        canvases: document.querySelectorAll('#parcoords canvas').length,
        values: document.getElementById('parcoords').data[0].dimensions.map(d => d.values.length),
    })""")
    assert drawn["axes"] == 7
    assert drawn["titles"] == loaded.payload["labels"]
    assert drawn["canvases"] >= 1
    assert drawn["values"] == [len(loaded.payload["table"]["index"])] * 7


def test_brushing_an_axis_with_the_mouse_filters_the_plans(loaded: LoadedPage) -> None:
    """Dragging along the cost axis sets a range on it, and the page counts exactly the plans
    of the embedded table whose cost lies in that range; clearing brings them all back."""
    page = loaded.page
    table = loaded.payload["table"]
    n = len(table["index"])
    box = page.locator("#parcoords .axis-brush").first.bounding_box()
    x = box["x"] + box["width"] / 2
    page.mouse.move(x, box["y"] + box["height"] * 0.55)
    page.mouse.down()
    page.mouse.move(x, box["y"] + box["height"] * 0.95, steps=8)
    page.mouse.up()
    page.wait_for_function("() => document.getElementById('brush-count').dataset.selected !== undefined "
                           "&& document.getElementById('parcoords').data[0].dimensions[0].constraintrange")
    low, high = page.evaluate("() => document.getElementById('parcoords').data[0].dimensions[0].constraintrange")
    expected = sum(1 for cost in table[OBJECTIVES[0]] if low <= cost <= high)
    assert 0 < expected < n
    count = page.locator("#brush-count")
    assert int(count.get_attribute("data-selected")) == expected
    assert count.text_content().startswith(f"{expected} of {n} plans")
    # dragging the cost axis's title past the third axis reorders the axes (plotly emits a
    # restyle and the page counts again): the brush and the count must go with the axis
    title = page.locator("#parcoords .axis-title").first.bounding_box()
    third = page.locator("#parcoords .axis-brush").nth(2).bounding_box()
    y = title["y"] + title["height"] / 2
    page.mouse.move(title["x"] + title["width"] / 2, y)
    page.mouse.down()
    page.mouse.move(third["x"] + 40, y, steps=15)
    page.mouse.up()
    labels = page.evaluate("() => document.getElementById('parcoords').data[0].dimensions.map(d => d.label)")
    assert labels[2] == loaded.payload["labels"][0] and sorted(labels) == sorted(loaded.payload["labels"])
    assert int(count.get_attribute("data-selected")) == expected
    page.click("#clear-brush")
    page.wait_for_function(f"() => document.getElementById('brush-count').dataset.selected === '{n}'")
    assert loaded.console_errors == []


def test_choosing_a_plan_draws_its_map_and_gantt(loaded: LoadedPage) -> None:
    """Selecting the last plan of the selector draws one route per used UAV on the map (after
    the mission's layers) and its Gantt bars, and names the plan in the summary."""
    page = loaded.page
    order = loaded.payload["order"]
    assert len(order) >= 2
    index = order[-1]
    plan = loaded.payload["plans"][str(index)]
    page.select_option("#plan-select", str(index))
    page.wait_for_function(f"() => document.getElementById('plan-summary').textContent.startsWith('Plan {index},')")
    page.wait_for_function("n => document.getElementById('map').data.length === n",
                           arg=len(loaded.payload["figures"]["map"]["data"]) + len(plan["routes"]))
    drawn = page.evaluate("""() => ({
        routes: document.getElementById('map').data.filter(t => t.name.includes('(GCS ')).map(t => t.name),
        bars: document.querySelectorAll('#gantt .barlayer .point').length,
    })""")
    assert drawn["routes"] == [trace["name"] for trace in plan["routes"]]
    assert len(drawn["routes"]) == plan["objectives"]["uavs"]
    assert drawn["bars"] == sum(len(trace["y"]) for trace in plan["gantt"]["data"])
    assert loaded.console_errors == []


def test_a_plan_not_in_the_page_is_explained(loaded: LoadedPage) -> None:
    """Typing the index of a plan that is not embedded shows its objectives and the command
    that would add its map, and clears the map."""
    page = loaded.page
    embedded = set(loaded.payload["order"])
    index = next(i for i in loaded.payload["table"]["index"] if i not in embedded)
    page.fill("#plan-index", str(index))
    page.click("#plan-index-show")
    summary = page.locator("#plan-summary").text_content()
    assert summary.startswith(f"Plan {index}: cost ") and f"--plan {index}" in summary
    assert page.evaluate("() => document.querySelectorAll('#map .main-svg').length") == 0


def test_convergence_is_drawn(loaded: LoadedPage) -> None:
    """The run kept a history: both convergence panels have a line."""
    lines = loaded.page.evaluate("() => document.querySelectorAll('#convergence .scatterlayer .trace').length")
    assert lines == 2
