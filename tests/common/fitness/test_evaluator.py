"""Hand-computed cases of the CSP fitness: each constraint family and each objective."""
from __future__ import annotations

import math

import numpy as np
import pytest

from common.fitness.evaluator import FAMILIES, Fitness
from common.geometry.projection import LocalProjection

from builders import (
    walled_in_mission,
    CLIMB, DESCENT, EOIR, MAX_SPEED, MIN_CONSUMPTION, ONE_DEGREE_NM, build, mission_dict, plan, report,
    station, task, uav,
)

L = ONE_DEGREE_NM


def climb_leg(length_nm: float, cruise: dict[str, float]) -> tuple[float, float, float]:
    """(time s, fuel kg, distance NM) from sea level to a task at the cruise altitude."""
    climb_s = cruise["altitude_ft"] / CLIMB["rate_ft_min"] * 60
    climb_nm = CLIMB["speed_kn"] * climb_s / 3600
    cruise_s = (length_nm - climb_nm) / cruise["speed_kn"] * 3600
    fuel = CLIMB["fuel_kg_h"] * climb_s / 3600 + cruise["fuel_kg_h"] * cruise_s / 3600
    return climb_s + cruise_s, fuel, length_nm


def only(report_: dict, *families: str) -> dict[str, int]:
    by_family = report_["violations"]["by_family"]
    assert set(by_family) == set(FAMILIES)
    return {f: n for f, n in by_family.items() if n}


def single(mission, profile="min", ret="min", sensor="EOIR"):
    return plan(mission, {"t1": (["u1"], [profile], [sensor])}, ["t1"], returns={"u1": ret})


def test_single_uav_single_task_by_hand():
    """Times, fuel, distance, cost and makespan of one UAV doing one task, worked out on paper:
    climb to 10,000 ft at 1,000 ft/min, cruise at 120 kn, perform for 1,200 s at 30 + 6 kg/h,
    fly home with the max-speed profile (descend to 6,000 ft, cruise at 200 kn, descend)."""
    mission = build(mission_dict())
    out = report(mission, single(mission, "min", "max"))
    assert out["valid"], out["violations"]
    leg_s, leg_fuel, leg_nm = climb_leg(L, MIN_CONSUMPTION)
    task_fuel = (MIN_CONSUMPTION["fuel_kg_h"] + EOIR["fuel_kg_h"]) * 1200 / 3600
    task_nm = MIN_CONSUMPTION["speed_kn"] * 1200 / 3600
    d1_s, d2_s = 4000 / DESCENT["rate_ft_min"] * 60, 6000 / DESCENT["rate_ft_min"] * 60
    descent_nm = DESCENT["speed_kn"] * (d1_s + d2_s) / 3600
    home_cruise_s = (L - descent_nm) / MAX_SPEED["speed_kn"] * 3600
    home_s = d1_s + d2_s + home_cruise_s
    home_fuel = DESCENT["fuel_kg_h"] * (d1_s + d2_s) / 3600 + MAX_SPEED["fuel_kg_h"] * home_cruise_s / 3600
    landing = leg_s + 1200 + home_s
    (timeline,) = out["timeline"]
    assert timeline["takeoff_s"] == pytest.approx(0.0, abs=1e-6)
    assert timeline["tasks"][0]["start_s"] == pytest.approx(leg_s)
    assert timeline["tasks"][0]["end_s"] == pytest.approx(leg_s + 1200)
    assert timeline["landing_s"] == pytest.approx(landing)
    objectives = out["objectives"]
    assert objectives["makespan_s"] == pytest.approx(landing)
    assert objectives["flight_time_s"] == pytest.approx(landing)
    assert objectives["uavs"] == 1
    assert objectives["fuel_kg"] == pytest.approx(leg_fuel + task_fuel + home_fuel)
    assert objectives["distance_nm"] == pytest.approx(leg_nm + task_nm + L)
    assert objectives["cost"] == pytest.approx(1000 * landing / 3600 + EOIR["cost_per_h"] * 1200 / 3600)
    assert timeline["fuel_left_kg"] == pytest.approx(500 - objectives["fuel_kg"])


