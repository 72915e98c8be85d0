"""`wrnsga generate`: make one of the paper's Table 1 datasets (or all of them), or a mission of
the same kind at any size, from a seed, deterministically, with its known valid plan
(`missions.generator`)."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from common.errors import WrnsgaError
from missions.generator import (
    DEFAULT_SEED,
    TABLE_1,
    GeneratedDataset,
    dataset_paths,
    generate_dataset,
    generate_mission,
    write_dataset,
)
from wrnsga.cli import app

__all__ = ["generate"]

EXIT_USAGE = 2
EXIT_FAILED = 1


def _plan_path_for(mission_path: Path) -> Path:
    name = mission_path.name
    stem = name[: -len(".json")] if name.endswith(".json") else name
    return mission_path.with_name(f"{stem}.plan.json")


@app.command()
def generate(
    dataset: Annotated[Optional[int], typer.Option("--dataset", "-d", help="Table 1 dataset id, 1..16.")] = None,
    all_datasets: Annotated[bool, typer.Option("--all", help="Generate every dataset of Table 1.")] = False,
    tasks: Annotated[
        int | None, typer.Option("--tasks", help="A mission of the bundled kind with this many tasks (with --uavs).")
    ] = None,
    uavs: Annotated[int | None, typer.Option("--uavs", help="UAVs of the mission of --tasks.")] = None,
    seed: Annotated[int, typer.Option("--seed", "-s", help="Seed of the design draws.")] = DEFAULT_SEED,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Mission file to write (with --dataset or --tasks).")] = None,
    plan_out: Annotated[
        Optional[Path],
        typer.Option("--plan-out", help="Known valid plan to write (default: the mission path with .plan.json)."),
    ] = None,
    out_dir: Annotated[
        Optional[Path], typer.Option("--out-dir", help="Folder for dataset-NN.json and dataset-NN.plan.json (with --all).")
    ] = None,
) -> None:
    """Generate a `wrnsga-mission/1` dataset and its known valid plan: same inputs, same bytes."""
    if (tasks is None) != (uavs is None):
        typer.echo("generate: --tasks and --uavs go together", err=True)
        raise typer.Exit(EXIT_USAGE)
    if sum((all_datasets, dataset is not None, tasks is not None)) != 1:
        typer.echo("generate: give exactly one of --dataset N, --all or --tasks N --uavs M", err=True)
        raise typer.Exit(EXIT_USAGE)
    if tasks is not None:
        assert uavs is not None
        _generate_sized(tasks, uavs, seed, out, plan_out)
        return
    if dataset is not None and dataset not in TABLE_1:
        typer.echo(f"generate: --dataset: expected 1..16 (the paper's Table 1), got {dataset}", err=True)
        raise typer.Exit(EXIT_USAGE)
    if dataset is not None and out is None:
        typer.echo("generate: --dataset needs --out PATH", err=True)
        raise typer.Exit(EXIT_USAGE)
    if all_datasets and out_dir is None:
        typer.echo("generate: --all needs --out-dir DIR", err=True)
        raise typer.Exit(EXIT_USAGE)
    ids = sorted(TABLE_1) if all_datasets else [int(dataset)]  # type: ignore[arg-type]
    for dataset_id in ids:
        try:
            generated = generate_dataset(dataset_id, seed)
        except WrnsgaError as error:
            typer.echo(f"generate: {error}", err=True)
            raise typer.Exit(EXIT_FAILED) from error
        if all_datasets:
            assert out_dir is not None
            mission_path, plan_path = dataset_paths(out_dir, dataset_id)
        else:
            assert out is not None
            mission_path, plan_path = out, plan_out or _plan_path_for(out)
        write_dataset(generated, mission_path, plan_path)
        typer.echo(f"dataset {dataset_id:02d} seed {seed} attempt {generated.attempt}: {mission_path} + {plan_path} "
                   f"({_objectives(generated)})")


def _objectives(generated: GeneratedDataset) -> str:
    return ", ".join(f"{k}={v:.6g}" for k, v in generated.objectives.items())


def _generate_sized(tasks: int, uavs: int, seed: int, out: Path | None, plan_out: Path | None) -> None:
    if out is None:
        typer.echo("generate: --tasks needs --out PATH", err=True)
        raise typer.Exit(EXIT_USAGE)
    try:
        generated = generate_mission(tasks, uavs, seed)
    except WrnsgaError as error:
        typer.echo(f"generate: {error}", err=True)
        raise typer.Exit(EXIT_USAGE if "must lie in" in str(error) else EXIT_FAILED) from error
    plan_path = plan_out or _plan_path_for(out)
    write_dataset(generated, out, plan_path)
    flips = generated.generated.get("profile_flips", 0)
    typer.echo(f"{tasks} tasks, {uavs} UAVs seed {seed} attempt {generated.attempt} ({flips} profile flips): "
               f"{out} + {plan_path} ({_objectives(generated)})")
