"""Tests of `wrnsga experiment` on the tiny mission: files written, runs resumed, tables laid out."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from wrnsga.cli import app
from wrnsga.study import study_configurations, unique_mixes

from images import assert_not_blank

DATA = Path(__file__).resolve().parents[1] / "data"


def test_study_has_the_papers_configurations() -> None:
    """Tables 2-4: four strategies for one function, the others constant; Table 5: the best
    combination and constant; 11 distinct mixes in all."""
    configurations = study_configurations()
    assert len(configurations) == 14
    nus = [str(c.mix) for c in configurations if c.study == "NUS"]
    assert nus == ["constant,constant,constant", "arithmetic,constant,constant",
                   "harmonic,constant,constant", "geometric,constant,constant"]
    assert [str(c.mix) for c in configurations if c.study == "combination"] == [
        "constant,constant,constant", "geometric,harmonic,harmonic"]
    assert len(unique_mixes()) == 11


def test_tiny_experiment_writes_files_and_resumes(tmp_path: Path) -> None:
    """2 runs x 11 mixes on tiny.json write tables.md, runs.csv (22 rows) and runs.json; a
    second invocation keeps every finished run, also in a directory made before an engine
    setting existed; a different engine setting is refused."""
    out = tmp_path / "study"
    args = ["experiment", "--datasets", str(DATA / "tiny.json"), "--runs", "2", "--max-generations", "4",
            "--out", str(out), "--workers", "2"]
    first = CliRunner().invoke(app, args, catch_exceptions=False)
    assert first.exit_code == 0, first.output
    assert "(0 kept from earlier)" in first.output
    rows = list(csv.DictReader((out / "runs.csv").open()))
    assert len(rows) == 22
    assert all(0.0 <= float(r["hypervolume"]) <= 1.0 and int(r["generations"]) <= 4 for r in rows)
    data = json.loads((out / "runs.json").read_text())
    assert data["bounds"]["tiny"] is not None and len(data["runs"]) == 22
    tables = (out / "tables.md").read_text()
    for heading in ("Table 2 (NUS)", "Table 3 (DUS)", "Table 4 (DGS)", "Table 5"):
        assert heading in tables
    assert "| tiny |" in tables
    assert "Next to the paper" not in tables  # the paper has no such dataset
    # The reachable reference is the median run's: at least half the runs reach 99 % of it.
    median = data["time_to_target"]["median_run_hypervolume"]["tiny"]
    assert 0.0 < median <= data["time_to_target"]["reference_hypervolume"]["tiny"] + 1e-9
    assert sum(r["ttt_median_99_generation"] != "" for r in rows) >= len(rows) / 2
    assert "## Time to a reachable target" in tables
    assert (out / "study.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "study.svg").read_text().lstrip().startswith("<?xml")
    stamps = {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("run-*.json.gz")}
    assert len(stamps) == 22
    second = CliRunner().invoke(app, args, catch_exceptions=False)
    assert second.exit_code == 0, second.output
    assert "(22 kept from earlier)" in second.output
    assert {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("run-*.json.gz")} == stamps
    # A directory made before an engine setting existed (so at its default) still resumes.
    marker = out / "experiment.json"
    recorded = json.loads(marker.read_text())
    current = json.loads(json.dumps(recorded))
    del recorded["signature"]["engine"]["tournament_size"]
    marker.write_text(json.dumps(recorded))
    older = CliRunner().invoke(app, args, catch_exceptions=False)
    assert older.exit_code == 0 and "(22 kept from earlier)" in older.output, older.output
    other = CliRunner().invoke(app, [*args[:-4], "--max-generations", "5", "--out", str(out)])
    assert other.exit_code == 2 and "other" in other.output
    # One made before the epsilon archive ran the paper's full archive: not the same runs.
    del current["signature"]["engine"]["archive"], current["signature"]["engine"]["epsilon"]
    current["signature"]["engine"]["stall_tolerance"] = 0.0
    marker.write_text(json.dumps(current))
    full = CliRunner().invoke(app, args)
    assert full.exit_code == 2 and "'archive': 'full'" in full.output, full.output
    assert CliRunner().invoke(app, [*args, "--archive", "full"]).exit_code == 0


def test_dataset_ranges_expand() -> None:
    """`--datasets 1-3,7,file.json` names datasets 1, 2, 3, 7 and a mission file."""
    from wrnsga.experiment import expand_dataset_specs

    assert expand_dataset_specs("1-3, 7,tests/data/tiny.json") == ("1", "2", "3", "7", "tests/data/tiny.json")


def test_mission_files_are_kept_relative_to_the_repository(tmp_path: Path) -> None:
    """runs.json names a bundled mission relative to the repository whatever the working
    directory, a mission inside the study directory relative to it, any other as given."""
    from wrnsga.experiment import REPO, portable_mission_file

    assert portable_mission_file(str(REPO / "missions" / "dataset-04.json"), tmp_path) == "missions/dataset-04.json"
    assert portable_mission_file(str(tmp_path / "mine.json"), tmp_path) == "mine.json"
    outside = tmp_path.parent / "elsewhere" / "m.json"
    assert portable_mission_file(str(outside), tmp_path / "study") == str(outside)


def test_tables_bold_only_a_unique_best() -> None:
    """Identical columns (a function with nothing to choose) have no bold cell; a single best
    mean is bold, in hypervolume (largest) and generations (fewest)."""
    from wrnsga.study_tables import tables_markdown

    rows = []
    for mix in unique_mixes():
        for run in range(3):
            rows.append({"dataset": "flat", "mix": str(mix), "run": run, "hypervolume": 0.5, "generations": 1000,
                         "first_valid_generation": 0, "valid": True, "front_size": 10, "wall_time_s": 1.0})
            best = str(mix) == "geometric,constant,constant"
            rows.append({"dataset": "peak", "mix": str(mix), "run": run, "hypervolume": 0.7 if best else 0.6 - 0.01 * run,
                         "generations": 500 if best else 900, "first_valid_generation": 0, "valid": True,
                         "front_size": 10, "wall_time_s": 1.0})
    result = {"runs": rows, "settings": {"runs": 3, "engine": {}, "hypervolume": {
        "reference_point": 1.0, "exact_up_to_points": 150, "approximation": "x"}}}
    tables = tables_markdown(result)
    nus = tables.split("## Table 2 (NUS)")[1].split("Kruskal-Wallis")[0]
    flat = next(line for line in nus.splitlines() if line.startswith("| flat |"))
    peak = next(line for line in nus.splitlines() if line.startswith("| peak |"))
    assert "**" not in flat
    cells = [c.strip() for c in peak.strip("|").split("|")]
    assert cells[7:9] == ["**0.70 ± 0**", "**500 ± 0**"]  # geometric HV and generations
    assert "**" not in "".join(cells[1:7])


def test_runs_that_never_reach_a_target_count_as_the_latest() -> None:
    """A mix whose runs never reach 95 % of the reference is significantly slower than
    constant, whose runs all do; the table counts the runs that reached each target."""
    from wrnsga.study_tables import tables_markdown

    rows = []
    for mix in unique_mixes():
        never = str(mix) == "geometric,constant,constant"
        for run in range(10):
            reached = {} if never else {"ttt_median_90_generation": 10 + run, "ttt_median_95_generation": 20 + run,
                                        "ttt_median_99_generation": 30 + run, "ttt_median_95_evaluations": 2000}
            rows.append({"dataset": "d", "mix": str(mix), "run": run, "hypervolume": 0.5, "generations": 100,
                         "first_valid_generation": 0, "valid": True, "front_size": 10, "wall_time_s": 1.0, **reached})
    result = {"runs": rows, "settings": {"runs": 10, "engine": {}, "hypervolume": {
        "reference_point": 1.1, "exact_up_to_points": 150, "approximation": "x"}},
        "time_to_target": {"median_run_hypervolume": {"d": 0.5}, "method": "m"}}
    tables = tables_markdown(result)
    assert "## Time to target" not in tables  # no run has figures against the union
    reachable = tables.split("## Time to a reachable target")[1]
    never = next(line for line in reachable.splitlines() if line.startswith("| d | geometric,constant,constant |"))
    cells = [c.strip() for c in never.strip("|").split("|")]
    assert cells[2:5] == ["– (0/10)"] * 3
    assert cells[6].startswith("**") and float(cells[6].strip("*")) < 0.001
    same = next(line for line in reachable.splitlines() if line.startswith("| d | harmonic,constant,constant |"))
    assert same.rstrip(" |").endswith("1.00")


def test_the_claim_table_counts_where_the_combination_is_sooner() -> None:
    """The combination stops sooner on dataset "fast" and later on "slow" (both significantly);
    on "fast" constant's runs never reach the target, which the table says."""
    from wrnsga.study_tables import tables_markdown

    rows = []
    for dataset in ("fast", "slow"):
        for mix in unique_mixes():
            best = str(mix) == "geometric,harmonic,harmonic"
            for run in range(10):
                generations = (300 if best else 500) + run if dataset == "fast" else 400 + run + (5 if best else 0)
                reached = best or dataset == "slow"
                rows.append({"dataset": dataset, "mix": str(mix), "run": run, "hypervolume": 0.5, "generations": generations,
                             "first_valid_generation": 0, "valid": True, "front_size": 10, "wall_time_s": 1.0,
                             "ttt_median_95_generation": 50 + run if reached else None})
    result = {"runs": rows, "settings": {"runs": 10, "engine": {}, "hypervolume": {
        "reference_point": 1.1, "exact_up_to_points": 150, "approximation": "x"}}}
    claim = tables_markdown(result).split("## The paper's claim")[1].split("## Table 2")[0]
    fast = next(line for line in claim.splitlines() if line.startswith("| fast |"))
    assert [c.strip() for c in fast.strip("|").split("|")][1:7] == ["504", "304", "**2e-4**", "never", "54", "**5e-5**"]
    assert "Stops sooner on 1 of 2 datasets (later on 1; sign test p = 1.00); significantly sooner on dataset fast, " \
           "significantly later on dataset slow." in claim
    assert "Reaches 95 % of the reachable target sooner (median) on 1 of 2 (later on 0; sign test p = 1.00); " \
           "significantly sooner on dataset fast" in claim
    assert "generations to stop: significantly sooner on fast: geometric,harmonic,harmonic (2e-4); significantly " \
           "later on slow: geometric,harmonic,harmonic (5e-3) (20 tests, uncorrected: about 1 would fall below" in claim


