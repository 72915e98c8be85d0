"""Graded violations on hand-made plans: every family's instance is named with its amount in
the family's unit, the amounts add up to the plan's, and cv is their sum over the mission's
scales (docs/MODEL.md section 5)."""
from __future__ import annotations

import numpy as np
import pytest
from builders import (
    walled_in_mission,
    ONE_DEGREE_NM,
    build,
    mission_dict,
    plan,
    report,
    station,
    task,
    uav,
)

from common.fitness.evaluator import FAMILIES, Fitness
from common.fitness.violations import FAMILY_UNITS, violation_scales

L = ONE_DEGREE_NM


def _single(mission, sensor="EOIR"):
    return plan(mission, {"t1": (["u1"], ["min"], [sensor])}, ["t1"])


def _instances(out, family):
    found = [i for i in out["violations"]["instances"] if i["family"] == family]
    assert len(found) == out["violations"]["by_family"][family], out["violations"]
    return found


def _check_sums(out):
    """Each family's instances add up to its amount, and every instance is in its unit."""
    amounts = out["violations"]["amounts"]
    for family in FAMILIES:
        found = [i for i in out["violations"]["instances"] if i["family"] == family]
        assert sum(i["amount"] for i in found) == pytest.approx(amounts.get(family, 0.0))
        assert all(i["unit"] == FAMILY_UNITS[FAMILIES.index(family)] for i in found)
    assert len(out["violations"]["instances"]) == out["violations"]["total"]


def _uav_flight(out):
    (flight,) = out["timeline"]
    return flight


def test_a_late_task_says_by_how_much():
    """A 1,200 s task with a window closing at 1,000 s ends late by its end minus 1,000 s,
    said in the issue's words."""
    mission = build(mission_dict(tasks=[task(window_s=[0, 1000])]))
    out = report(mission, _single(mission))
    (late,) = _instances(out, "temporal")
    end = _uav_flight(out)["tasks"][0]["end_s"]
    assert late["amount"] == pytest.approx(end - 1000)
    assert (late["bound"], late["value"]) == (pytest.approx(1000), pytest.approx(end))
    assert late["tasks"] == ["t1"] and late["uavs"] == ["u1"] and late["unit"] == "s"
    assert late["message"] == (f"t1 (u1) ends at {end:,.0f} s; its window closes at 1,000 s: "
                               f"{end - 1000:,.0f} s late")
    _check_sums(out)


def test_an_impossible_equals_fails_by_the_difference_of_durations():
    """`t1 equals t2` with durations 600 s and 1,200 s has no schedule: the relation fails by
    600 s whatever the propagation leaves (equal starts, or equal ends)."""
    mission = build(mission_dict(
        uavs=[uav("u1", (-3.0, 39.5)), uav("u2", (-3.0, 41.5))],
        ground_stations=[station(at=(-3.0, 40.5))],
        tasks=[task("t1", (-3.0, 40.5), duration_s=600), task("t2", (-3.1, 40.5), duration_s=1200)],
        time_dependencies=[{"a": "t1", "relation": "equals", "b": "t2"}],
    ))
    out = report(mission, plan(mission, {"t1": (["u1"], ["min"], ["EOIR"]), "t2": (["u2"], ["min"], ["EOIR"])},
                               ["t1", "t2"]))
    relation = [i for i in _instances(out, "temporal") if i["tasks"] == ["t1", "t2"]]
    assert len(relation) == 1
    assert relation[0]["amount"] == pytest.approx(600)
    assert relation[0]["message"].startswith("t1 equals t2 fails by 600 s")
    _check_sums(out)