def test_low_fuel_risk_by_hand():
    """With a tank just big enough, the low-fuel factor is 100 (F_th - F_left) / F_th and the
    other three factors vanish (flat sea-level terrain, a single UAV, clear line of sight)."""
    burn = report(build(mission_dict()), single(build(mission_dict())))["objectives"]["fuel_kg"]
    tank = burn / 0.9  # 10 % of the tank left, half the 20 % threshold
    mission = build(mission_dict(uavs=[uav(fuel_kg=tank)]))
    out = report(mission, single(mission))
    assert out["valid"]
    threshold = 0.2 * tank
    expected = 100 * (threshold - (tank - burn)) / threshold
    assert out["risk_factors_pct"]["low_fuel"] == pytest.approx(expected)
    assert out["risk_factors_pct"]["near_ground"] == 0
    assert out["risk_factors_pct"]["out_of_sight"] == 0
    assert out["risk_factors_pct"]["near_others"] == 0
    assert out["objectives"]["risk_pct"] == pytest.approx(expected / 4)


@pytest.mark.parametrize(
    ("overrides", "genes", "family"),
    [
        ({}, {"sensor": "SAR"}, "sensor"),
        ({"tasks": [task(window_s=[0, 1000])]}, {}, "temporal"),
        ({"ground_stations": [station(uav_types=["HALE"])]}, {}, "gcs_type"),
        ({"ground_stations": [station(range_nm=20)]}, {}, "gcs_range"),
        ({"tasks": [task(altitude_ft=30000)]}, {}, "altitude"),
        ({"uavs": [uav(fuel_kg=20)]}, {}, "fuel"),
        ({"uavs": [uav(max_flight_time_h=1.0)]}, {}, "flight_time"),
        ({"uavs": [uav(range_nm=100)]}, {}, "range"),
    ],
)
def test_each_single_uav_family_counts_once(overrides, genes, family):
    """Breaking one constraint of a one-UAV, one-task plan counts exactly one violation, in
    exactly that family."""
    data = mission_dict(**overrides)
    if family == "sensor":
        data["uavs"][0]["sensors"].append({"type": "SAR", "fuel_kg_h": 1.0, "cost_per_h": 1.0})
    mission = build(data)
    out = report(mission, single(mission, **genes))
    assert only(out) == {family: 1}
    assert not out["valid"]
    assert out["objectives"]["risk_pct"] is None


def test_window_earliest_start_delays_and_ground_wait_is_free():
    """A task that may not start before its window waits: the UAV waits on the ground before
    its first task, so its flight time and fuel do not change."""
    early = report(build(mission_dict()), single(build(mission_dict())))
    mission = build(mission_dict(tasks=[task(window_s=[5000, 20000])]))
    late = report(mission, single(mission))
    assert late["valid"]
    assert late["timeline"][0]["tasks"][0]["start_s"] == pytest.approx(5000)
    assert late["objectives"]["flight_time_s"] == pytest.approx(early["objectives"]["flight_time_s"])
    assert late["objectives"]["fuel_kg"] == pytest.approx(early["objectives"]["fuel_kg"])


def test_airborne_wait_between_tasks_burns_fuel():
    """Waiting between two tasks is airborne at the first task's altitude at min-consumption
    burn: fuel and flight time grow by exactly the wait, distance does not."""
    two = [task("t1", (-3.0, 40.5)), task("t2", (-3.0, 40.5), duration_s=600)]
    free = build(mission_dict(tasks=two))
    genes = {"t1": (["u1"], ["min"], ["EOIR"]), "t2": (["u1"], ["min"], ["EOIR"])}
    base = report(free, plan(free, genes, ["t1", "t2"]))
    start_t2 = base["timeline"][0]["tasks"][1]["start_s"]
    delayed = [two[0], task("t2", (-3.0, 40.5), duration_s=600, window_s=[start_t2 + 900, 1e6])]
    mission = build(mission_dict(tasks=delayed))
    out = report(mission, plan(mission, genes, ["t1", "t2"]))
    assert out["valid"]
    assert out["timeline"][0]["tasks"][1]["start_s"] == pytest.approx(start_t2 + 900)
    assert out["objectives"]["flight_time_s"] == pytest.approx(base["objectives"]["flight_time_s"] + 900)
    assert out["objectives"]["fuel_kg"] == pytest.approx(
        base["objectives"]["fuel_kg"] + MIN_CONSUMPTION["fuel_kg_h"] * 900 / 3600)
    assert out["objectives"]["distance_nm"] == pytest.approx(base["objectives"]["distance_nm"])