def test_bundled_datasets_are_tabled_next_to_the_papers_figures() -> None:
    """A bundled dataset (missions/dataset-04.json) gets the paper's Table 2 and 5 figures for
    its id beside ours; a mission file of another name does not, even under a number."""
    from wrnsga.paper import paper_dataset
    from wrnsga.study_tables import tables_markdown

    assert paper_dataset("4", "/any/where/missions/dataset-04.json") == 4
    assert paper_dataset("4", "mine.json") is None and paper_dataset("dataset-04", "dataset-04.json") is None
    assert paper_dataset("17", "missions/dataset-17.json") is None
    rows = []
    for dataset, mission_file in (("4", "missions/dataset-04.json"), ("tiny", "tests/data/tiny.json")):
        for mix in unique_mixes():
            for run in range(3):
                best = str(mix) == "geometric,harmonic,harmonic"
                rows.append({"dataset": dataset, "mission_file": mission_file, "mix": str(mix), "run": run,
                             "hypervolume": (0.9 if best else 0.5) + 0.01 * run, "generations": 1000,
                             "first_valid_generation": 2 if best else 6, "valid": True, "converged": best,
                             "front_size": 10, "wall_time_s": 1.0})
    result = {"runs": rows, "settings": {"runs": 3, "engine": {}, "hypervolume": {
        "reference_point": 1.0, "exact_up_to_points": 150, "approximation": "x"}}}
    tables = tables_markdown(result)
    section = tables.split("## Next to the paper")[1].split("## Other figures")[0]
    lines = [line for line in section.splitlines() if line.startswith("| ") and not line.startswith("| Id.")]
    assert len(lines) == 1
    cells = [c.strip() for c in lines[0].strip("|").split("|")]
    assert cells[:5] == ["4", "0.74 ± 0.02", "0.51 ± 0.01", "0.74 ± 0.02", "0.91 ± 0.01"]
    assert cells[6:10] == ["593 ± 46", "1000 ± 0", "486 ± 24", "1000 ± 0"]
    assert cells[11] == "6 ± 0 / 2 ± 0"
    others = tables.split("## Other figures")[1]
    assert "| 4 | geometric,harmonic,harmonic | 2 ± 0 | 3/3 | 3/3 | 10 ± 0 |" in others
    assert "| 4 | constant,constant,constant | 6 ± 0 | 3/3 | 0/3 | 10 ± 0 |" in others


