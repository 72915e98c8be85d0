"""Tests of `wrnsga plot` and `wrnsga.plots`: every figure is written and is not blank."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from wrnsga import plots
from wrnsga.run_data import MixHistory, read_mix_histories
from wrnsga.cli import app
import wrnsga

from images import assert_not_blank

DATA = Path(__file__).resolve().parents[1] / "data"
REPO_MISSIONS = Path(__file__).resolve().parents[2] / "missions"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run")
    # The full archive: tiny's epsilon archive holds a handful of plans, too few for RadViz to show.
    wrnsga.solve(DATA / "tiny.json", seed=1, max_generations=40, archive="full").save(out)
    return out


def test_plot_writes_every_figure(run_dir: Path, tmp_path: Path) -> None:
    """Without a history: parallel coordinates, RadViz, map and Gantt as PNG and SVG, none
    blank, and a note that convergence curves were skipped."""
    run = tmp_path / "run"
    run.mkdir()
    for name in ("front.json", "summary.json", "front.csv"):
        (run / name).write_text((run_dir / name).read_text())
    out = tmp_path / "fig"
    result = CliRunner().invoke(app, ["plot", str(run), "--out", str(out)])
    assert result.exit_code == 0, result.output
    for stem in ("front_parallel", "front_radviz", "map", "gantt"):
        assert (out / f"{stem}.svg").stat().st_size > 1000
        assert_not_blank(out / f"{stem}.png")
    assert not (out / "convergence.png").exists()
    assert "convergence curves skipped" in result.output


def test_plot_draws_convergence_when_history_exists(run_dir: Path, tmp_path: Path) -> None:
    """A history.json with two islands gives a non-blank convergence figure."""
    run = tmp_path / "run"
    run.mkdir()
    for name in ("front.json", "summary.json", "front.csv"):
        (run / name).write_text((run_dir / name).read_text())
    rows = [{"generation": g, "island": f"i{k}", "front_size": g * (k + 1), "hypervolume": 1 - 0.9 ** g}
            for g in range(30) for k in range(2)]
    (run / "history.json").write_text(json.dumps({"generations": rows}))
    out = tmp_path / "fig"
    result = CliRunner().invoke(app, ["plot", str(run), "--out", str(out), "--plan", "0"])
    assert result.exit_code == 0, result.output
    assert_not_blank(out / "convergence.png")


def test_plot_draws_convergence_of_a_solved_run(run_dir: Path, tmp_path: Path) -> None:
    """`solve` writes history.json, so `plot` on its run directory draws the convergence
    curves (front size and hypervolume) without a 'skipped' note, and the figure is not blank."""
    assert (run_dir / "history.json").exists()
    out = tmp_path / "fig"
    result = CliRunner().invoke(app, ["plot", str(run_dir), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "convergence curves skipped" not in result.output
    assert (out / "convergence.svg").stat().st_size > 1000
    assert_not_blank(out / "convergence.png")


def test_unmeasured_hypervolume_rows_are_not_drawn_as_zero() -> None:
    """Rows with a null hypervolume (not measured then) are left out of the hypervolume curve
    instead of pulling it to 0: the plotted values are exactly the measured ones."""
    rows = [{"generation": g, "island": "island-0", "front_size": g, "hypervolume": 0.5 + g / 100 if g % 10 == 0 else None}
            for g in range(31)]
    figure = plots.convergence_figure(rows, "t")
    hv_axis = figure.axes[1]
    (line,) = hv_axis.get_lines()
    assert list(line.get_xdata()) == [0, 10, 20, 30]
    assert list(line.get_ydata()) == pytest.approx([0.5, 0.6, 0.7, 0.8])
    import matplotlib.pyplot as plt

    plt.close(figure)


def test_clusters_are_deterministic_and_numbered_by_size() -> None:
    """Same z-scores, same labels; cluster 0 is the largest; z-scores have mean 0, std 1."""
    rng = np.random.default_rng(0)
    points = np.vstack([rng.normal(0, 1, (40, 7)), rng.normal(8, 1, (20, 7))])
    z = plots.zscores(points)
    assert np.allclose(z.mean(axis=0), 0) and np.allclose(z.std(axis=0), 1)
    a, b = plots.cluster_labels(z, 2), plots.cluster_labels(z, 2)
    assert (a == b).all()
    assert np.bincount(a).tolist() == [40, 20]


def test_radviz_positions_by_hand() -> None:
    """A plan worst in one objective and best in the rest sits on that objective's anchor."""
    points = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    positions, anchors = plots.radviz_positions(points)
    assert np.allclose(positions, anchors)