# Two UAVs, two tasks at one place: u1 from the south, u2 (slower cruise) from the north.
SLOW = dict(MIN_CONSUMPTION, speed_kn=100.0)


def two_uav_mission(durations, relation=None, **overrides):
    fields = {
        "uavs": [uav("u1", (-3.0, 39.5)), uav("u2", (-3.0, 41.5), profiles={
            "climb": dict(CLIMB), "descent": dict(DESCENT), "min_consumption": SLOW, "max_speed": dict(MAX_SPEED)})],
        "ground_stations": [station(at=(-3.0, 40.5))],
        "tasks": [task("t1", (-3.0, 40.5), duration_s=durations[0]), task("t2", (-3.0, 40.5), duration_s=durations[1])],
    }
    fields.update(overrides)
    data = mission_dict(**fields)
    if relation:
        data["time_dependencies"] = [{"a": "t1", "relation": relation, "b": "t2"}]
    return build(data)


def two_uav_plan(mission):
    return plan(mission, {"t1": (["u1"], ["min"], ["EOIR"]), "t2": (["u2"], ["min"], ["EOIR"])}, ["t1", "t2"])


A1 = climb_leg(L, MIN_CONSUMPTION)[0]
A2 = climb_leg(L, SLOW)[0]


def _expected_starts(relation, da, db):
    if relation == "before":
        return A1, max(A2, A1 + da)
    if relation == "meets":
        sa = max(A1, A2 - da)
        return sa, sa + da
    if relation == "overlaps":
        return A1, max(A2, A1 + 1)
    if relation in ("starts", "equals"):
        return max(A1, A2), max(A1, A2)
    if relation == "during":
        sa = max(A1, A2)
        return sa, max(A2, sa - (db - da))
    sb = max(A2, A1 - (db - da))  # finishes
    return sb + db - da, sb


@pytest.mark.parametrize(
    ("relation", "durations"),
    [("before", (1200, 1200)), ("meets", (1200, 1200)), ("overlaps", (1200, 1200)),
     ("starts", (600, 1200)), ("during", (600, 1200)), ("finishes", (600, 1200)), ("equals", (900, 900))],
)
def test_allen_relation_gives_the_earliest_schedule(relation, durations):
    """Each Allen relation yields the earliest start times that satisfy it, given each UAV's
    arrival (A1 for u1, A2 for u2) and the durations, and counts no temporal violation."""
    assert A1 < A2 < A1 + 1199  # the geometry the expectations assume
    mission = two_uav_mission(durations, relation)
    out = report(mission, two_uav_plan(mission))
    assert out["violations"]["by_family"]["temporal"] == 0
    starts = {t["task"]: t["start_s"] for u in out["timeline"] for t in u["tasks"]}
    expected = _expected_starts(relation, *durations)
    assert (starts["t1"], starts["t2"]) == pytest.approx(expected)


def test_equals_with_unequal_durations_is_inconsistent():
    """`equals` between tasks of different durations has no schedule: a temporal violation."""
    mission = two_uav_mission((600, 1200), "equals")
    out = report(mission, two_uav_plan(mission))
    assert out["violations"]["by_family"]["temporal"] >= 1


def test_separation_between_two_tasks_at_one_place():
    """Two UAVs doing different tasks at the same point at the same time are too close: one
    separation violation for the pair; done as one multi-UAV task they are exempt."""
    mission = two_uav_mission((1200, 1200), "starts")
    assert only(report(mission, two_uav_plan(mission))) == {"separation": 1}
    multi = build(mission_dict(
        uavs=[uav("u1", (-3.0, 39.5)), uav("u2", (-3.0, 41.5))],
        ground_stations=[station(at=(-3.0, 40.5))],
        tasks=[task("t1", (-3.0, 40.5), multi_uav=True)],
    ))
    out = report(multi, plan(multi, {"t1": (["u1", "u2"], ["min", "min"], ["EOIR", "EOIR"])}, ["t1"]))
    assert out["valid"], out["violations"]
    (u1, u2) = out["timeline"]
    assert u1["tasks"][0]["start_s"] == pytest.approx(A1)  # both arrive together
    assert u1["tasks"][0]["end_s"] - u1["tasks"][0]["start_s"] == pytest.approx(600)  # 1200 s / 2 UAVs
    assert u2["tasks"][0]["start_s"] == pytest.approx(A1)
    assert u2["takeoff_s"] == pytest.approx(0.0, abs=1e-6)  # same cruise: no ground wait