def test_the_study_figure_draws_every_dataset(tmp_path: Path) -> None:
    """Runs with spread give a figure with content (boxes and dots of both mixes), and a
    dataset where some runs found no valid plan is drawn too, with their count noted."""
    import numpy as np

    from wrnsga.study_plots import study_figure, write_study_figure

    rng = np.random.default_rng(3)
    rows = []
    for dataset in ("1", "2", "3"):
        for mix in unique_mixes():
            for run in range(10):
                found = not (dataset == "3" and run < 4)
                reached = found and run % 2 == 0
                rows.append({"dataset": dataset, "mix": str(mix), "run": run, "hypervolume": float(rng.uniform(0.2, 0.8)),
                             "first_valid_generation": int(rng.integers(0, 300)) if found else None, "valid": found,
                             "generations": int(rng.integers(100, 1000)),
                             "ttt_median_95_generation": int(rng.integers(10, 500)) if reached else None})
    paths = write_study_figure({"runs": rows}, tmp_path)
    assert [p.name for p in paths] == ["study.png", "study.svg"]
    assert_not_blank(tmp_path / "study.png")
    figure = study_figure(rows, ["1", "2", "3"])
    assert [ax.get_ylabel().split("\n")[0] for ax in figure.axes] == [
        "hypervolume", "generation of the", "generations", "generation reaching 95 %"]
    notes = [t.get_text() for t in figure.axes[1].texts]
    assert notes == ["4", "4"]  # dataset 3, both mixes
    assert [t.get_text() for t in figure.axes[3].texts] == ["5", "5", "7"] * 2  # per mix
    assert [t.get_text() for t in figure.axes[-1].get_xticklabels()] == ["1", "2", "3"]
    # A study without time to target (the full archive keeps no log) has no such panel.
    untimed = study_figure([{k: v for k, v in r.items() if not k.startswith("ttt")} for r in rows], ["1", "2", "3"])
    assert len(untimed.axes) == 3