@pytest.mark.parametrize(
    ("overrides", "family", "bound", "unit"),
    [
        ({"tasks": [task(altitude_ft=30000)]}, "altitude", 25000.0, "ft"),
        ({"uavs": [uav(fuel_kg=20)]}, "fuel", 20.0, "kg"),
        ({"uavs": [uav(max_flight_time_h=1.0)]}, "flight_time", 3600.0, "s"),
        ({"uavs": [uav(range_nm=100)]}, "range", 100.0, "nm"),
        ({"ground_stations": [station(range_nm=20)]}, "gcs_range", 20.0, "nm"),
    ],
)
def test_a_bound_broken_by_one_uav_is_over_by_value_minus_bound(overrides, family, bound, unit):
    """One UAV, one task, one bound too small: one instance whose amount is what the plan has
    (fuel burnt, time flown, distance, ceiling asked, furthest distance from the GCS) minus the
    bound, each worked out from the plan's own timeline and objectives."""
    mission = build(mission_dict(**overrides))
    out = report(mission, _single(mission))
    (instance,) = _instances(out, family)
    flight = _uav_flight(out)
    expected_value = {
        "altitude": 30000.0,
        "fuel": flight["fuel_used_kg"],
        "flight_time": flight["landing_s"] - flight["takeoff_s"],
        "range": None,  # the distance objective is null for an invalid plan: checked by the amount
        "gcs_range": L / 2,  # the task sits half a degree from the GCS, held there for 1,200 s
    }[family]
    assert instance["bound"] == pytest.approx(bound)
    if expected_value is not None:
        assert instance["value"] == pytest.approx(expected_value, abs=1e-6)
    assert instance["amount"] == pytest.approx(instance["value"] - bound)
    assert instance["amount"] > 0 and instance["unit"] == unit and instance["uavs"] == ["u1"]
    _check_sums(out)


def test_range_over_is_the_distance_flown_minus_the_range():
    """The range amount is the distance flown minus the range: the distance of the same plan
    on a UAV with range enough."""
    short = build(mission_dict(uavs=[uav(range_nm=100)]))
    enough = build(mission_dict())
    flown = report(enough, _single(enough))["objectives"]["distance_nm"]
    (instance,) = _instances(report(short, _single(short)), "range")
    assert instance["amount"] == pytest.approx(flown - 100)


def test_yes_no_families_count_one_per_instance():
    """sensor, gcs_type, vehicle and path instances weigh 1 each, with no bound or value."""
    data = mission_dict(ground_stations=[station(uav_types=["HALE"])])
    data["uavs"][0]["sensors"].append({"type": "SAR", "fuel_kg_h": 1.0, "cost_per_h": 1.0})
    mission = build(data)
    out = report(mission, _single(mission, sensor="SAR"))
    (sensor,) = _instances(out, "sensor")
    (gcs_type,) = _instances(out, "gcs_type")
    assert sensor["amount"] == gcs_type["amount"] == 1.0
    assert sensor["bound"] is None and sensor["value"] is None
    assert "SAR" in sensor["message"] and gcs_type["gcs"] == ["g1"]
    _check_sums(out)


def test_vehicle_and_capacity_name_their_tasks_and_station():
    """`same` broken by two UAVs: one vehicle instance naming both tasks; two UAVs on a GCS
    that takes one: one UAV over."""
    mission = build(mission_dict(
        uavs=[uav("u1", (-3.0, 39.5)), uav("u2", (-3.0, 41.5))],
        ground_stations=[station(at=(-3.0, 40.5), max_uavs=1)],
        tasks=[task("t1", (-3.0, 40.4), duration_s=600), task("t2", (-3.0, 40.6), duration_s=600)],
        vehicle_dependencies=[{"a": "t1", "b": "t2", "relation": "same"}],
    ))
    out = report(mission, plan(mission, {"t1": (["u1"], ["min"], ["EOIR"]), "t2": (["u2"], ["min"], ["EOIR"])},
                               ["t1", "t2"]))
    (vehicle,) = _instances(out, "vehicle")
    (capacity,) = _instances(out, "gcs_capacity")
    assert vehicle["tasks"] == ["t1", "t2"] and vehicle["amount"] == 1.0
    assert (capacity["bound"], capacity["value"], capacity["amount"]) == (1.0, 2.0, 1.0)
    assert capacity["unit"] == "uavs" and capacity["gcs"] == ["g1"]
    _check_sums(out)