def test_multi_uav_task_waits_for_the_slowest():
    """All UAVs of a multi-UAV task start it together, so the faster one waits on the ground."""
    slow_u2 = uav("u2", (-3.0, 41.5), profiles={
        "climb": dict(CLIMB), "descent": dict(DESCENT), "min_consumption": SLOW, "max_speed": dict(MAX_SPEED)})
    multi = build(mission_dict(uavs=[uav("u1", (-3.0, 39.5)), slow_u2],
                               ground_stations=[station(at=(-3.0, 40.5))],
                               tasks=[task("t1", (-3.0, 40.5), multi_uav=True)]))
    out = report(multi, plan(multi, {"t1": (["u1", "u2"], ["min", "min"], ["EOIR", "EOIR"])}, ["t1"]))
    u1 = out["timeline"][0]
    assert u1["tasks"][0]["start_s"] == pytest.approx(A2)
    assert u1["takeoff_s"] == pytest.approx(A2 - A1)


def test_vehicle_dependencies():
    """`same` is broken when no UAV does both tasks, `different` when one does."""
    for relation, together, expected in [("same", False, 1), ("same", True, 0), ("different", True, 1),
                                         ("different", False, 0)]:
        mission = two_uav_mission((600, 600), vehicle_dependencies=[{"a": "t1", "b": "t2", "relation": relation}])
        owner = "u1" if together else "u2"
        genes = {"t1": (["u1"], ["min"], ["EOIR"]), "t2": ([owner], ["min"], ["EOIR"])}
        out = report(mission, plan(mission, genes, ["t1", "t2"]))
        assert out["violations"]["by_family"]["vehicle"] == expected, (relation, together)


def test_gcs_capacity_counts_per_station():
    """Two used UAVs on a GCS that takes one: one capacity violation."""
    mission = two_uav_mission((600, 600), ground_stations=[station(at=(-3.0, 40.5), max_uavs=1)])
    genes = {"t1": (["u1"], ["min"], ["EOIR"]), "t2": (["u2"], ["min"], ["EOIR"])}
    out = report(mission, plan(mission, genes, ["t1", "t2"]))
    assert out["violations"]["by_family"]["gcs_capacity"] == 1


def test_route_around_a_no_fly_zone():
    """With an NFZ square across the straight line (margin 0), the leg follows the square's
    corners: base, two corners, task; and the distance objective counts that route."""
    square = [[-3.2, 39.9], [-2.9, 39.9], [-2.9, 40.1], [-3.2, 40.1], [-3.2, 39.9]]
    mission = build(mission_dict(no_fly_zones=[{"id": "z1", "polygon": {"type": "Polygon", "coordinates": [square]}}],
                                 ground_stations=[station(at=(-3.5, 40.0))], settings={"nfz_margin_nm": 0.0}))
    out = report(mission, single(mission))
    assert out["valid"], out["violations"]
    projection = LocalProjection.centred_on(mission.all_lonlat())
    b, c1, c2, t = projection.to_local(np.array([[-3.0, 39.5], [-2.9, 39.9], [-2.9, 40.1], [-3.0, 40.5]]))
    around = np.linalg.norm(c1 - b) + np.linalg.norm(c2 - c1) + np.linalg.norm(t - c2)
    assert around > np.linalg.norm(t - b)
    assert out["objectives"]["distance_nm"] == pytest.approx(2 * around + 40)


def test_enclosed_task_has_no_route():
    """A task walled in by no-fly zones cannot be reached: a path violation for each leg."""
    mission = walled_in_mission()
    out = report(mission, single(mission))
    assert out["violations"]["by_family"]["path"] == 2


def _line_task_mission(line):
    """Two UAVs, one multi-UAV LineString task along `line`, an NFZ square around (-3, 40.5)."""
    square = [[-3.05, 40.45], [-2.95, 40.45], [-2.95, 40.55], [-3.05, 40.55], [-3.05, 40.45]]
    return build(mission_dict(
        uavs=[uav("u1"), uav("u2", base=(-3.02, 39.5))],
        tasks=[task(zone={"type": "LineString", "coordinates": line}, multi_uav=True)],
        no_fly_zones=[{"id": "z1", "polygon": {"type": "Polygon", "coordinates": [square]}}],
        settings={"nfz_margin_nm": 0.5},
    ))


