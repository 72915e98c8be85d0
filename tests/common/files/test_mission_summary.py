"""Tests of `common.files.mission_summary`: the paper's per-allele search-space sizes (section 3.1),
worked out by hand."""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

from common.files.mission_file import load_mission, mission_from_dict
from common.files.mission_summary import allele_space_sizes, search_space_size, summarize

TINY = Path(__file__).resolve().parents[2] / "data" / "tiny.json"


def test_tiny_sizes_by_hand() -> None:
    """tiny: T = 3, T_MU = 1 (t2, 2 sensor types), U = 2, G = 1.
    assign 2^2 x 3 = 12; path 2^2 x (2^3 - 2) = 24; sensor 1 x (2 + 2^2) x 1 = 6; order 3! = 6;
    gcs 1^2 = 1; return 2^2 = 4; total 41472."""
    mission = load_mission(TINY)
    assert allele_space_sizes(mission) == {
        "assign": 12,
        "path_profile": 24,
        "sensor": 6,
        "order": 6,
        "gcs": 1,
        "return_profile": 4,
    }
    assert search_space_size(mission) == 41472


def _figure_mission() -> dict[str, object]:
    """The paper's figure 1 shape: 5 tasks (T1, T3, T4 multi-UAV), 3 UAVs, 2 GCSs, every task
    accepting s = 2 sensor types."""
    data = json.loads(TINY.read_text())
    template = data["tasks"][1]  # type: ignore[index]
    tasks = []
    for k in range(5):
        task = copy.deepcopy(template)
        task["id"] = f"T{k + 1}"
        task["multi_uav"] = k in (0, 2, 3)
        tasks.append(task)
    data["tasks"] = tasks
    data["time_dependencies"] = []
    uav = copy.deepcopy(data["uavs"][0])  # type: ignore[index]
    uav["id"] = "u3"
    data["uavs"].append(uav)  # type: ignore[attr-defined]
    gcs = copy.deepcopy(data["ground_stations"][0])  # type: ignore[index]
    gcs["id"] = "g2"
    data["ground_stations"].append(gcs)  # type: ignore[attr-defined]
    return data


def test_paper_figure_sizes_by_hand() -> None:
    """T = 5, T_MU = 3, U = 3, G = 2, s = 2: assign 3^2 x 7^3 = 3087; path 2^2 x 14^3 = 10976;
    sensor 2^2 x (2 + 4 + 8)^3 = 10976; order 120; gcs 2^3 = 8; return 2^3 = 8."""
    mission = mission_from_dict(_figure_mission(), "figure")
    sizes = allele_space_sizes(mission)
    assert sizes == {"assign": 3087, "path_profile": 10976, "sensor": 10976, "order": 120, "gcs": 8, "return_profile": 8}
    assert search_space_size(mission) == 3087 * 10976 * 10976 * 120 * 8 * 8


def test_sensor_size_uses_each_tasks_count() -> None:
    """Tasks accepting 1, 2 and 3 sensor types (single-UAV) multiply to 1 x 2 x 3; made
    multi-UAV with U = 2, the 3-type task counts 3 + 9 = 12."""
    data = json.loads(TINY.read_text())
    for task, sensors in zip(data["tasks"], (["EOIR"], ["EOIR", "SAR"], ["EOIR", "SAR", "MPR"])):  # type: ignore[arg-type]
        task["sensors"] = sensors
        task["multi_uav"] = False
    assert allele_space_sizes(mission_from_dict(data, "t"))["sensor"] == 6
    data["tasks"][2]["multi_uav"] = True  # type: ignore[index]
    assert allele_space_sizes(mission_from_dict(data, "t"))["sensor"] == 1 * 2 * 12


def test_sizes_are_exact_ints_beyond_float_range() -> None:
    """With 200 tasks the order allele alone is 200! (375 digits): kept exact, not a float."""
    data = json.loads(TINY.read_text())
    template = data["tasks"][0]  # type: ignore[index]
    tasks = []
    for k in range(200):
        task = copy.deepcopy(template)
        task["id"] = f"t{k}"
        tasks.append(task)
    data["tasks"] = tasks
    data["time_dependencies"] = []
    sizes = allele_space_sizes(mission_from_dict(data, "big"))
    assert sizes["order"] == math.factorial(200) and len(str(sizes["order"])) == 375
    assert sizes["assign"] == 2**200
    assert all(type(v) is int for v in sizes.values())


def test_summary_counts() -> None:
    """The summary counts tiny's parts: 3 tasks (1 multi-UAV), 1 MALE and 1 HALE, 1 GCS,
    1 NFZ, 1 time dependency, no vehicle dependency, no warnings."""
    summary = summarize(load_mission(TINY))
    assert (summary.n_tasks, summary.n_multi_uav_tasks, summary.n_uavs) == (3, 1, 2)
    assert summary.uavs_by_type == {"MALE": 1, "HALE": 1}
    assert (summary.n_ground_stations, summary.n_no_fly_zones) == (1, 1)
    assert (summary.n_time_dependencies, summary.n_vehicle_dependencies) == (1, 0)
    assert summary.total_space_size == 41472
    assert summary.as_dict()["search_space"] == {
        "alleles": summary.space_sizes,
        "total": 41472,
        "total_log10": math.log10(41472),
    }
    assert summary.warnings == ()