def test_walled_in_task_has_one_path_instance_per_leg():
    """A task walled in by no-fly zones: its two legs each an instance, from and to the base."""
    mission = walled_in_mission()
    out = report(mission, _single(mission))
    legs = _instances(out, "path")
    assert [leg["message"] for leg in legs] == ["u1's leg from its base to t1 crosses a no-fly zone",
                                                "u1's leg from t1 to its base crosses a no-fly zone"]
    _check_sums(out)


def test_flying_under_a_ridge_is_below_by_the_depth():
    """A task at 3,000 ft on a ridge of 8,000 ft: the UAV is below the terrain by the terrain
    under it minus its altitude (the grid interpolated under the projected task point gives a
    little under 8,000 ft), deepest while it performs at 3,000 ft."""
    rows = [[0.0, 0.0, 0.0] for _ in range(21)]
    rows[8] = [8000.0] * 3  # latitude 40.2
    terrain = {"west": -3.5, "south": 39.0, "east": -2.5, "north": 41.0, "elevation_ft": rows}
    mission = build(mission_dict(tasks=[task(at=(-3.0, 40.2), altitude_ft=3000.0)], terrain=terrain))
    out = report(mission, _single(mission))
    (ground,) = _instances(out, "ground")
    assert ground["value"] == pytest.approx(3000.0)
    assert 7000.0 < ground["bound"] <= 8000.0
    assert ground["amount"] == pytest.approx(ground["bound"] - 3000.0)
    assert ground["unit"] == "ft" and ground["uavs"] == ["u1"] and ground["message"].endswith("ft below")
    _check_sums(out)


def test_two_uavs_at_one_point_are_short_by_the_whole_separation():
    """Two UAVs doing different tasks at one point at once: 0 NM apart at their closest, so
    short by the whole minimum separation."""
    mission = build(mission_dict(
        uavs=[uav("u1", (-3.0, 39.5)), uav("u2", (-3.0, 41.5))],
        ground_stations=[station(at=(-3.0, 40.5))],
        tasks=[task("t1", (-3.0, 40.5), duration_s=1200), task("t2", (-3.0, 40.5), duration_s=1200)],
        time_dependencies=[{"a": "t1", "relation": "starts", "b": "t2"}],
    ))
    out = report(mission, plan(mission, {"t1": (["u1"], ["min"], ["EOIR"]), "t2": (["u2"], ["min"], ["EOIR"])},
                               ["t1", "t2"]))
    (short,) = _instances(out, "separation")
    assert short["value"] == pytest.approx(0.0, abs=1e-9)
    assert short["amount"] == pytest.approx(short["bound"])
    assert short["uavs"] == ["u1", "u2"] and short["unit"] == "nm"
    _check_sums(out)


def test_cv_is_the_sum_of_amounts_over_the_scales():
    """cv of a plan is sum(amount / scale); 0 for a valid plan; the batch's cv agrees."""
    mission = build(mission_dict(uavs=[uav(fuel_kg=20, max_flight_time_h=1.0)]))
    fitness = Fitness.of(mission)
    genomes = _single(mission)
    out = fitness.timeline(genomes, 0)
    scales = violation_scales(fitness.tables)
    expected = sum(a / scales[FAMILIES.index(f)] for f, a in out["violations"]["amounts"].items())
    assert out["violations"]["cv"] == pytest.approx(expected)
    assert fitness.evaluate(genomes).cv[0] == pytest.approx(expected)
    assert scales[FAMILIES.index("fuel")] == 20.0 and scales[FAMILIES.index("flight_time")] == 3600.0
    valid = build(mission_dict())
    assert Fitness.of(valid).evaluate(_single(valid)).cv.tolist() == [0.0]


def test_batch_amounts_equal_the_detailed_ones():
    """evaluate() (no instance log) and timeline() give the same amounts."""
    mission = build(mission_dict(uavs=[uav(fuel_kg=20, range_nm=100)], tasks=[task(window_s=[0, 1000])]))
    fitness = Fitness.of(mission)
    genomes = _single(mission)
    amounts = fitness.evaluate(genomes).amounts[0]
    detailed = fitness.timeline(genomes, 0)["violations"]["amounts"]
    assert {f: a for f, a in zip(FAMILIES, amounts) if a > 0} == pytest.approx(detailed)
    assert np.count_nonzero(amounts) == 3
