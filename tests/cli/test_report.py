"""Tests of `wrnsga report` and `wrnsga.report`: the data the page embeds (the objective table is
front.csv, the picks are what `wrnsga pick` proposes, every picked plan is shown in full), the
page is self-contained, and bad run directories give exit 2 with the file and what to do.

The page in a real browser: tests/cli/test_report_browser.py.
"""
from __future__ import annotations

import csv
import json
import re
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from common.fitness.evaluator import OBJECTIVES
from common.reports.choice import ChoiceProfile
import wrnsga
from wrnsga.cli import app
from wrnsga.report import page_payload, plotly_js, read_payload, render_page
from wrnsga.report.figures import parallel_coordinates_figure

MISSION = Path(__file__).resolve().parents[2] / "missions" / "dataset-01.json"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small real run: dataset 1, five generations (a front of ~200 valid plans)."""
    out = tmp_path_factory.mktemp("run")
    wrnsga.solve(MISSION, seed=1, max_generations=5).save(out)
    return out


@pytest.fixture(scope="module")
def page(run_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    """The report of `run_dir` written by the command, as text."""
    out = tmp_path_factory.mktemp("report") / "report.html"
    result = CliRunner().invoke(app, ["report", str(run_dir), "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return out.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def payload(page: str) -> dict[str, object]:
    return read_payload(page)


def _valid_csv_rows(run_dir: Path) -> list[dict[str, str]]:
    with (run_dir / "front.csv").open(newline="", encoding="utf-8") as stream:
        return [row for row in csv.DictReader(stream) if all(row[name] != "" for name in OBJECTIVES)]


def test_objective_table_equals_front_csv(run_dir: Path, payload: dict[str, object]) -> None:
    """The embedded table holds front.csv's valid rows, in its order, to the last bit."""
    rows = _valid_csv_rows(run_dir)
    table = payload["table"]
    assert isinstance(table, dict)
    assert len(rows) >= 10
    assert table["index"] == [int(row["plan"]) for row in rows]
    for name in OBJECTIVES:
        assert table[name] == [float(row[name]) for row in rows], name


def test_picks_are_what_pick_proposes(run_dir: Path, payload: dict[str, object]) -> None:
    """For every profile, the page's picks are `wrnsga pick --profile P --json`'s, in order:
    same indices, scores, objectives and explanations."""
    picks = payload["picks"]
    assert isinstance(picks, list)
    for profile in ChoiceProfile:
        result = CliRunner().invoke(app, ["pick", str(run_dir), "--profile", profile.value, "--json"],
                                    catch_exceptions=False)
        assert result.exit_code == 0, result.output
        expected = json.loads(result.output)["picks"]
        embedded = [p for p in picks if p["profile"] == profile.value]
        assert [p["rank"] for p in embedded] == list(range(1, len(expected) + 1))
        assert [{k: p[k] for k in ("index", "score", "objectives", "explanation")} for p in embedded] == expected


def test_every_picked_plan_is_shown_in_full(run_dir: Path, payload: dict[str, object]) -> None:
    """Each picked plan is in `plans` and the selector, once, with one route per used UAV and
    one Gantt task bar per (task, UAV) assignment of its plan document; nothing else is."""
    picks, plans, order = payload["picks"], payload["plans"], payload["order"]
    assert isinstance(picks, list) and isinstance(plans, dict) and isinstance(order, list)
    picked = list(dict.fromkeys(p["index"] for p in picks))
    assert order == picked
    assert set(plans) == {str(i) for i in picked}
    front = {entry["index"]: entry for entry in json.loads((run_dir / "front.json").read_text())["plans"]}
    for index in picked:
        view = plans[str(index)]
        document = front[index]["plan"]
        assert view["plan"] == document
        assert view["objectives"] == front[index]["objectives"]
        used = {uav for task in document["tasks"].values() for uav in task["uavs"]}
        assert len(view["routes"]) == len(used) == view["objectives"]["uavs"]
        (task_bars,) = [trace for trace in view["gantt"]["data"] if trace["name"] == "task"]
        assert len(task_bars["y"]) == sum(len(task["uavs"]) for task in document["tasks"].values())
        assert sorted(set(task_bars["y"])) == sorted(used)