@pytest.mark.slow
def test_quick_experiment_runs_the_bundled_datasets(tmp_path: Path) -> None:
    """`wrnsga experiment --quick --out DIR`, as README gives it: datasets 1 and 2, 2 runs of
    each of the 11 mixes, 30 generations at most; every file written, the bundled datasets
    tabled next to the paper's figures, common seeds across mixes (1000 d + r)."""
    out = tmp_path / "quick"
    result = CliRunner().invoke(app, ["experiment", "--quick", "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader((out / "runs.csv").open()))
    assert len(rows) == 2 * 11 * 2
    assert {r["dataset"] for r in rows} == {"1", "2"}
    assert all(int(r["generations"]) <= 30 and r["valid"] == "True" for r in rows)
    assert {(r["dataset"], r["run"], r["seed"]) for r in rows} == {
        (d, str(run), str(1000 * int(d) + run)) for d in ("1", "2") for run in range(2)}
    data = json.loads((out / "runs.json").read_text())
    assert data["settings"]["engine"]["max_generations"] == 30 and len(data["runs"]) == 44
    tables = (out / "tables.md").read_text()
    paper = tables.split("## Next to the paper")[1].split("## Other figures")[0]
    assert "| 1 | 0.80 ± 1e-6 |" in paper and "| 2 | 0.72 ± 1e-3 |" in paper
    assert (out / "study.png").stat().st_size > 10_000 and (out / "study.svg").exists()
