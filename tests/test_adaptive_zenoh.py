"""Adaptive mixes end to end over real Zenoh sessions on 127.0.0.1 (in-process islands, fresh run
ids): islands switch mix without restarting and summary.json records each island's mix_history;
under --sync two runs make the same switches at the same generations and write the same front."""
from __future__ import annotations

from pathlib import Path

import pytest

import wrnsga
from common.bus.keys import new_run_id

pytest.importorskip("zenoh")

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
DATASET_1 = ROOT / "missions" / "dataset-01.json"
SMALL = {"max_generations": 24, "population_size": 12, "offspring_size": 40, "migration_interval": 3, "migrants": 2}


def histories(summary: dict[str, object]) -> list[list[dict[str, object]]]:
    islands = sorted(summary["islands"], key=lambda i: i["slot"])  # type: ignore[arg-type, index]
    return [i["mix_history"] for i in islands]


def test_an_adaptive_run_switches_mixes_at_generation_boundaries_and_records_them(tmp_path: Path) -> None:
    """Two islands, a switch due every 2 rounds over 24 generations: every island's history
    starts with its slot's mix at generation 0, at least one island switched, every step is a
    change of mix at a later generation, the last step is the mix the island ended with, and
    the coordinator's switches are on the 2-round beat. No island restarted: each ran all 25
    generations."""
    result = wrnsga.solve(DATASET_1, islands=2, in_process=True, seed=3, mixes="adaptive", adapt_every=2,
                          run_id=new_run_id(), **SMALL)
    summary = result.summary
    assert summary["settings"]["mixes"] == "adaptive" and summary["settings"]["adapt_every"] == 2  # type: ignore[index]
    starting = ["geometric,harmonic,harmonic", "geometric,geometric,harmonic"]
    for island, history in zip(sorted(summary["islands"], key=lambda i: i["slot"]), histories(summary)):  # type: ignore[arg-type, index]
        assert history[0] == {"generation": 0, "mix": starting[island["slot"]]}
        generations = [step["generation"] for step in history]
        assert generations == sorted(set(generations))
        assert all(a["mix"] != b["mix"] for a, b in zip(history, history[1:]))
        assert history[-1]["mix"] == island["mix"] and island["generations"] == 25
    assert sum(len(h) - 1 for h in histories(summary)) >= 1
    switches = summary["adaptive"]["switches"]  # type: ignore[index]
    assert switches and all(s["step"] % 2 == 0 for s in switches)
    result.save(tmp_path)
    assert (tmp_path / "summary.json").exists()


def test_two_adaptive_sync_runs_give_the_same_front_and_mix_histories(tmp_path: Path) -> None:
    """--sync with adaptive mixes, twice with the same seed: the same front.csv byte for byte and
    the same mix history per slot, with a switch in it, at generations that are epoch ends + 1
    (an order decided at epoch k is applied after epoch k + 1: generation 3(k + 1) + 1)."""
    runs = []
    for name in ("first", "second"):
        result = wrnsga.solve(DATASET_1, islands=2, in_process=True, seed=5, sync=True, mixes="adaptive", adapt_every=1,
                              run_id=new_run_id(), **SMALL)
        result.save(tmp_path / name)
        assert result.summary["reproducibility"]["reproducible"] is True  # type: ignore[index]
        runs.append(((tmp_path / name / "front.csv").read_bytes(), histories(result.summary),
                     [(s["step"], s["slot"], s["to"]) for s in result.summary["adaptive"]["switches"]]))  # type: ignore[index]
    assert runs[0] == runs[1]
    _, mix_histories, switches = runs[0]
    assert switches and sum(len(h) - 1 for h in mix_histories) >= 1
    assert all(step["generation"] % 3 == 1 for h in mix_histories for step in h[1:])


def test_the_solve_command_takes_mixes_adaptive_and_refuses_it_on_one_island(tmp_path: Path) -> None:
    """`wrnsga solve --islands 2 --in-process --mixes adaptive --adapt-every 2` writes a
    summary.json with each island's mix_history and a switch; `--mixes adaptive` on one island
    is a clear error (exit 2), since one island has no other to be compared with."""
    import json

    from typer.testing import CliRunner

    from wrnsga.cli import app

    options = [f"--{name.replace('_', '-')}={value}" for name, value in SMALL.items()]
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["solve", str(DATASET_1), "--islands", "2", "--in-process", "--mixes", "adaptive",
                                      "--adapt-every", "2", "--seed", "2", "--out", str(out), *options])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert all(len(h) >= 1 and h[0]["generation"] == 0 for h in histories(summary))
    assert summary["adaptive"]["switches"] and summary["adaptive"]["every"] == 2
    refused = CliRunner().invoke(app, ["solve", str(DATASET_1), "--mixes", "adaptive", "--out", str(tmp_path / "one")])
    assert refused.exit_code == 2 and "islands > 1" in refused.output