def test_a_task_line_through_a_no_fly_zone_is_a_path_violation_per_uav():
    """A LineString task whose own line enters a grown NFZ counts one `path` violation for each
    UAV that performs it (the legs to and from it have routes): 1 with one UAV, 2 with two.
    The same line moved west of the zone breaks nothing."""
    through = _line_task_mission([[-3.2, 40.5], [-2.8, 40.5]])
    one = plan(through, {"t1": (["u1"], ["min"], ["EOIR"])}, ["t1"])
    both = plan(through, {"t1": (["u1", "u2"], ["min", "min"], ["EOIR", "EOIR"])}, ["t1"])
    assert only(report(through, one)) == {"path": 1}
    # Two UAVs flying the same routes side by side also break separation: not the point here.
    assert only(report(through, both))["path"] == 2
    beside = _line_task_mission([[-3.2, 40.5], [-3.1, 40.6]])
    assert report(beside, plan(beside, {"t1": (["u1"], ["min"], ["EOIR"])}, ["t1"]))["valid"]
    assert "path" not in only(report(beside, plan(beside, {"t1": (["u1", "u2"], ["min", "min"], ["EOIR", "EOIR"])}, ["t1"])))


def _ridge_terrain(height_ft: float) -> dict[str, object]:
    rows = [[0.0, 0.0, 0.0] for _ in range(21)]  # north 41.0 (row 0) .. south 39.0, every 0.1 deg
    rows[8] = [height_ft] * 3  # latitude 40.2, between the GCS (40.0) and the task (40.5)
    return {"west": -3.5, "south": 39.0, "east": -2.5, "north": 41.0, "elevation_ft": rows}


def test_terrain_masks_the_gcs():
    """A ridge between the GCS and a low task hides the UAV for at least the whole task, which
    the exact line-of-sight check confirms; without terrain the factor is zero."""
    low_task = [task(altitude_ft=1000.0)]
    flat = build(mission_dict(tasks=low_task))
    assert report(flat, single(flat))["risk_factors_pct"]["out_of_sight"] == 0
    mission = build(mission_dict(tasks=low_task, terrain=_ridge_terrain(8000.0)))
    out = report(mission, single(mission))
    assert out["valid"], out["violations"]
    fitness = Fitness.of(mission)
    gcs_xyz = np.array([*fitness.geometry.gcs_xy[0], 30.0])
    task_xyz = np.array([*fitness.geometry.entry_xy[0], 1000.0])
    assert not fitness.terrain.line_of_sight(gcs_xyz, task_xyz)
    share = 100 * 1200 / out["objectives"]["flight_time_s"]
    assert share <= out["risk_factors_pct"]["out_of_sight"] < 100


def test_flying_into_terrain_is_a_ground_violation():
    """A task below the top of a ridge it sits on puts the UAV under the terrain."""
    mission = build(mission_dict(tasks=[task(at=(-3.0, 40.2), altitude_ft=3000.0)], terrain=_ridge_terrain(8000.0)))
    out = report(mission, single(mission))
    assert out["violations"]["by_family"]["ground"] == 1


def test_batch_equals_one_by_one():
    """`evaluate` on a batch gives, plan by plan, what `timeline` gives for each alone."""
    mission = two_uav_mission((600, 1200), "before")
    fitness = Fitness.of(mission)
    a = two_uav_plan(mission)
    b = plan(mission, {"t1": (["u2"], ["max"], ["EOIR"]), "t2": (["u1"], ["min"], ["EOIR"])}, ["t2", "t1"])
    from common.mission.encoding import Genomes

    batch = Genomes.concat([a, b])
    evaluation = fitness.evaluate(batch)
    for i in range(2):
        one = fitness.timeline(batch, i)
        assert evaluation.total[i] == one["violations"]["total"]
        for k, name in enumerate(("cost", "makespan_s", "fuel_kg", "distance_nm")):
            assert evaluation.objectives[i, [0, 1, 4, 6][k]] == pytest.approx(one["objectives"][name])
    assert math.isfinite(evaluation.objectives[0, 0])
