"""Tests of the fleet file (common/files/fleet_file.py): catalog types by name, full figures,
ids, problems by JSON path, and the fleet a mission exports."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from common.files.fleet_file import FLEET_FORMAT, UavSpec, fleet_from_dict, fleet_to_dict, load_fleet
from common.files.mission_file import load_mission
from missions.catalog import uav_specs

CATALOG = uav_specs()
TINY = Path(__file__).resolve().parents[2] / "data" / "tiny.json"


def fleet(*groups: dict[str, object], **top: object) -> dict[str, object]:
    return {"format": FLEET_FORMAT, "uavs": list(groups), **top}


def test_a_catalog_type_by_name_takes_the_catalog_figures() -> None:
    """`{"type": "MALE"}` is a UAV with every figure of the catalog's MALE; sensors named pick
    the catalog's figures for them, in the order given; a figure written overrides the catalog."""
    read, problems = fleet_from_dict(fleet(
        {"type": "MALE", "base": "b1"},
        {"type": "MALE", "base": "b1", "sensors": ["MPR", "EOIR"], "fuel_kg": 999.0},
    ), CATALOG)
    assert problems == []
    male = CATALOG["MALE"]
    first, second = read.uavs
    assert first.document == {"id": "u1", "type": "MALE", **male.fields()}
    assert first.base == "b1" and first.group == 0 and first.given == frozenset()
    assert second.document["fuel_kg"] == 999.0
    assert second.document["sensors"] == [
        {"type": "MPR", "fuel_kg_h": 9.0, "cost_per_h": 150.0},
        {"type": "EOIR", "fuel_kg_h": 2.5, "cost_per_h": 40.0},
    ]
    assert second.given == frozenset({"sensors", "fuel_kg"})


def test_full_figures_for_a_type_outside_the_catalog() -> None:
    """A type the catalog lacks is given in full, as in the mission format."""
    figures = {**CATALOG["URAV"].fields(), "max_altitude_ft": 9000.0}
    read, problems = fleet_from_dict(fleet({"type": "Quadcopter", "base": "b1", **figures}), CATALOG)
    assert problems == []
    assert read.uavs[0].document == {"id": "u1", "type": "Quadcopter", **figures}


def test_counts_ids_and_generated_ids() -> None:
    """`count` makes that many UAVs; `ids` names them; UAVs without ids get u1, u2, ... in
    fleet order, skipping ids already given."""
    read, problems = fleet_from_dict(fleet(
        {"type": "HALE", "base": "b1", "count": 2},
        {"type": "URAV", "base": "b2", "ids": ["u2", "scout"]},
        {"type": "MALE", "base": "b1"},
    ), CATALOG)
    assert problems == []
    assert [(u.document["id"], u.document["type"], u.base) for u in read.uavs] == [
        ("u1", "HALE", "b1"), ("u3", "HALE", "b1"), ("u2", "URAV", "b2"), ("scout", "URAV", "b2"), ("u4", "MALE", "b1")
    ]
    assert read.bases == ((0, "b1"), (1, "b2"), (2, "b1"))


def test_problems_are_located_in_the_fleet_file() -> None:
    """Each problem of the fleet's own is at its JSON path: a schema failure, a count that the
    ids contradict, an id used twice, a sensor the catalog type lacks, a named sensor on a type
    outside the catalog, and the figures such a type is missing."""
    _, problems = fleet_from_dict(fleet(
        {"type": "MALE", "base": "b1", "count": 0},
        {"type": "MALE", "base": "b1", "count": 3, "ids": ["a", "b"]},
        {"type": "HALE", "base": "b1", "ids": ["x"], "colour": "red"},
        {"type": "URAV", "base": "b1", "ids": ["x"]},
        {"type": "URAV", "base": "b1", "sensors": ["SAR"]},
        {"type": "Quad", "base": "b1", "sensors": ["EOIR"], "fuel_kg": 10},
    ), CATALOG)
    assert [str(p) for p in problems] == [
        "uavs[0].count: must be at least 1, got 0",
        "uavs[2].colour: unknown key",
        "uavs[1].ids: 2 ids for a count of 3",
        "uavs[4].sensors[0]: type 'URAV' carries no sensor 'SAR' in the catalog (EOIR, MPR); give {type, fuel_kg_h, "
        "cost_per_h} to add one",
        "uavs[5]: type 'Quad' is not in the catalog (HALE, MALE, UCAV, URAV): give its full figures (missing: cost_per_h, "
        "max_flight_time_h, range_nm, max_altitude_ft, profiles)",
        "uavs[5].sensors[0]: sensor 'EOIR' is named, but type 'Quad' is not in the catalog: give {type, fuel_kg_h, cost_per_h}",
        "uavs[3].ids: duplicate UAV id 'x' (also uavs[2])",
    ]


def test_unreadable_and_malformed_fleet_files(tmp_path: Path) -> None:
    """A missing file and a file without `format` or `uavs` are problems, not exceptions."""
    _, missing = load_fleet(tmp_path / "absent.json", CATALOG)
    assert [str(p) for p in missing] == ["cannot read the file: no such file"]
    (tmp_path / "f.json").write_text('{"uavs": []}')
    _, problems = load_fleet(tmp_path / "f.json", CATALOG)
    assert [str(p) for p in problems] == ["missing required key 'format'", "uavs: too few items: expected at least 1, got 0"]


def test_fleet_to_dict_names_catalog_types_and_groups_alike_uavs() -> None:
    """A mission's UAVs of catalog figures are written as their type and sensor names only;
    consecutive UAVs alike but for their ids form one group; a UAV whose figures differ keeps
    only the differing ones; a type outside the catalog is written in full."""
    mission = load_mission(TINY)
    male = CATALOG["MALE"]
    base = mission.uavs[0].base
    catalog_uav = replace(mission.uavs[0], id="m1", type="MALE", fuel_kg=male.fuel_kg, cost_per_h=male.cost_per_h,
                          max_flight_time_h=male.max_flight_time_h, range_nm=male.range_nm,
                          max_altitude_ft=male.max_altitude_ft, sensors=male.sensors[:2], profiles=male.profiles)
    uavs = (catalog_uav, replace(catalog_uav, id="m2"), replace(catalog_uav, id="m3", fuel_kg=100.0, sensors=male.sensors),
            replace(catalog_uav, id="q1", type="Quad"))
    document = fleet_to_dict(replace(mission, uavs=uavs), CATALOG, {base: "b1"})
    assert document["uavs"] == [
        {"type": "MALE", "base": "b1", "sensors": ["EOIR", "SAR"], "count": 2, "ids": ["m1", "m2"]},
        {"type": "MALE", "base": "b1", "fuel_kg": 100.0, "count": 1, "ids": ["m3"]},
        {"type": "Quad", "base": "b1", **UavSpec.of(uavs[3]).fields(), "count": 1, "ids": ["q1"]},
    ]
    read, problems = fleet_from_dict(document, CATALOG)
    assert problems == []
    assert [u.document for u in read.uavs] == [
        {k: v for k, v in UavSpec.of(u).fields().items()} | {"id": u.id, "type": u.type} for u in uavs
    ]