def test_plan_option_adds_a_plan_to_the_selector(run_dir: Path, payload: dict[str, object], tmp_path: Path) -> None:
    """`--plan I` for a plan no profile picks puts it last in the selector, marked `--plan`."""
    picked = {p["index"] for p in payload["picks"]}  # type: ignore[union-attr]
    extra = next(i for i in payload["table"]["index"] if i not in picked)  # type: ignore[index]
    out = tmp_path / "report.html"
    result = CliRunner().invoke(app, ["report", str(run_dir), "--out", str(out), "--plan", str(extra)])
    assert result.exit_code == 0, result.output
    data = read_payload(out.read_text(encoding="utf-8"))
    assert data["order"][-1] == extra  # type: ignore[index]
    assert data["plans"][str(extra)]["reasons"] == ["--plan"]  # type: ignore[index]


def test_parallel_coordinates_take_their_values_from_the_table(payload: dict[str, object]) -> None:
    """The figure has the seven axes with units and no copy of the objectives (the page fills
    them from `table`), coloured by one cluster id per plan."""
    (trace,) = payload["figures"]["parcoords"]["data"]  # type: ignore[index]
    assert [d["label"] for d in trace["dimensions"]] == payload["labels"]
    assert payload["labels"] == ["cost (cost units)", "makespan (s)", "risk (%)", "UAVs (count)", "fuel (kg)",
                                 "flight time (s)", "distance (NM)"]
    assert all(d["values"] == [] for d in trace["dimensions"])
    assert len(trace["line"]["color"]) == len(payload["table"]["index"])  # type: ignore[index]


def test_parallel_coordinates_figure_holds_the_objectives() -> None:
    """Built on its own, the figure's axes hold the objectives column by column (hand-made
    two-plan front), and the UAVs axis ticks only integers."""
    import numpy as np

    objectives = np.array([[10.0, 60.0, 0.5, 1, 100.0, 120.0, 30.0], [20.0, 30.0, 1.5, 3, 90.0, 60.0, 40.0]])
    figure = parallel_coordinates_figure(objectives, np.array([0, 1]), "t")
    dimensions = figure.data[0].dimensions
    assert [tuple(d.values) for d in dimensions] == [tuple(column) for column in objectives.T]
    assert tuple(dimensions[3].tickvals) == (1, 3)


def test_page_is_self_contained_and_small(page: str) -> None:
    """plotly.js is inline; no element loads a script, style sheet, font or image from
    anywhere; everything besides plotly.js is under 400 KB for this front."""
    assert plotly_js() in page
    rest = page.replace(plotly_js(), "")
    assert not re.search(r"<script[^>]*\bsrc\s*=", rest, re.IGNORECASE)
    assert not re.search(r"<(link|img|iframe)\b", rest, re.IGNORECASE)
    assert not re.search(r"@import|url\(", rest, re.IGNORECASE)
    assert len(rest.encode("utf-8")) < 400_000


def test_strings_cannot_close_the_data_element(payload: dict[str, object]) -> None:
    """A mission name with `</script>` or `<!--` stays inside the JSON element and reads back
    unchanged."""
    hostile = dict(payload, mission="</script><script>alert(1)</script><!--", title="a & <b>")
    text = render_page(hostile)
    assert read_payload(text)["mission"] == hostile["mission"]
    assert "<script>alert(1)" not in text
    assert "<title>wrnsga report: a &amp; &lt;b&gt;</title>" in text