def test_time_to_target_is_drawn_from_the_archive_log(tmp_path: Path) -> None:
    """A solved run's history.json keeps its archive log; `plot` draws the hypervolume over
    generations with the 90/95/99 % targets, reached in that order, the last at or before the
    final generation, and the archive at the last step is the front the run wrote."""
    from wrnsga.run_data import read_archive_log, time_to_target

    run = tmp_path / "run"
    wrnsga.solve(REPO_MISSIONS / "dataset-01.json", seed=2, max_generations=40).save(run)
    log = read_archive_log(run)
    assert log is not None
    curve = time_to_target(log)
    assert curve is not None
    reached = [curve.reached[t] for t in (0.90, 0.95, 0.99)]
    assert all(r is not None for r in reached) and reached == sorted(reached) and reached[-1] <= 40
    from common.reports.time_to_target import ArchiveHistory

    history = ArchiveHistory.of(log)
    final = history.archive_at(int(history.steps[-1]))
    front = np.loadtxt(run / "front.csv", delimiter=",", skiprows=1)[:, 1:]
    np.testing.assert_allclose(np.sort(final, axis=0), np.sort(front.reshape(-1, 7), axis=0), rtol=1e-9)
    out = tmp_path / "fig"
    result = CliRunner().invoke(app, ["plot", str(run), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert_not_blank(out / "time_to_target.png")


def test_plot_draws_the_mixes_of_an_adaptive_run_and_nothing_for_a_fixed_one(run_dir: Path, tmp_path: Path) -> None:
    """summary.json with two islands' mix_history (an adaptive run) gives a non-blank mixes.png
    with one band per step; the one-island run of the fixture has none and gets no mixes.png."""
    run = tmp_path / "run"
    run.mkdir()
    for name in ("front.json", "front.csv"):
        (run / name).write_text((run_dir / name).read_text())
    summary = json.loads((run_dir / "summary.json").read_text())
    summary["islands"] = [
        {"id": "a", "slot": 0, "generations": 30, "mix_history": [
            {"generation": 0, "mix": "geometric,harmonic,harmonic"}, {"generation": 11, "mix": "constant,geometric,arithmetic"}]},
        {"id": "b", "slot": 1, "generations": 30, "mix_history": [{"generation": 0, "mix": "geometric,geometric,harmonic"}]},
    ]
    (run / "summary.json").write_text(json.dumps(summary))
    histories = plots_data_histories(run)
    assert [h.steps for h in histories] == [((0, "geometric,harmonic,harmonic"), (11, "constant,geometric,arithmetic")),
                                            ((0, "geometric,geometric,harmonic"),)]
    figure = plots.mix_history_figure(histories, "mixes")
    assert len(figure.axes[0].collections) == 3
    out = tmp_path / "fig"
    result = CliRunner().invoke(app, ["plot", str(run), "--out", str(out), "--plan", "0"])
    assert result.exit_code == 0, result.output
    assert_not_blank(out / "mixes.png")
    fixed_out = tmp_path / "fixed"
    assert CliRunner().invoke(app, ["plot", str(run_dir), "--out", str(fixed_out)]).exit_code == 0
    assert not (fixed_out / "mixes.png").exists()


def plots_data_histories(run: Path) -> "list[MixHistory]":
    histories = read_mix_histories(run)
    assert histories is not None
    return histories