def test_no_history_leaves_convergence_out_with_a_note(run_dir: Path, tmp_path: Path) -> None:
    """Without history.json the page still comes, its convergence figure null and a note said."""
    run = tmp_path / "run"
    run.mkdir()
    for name in ("front.json", "front.csv", "summary.json"):
        shutil.copy(run_dir / name, run / name)
    out = tmp_path / "report.html"
    result = CliRunner().invoke(app, ["report", str(run), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "convergence curves left out" in result.output
    data = read_payload(out.read_text(encoding="utf-8"))
    assert data["figures"]["convergence"] is None  # type: ignore[index]
    assert data["notes"]


def _report(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["report", *args])
    return result.exit_code, result.output


def test_missing_run_directory_is_exit_2(tmp_path: Path) -> None:
    """A run directory that does not exist: exit 2, the directory named, nothing written."""
    code, output = _report(str(tmp_path / "nowhere"), "--out", str(tmp_path / "r.html"))
    assert code == 2
    assert f"{tmp_path / 'nowhere'}: no such directory" in output and "wrnsga solve" in output
    assert not (tmp_path / "r.html").exists()


def test_missing_front_is_exit_2(tmp_path: Path) -> None:
    """A directory without front.json: exit 2, front.json's path named, and how to make it."""
    code, output = _report(str(tmp_path), "--out", str(tmp_path / "r.html"))
    assert code == 2
    assert f"{tmp_path / 'front.json'}: missing" in output and "wrnsga solve --out" in output


def test_missing_summary_asks_for_the_mission(run_dir: Path, tmp_path: Path) -> None:
    """Without summary.json the mission is unknown: exit 2 asking for --mission; with it, a page."""
    shutil.copy(run_dir / "front.json", tmp_path / "front.json")
    code, output = _report(str(tmp_path), "--out", str(tmp_path / "r.html"))
    assert code == 2
    assert f"{tmp_path / 'summary.json'}: missing" in output and "--mission" in output
    code, output = _report(str(tmp_path), "--out", str(tmp_path / "r.html"), "--mission", str(MISSION))
    assert code == 0, output
    assert (tmp_path / "r.html").stat().st_size > len(plotly_js())


def test_unknown_plan_index_is_exit_2(run_dir: Path, tmp_path: Path) -> None:
    """`--plan` beyond front.json: exit 2 naming the index and the valid range, nothing written."""
    code, output = _report(str(run_dir), "--out", str(tmp_path / "r.html"), "--plan", "100000")
    assert code == 2
    assert "no plan with index 100000" in output and "indices 0.." in output
    assert not (tmp_path / "r.html").exists()


def test_front_without_valid_plan_is_exit_1(run_dir: Path, tmp_path: Path) -> None:
    """A front whose plans are all invalid: exit 1 (as `wrnsga pick`), nothing to pick from."""
    document = json.loads((run_dir / "front.json").read_text())
    for entry in document["plans"]:
        entry["valid"] = False
    (tmp_path / "front.json").write_text(json.dumps(document))
    shutil.copy(run_dir / "summary.json", tmp_path / "summary.json")
    code, output = _report(str(tmp_path), "--out", str(tmp_path / "r.html"))
    assert code == 1
    assert "no valid plan" in output


def test_page_payload_is_plain_json(run_dir: Path) -> None:
    """The payload survives a strict JSON round trip (no NaN, no numpy objects)."""
    from wrnsga.report import collect_report

    data = page_payload(collect_report(run_dir))
    assert json.loads(json.dumps(data, allow_nan=False)) == data


def test_report_runs_as_a_process(run_dir: Path, tmp_path: Path) -> None:
    """`python -m wrnsga report` in its own process writes the page and prints its size, and a
    missing run directory exits 2 with the message on stderr."""
    import subprocess
    import sys

    out = tmp_path / "r.html"
    done = subprocess.run([sys.executable, "-m", "wrnsga", "report", str(run_dir), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"{out}: ") and " MB (plotly.js " in done.stdout
    assert read_payload(out.read_text(encoding="utf-8"))["table"]["index"]  # type: ignore[index]
    missing = subprocess.run([sys.executable, "-m", "wrnsga", "report", str(tmp_path / "nowhere"), "--out", str(out)],
                             capture_output=True, text=True, timeout=120)
    assert missing.returncode == 2
    assert "no such directory" in missing.stderr


def test_the_least_violating_plan_a_report_names_follows_the_runs_rule(tmp_path: Path) -> None:
    """Of a front without a valid plan, the report names the plan of fewest violations under
    the count rule and the plan of least cv under the cv rule (summary.json's settings)."""
    import json

    from wrnsga.report.data import _least_violating

    def plan(index: int, total: int, cv: float, family: str) -> dict[str, object]:
        return {"index": index, "violations": {"total": total, "cv": cv,
                                               "instances": [{"family": family, "message": f"m{index}"}]}}

    front = tmp_path / "front.json"
    front.write_text(json.dumps({"plans": [plan(0, 1, 40.0, "temporal"), plan(1, 2, 1.5, "fuel")]}))
    assert "its plan 0 breaks" in _least_violating(front, {"settings": {"constraints": "count"}})
    assert "its plan 0 breaks" in _least_violating(front, None)
    assert "its plan 1 breaks" in _least_violating(front, {"settings": {"constraints": "cv"}})
