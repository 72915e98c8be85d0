"""Tests of `common.reports.kml`: the KML parsed back with fastkml and validated against the
OGC KML 2.2 and Google gx schemas that fastkml ships; tracks, task placemarks and no-fly zones
compared with the autopilot missions and the mission."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from datetime import datetime, timedelta, timezone
from pathlib import Path

import fastkml
import numpy as np
import pytest
from fastkml import kml as fastkml_kml
from lxml import etree

from common.files.mission_file import load_mission
from common.files.plan_file import plan_from_dict
from common.fitness.evaluator import Fitness
from common.reports.autopilot import ItemRole, UavMission, plan_missions
from common.reports.kml import KML_NS, kml_bytes, kml_document, kml_time, write_kml

ROOT = Path(__file__).resolve().parents[3]
START = datetime(2026, 5, 1, 8, 0, tzinfo=timezone.utc)
SCHEMA = Path(fastkml.__file__).parent / "schema" / "kml22gx.xsd"


def _schema_errors(payload: bytes) -> list[str]:
    """What the OGC KML 2.2 schema with Google's gx extension (kml22gx.xsd imports ogckml22.xsd)
    finds wrong in `payload`."""
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    if schema.validate(etree.fromstring(payload)):
        return []
    return [str(error) for error in schema.error_log]


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> tuple[Fitness, list[UavMission], Path]:
    mission = load_mission(ROOT / "tests" / "data" / "tiny.json")
    fitness = Fitness.of(mission)
    plan = json.loads((ROOT / "tests" / "data" / "tiny_plan.json").read_text())
    flights = plan_missions(fitness, plan_from_dict(mission, plan, "tiny_plan.json"), 0)
    path = write_kml(tmp_path_factory.mktemp("kml") / "plan.kml", mission, flights, "tiny: plan 0", START)
    return fitness, flights, path


def test_kml_time_by_hand():
    """3661.5 s after 08:00 UTC is 09:01:01.500 UTC; a start given in another zone (10:00 at
    +02:00) is the same instant."""
    assert kml_time(START, 3661.5) == "2026-05-01T09:01:01.500Z"
    assert kml_time(datetime(2026, 5, 1, 10, 0, tzinfo=timezone(timedelta(hours=2))), 3661.5) == "2026-05-01T09:01:01.500Z"


def test_kml_is_valid_against_the_schemas(exported):
    """The written file is valid KML 2.2 with the gx extension."""
    _, _, path = exported
    assert _schema_errors(path.read_bytes()) == []


def test_schema_check_rejects_misplaced_elements(exported):
    """The schema check bites: a TimeSpan moved after its Placemark's styleUrl is refused."""
    fitness, flights, _ = exported
    root = kml_document(fitness.mission, flights, "broken", START)
    span = next(root.iter(f"{{{KML_NS}}}TimeSpan"))
    placemark = next(p for p in root.iter(f"{{{KML_NS}}}Placemark") if span in list(p))
    placemark.remove(span)
    placemark.append(span)
    assert _schema_errors(kml_bytes(root))


def test_document_has_zones_tasks_and_a_folder_per_uav(exported):
    """fastkml reads one Document: folders "No-fly zones" (n1, its ring as drawn), "Tasks" (t1,
    t2, t3 with their zone types) and one per UAV, u1 and u2."""
    fitness, flights, path = exported
    document = fastkml_kml.KML.parse(str(path)).features[0]
    names = [f.name for f in document.features]
    assert names == ["No-fly zones", "Tasks", "u1", "u2"]
    (nfz,) = document.features[0].features
    assert nfz.name == "n1"
    ring = np.asarray(nfz.geometry.exterior.coords)
    assert np.allclose(ring, np.asarray(fitness.mission.no_fly_zones[0].ring), atol=1e-8)
    kinds = {p.name: type(p.geometry).__name__ for p in document.features[1].features}
    assert kinds == {"t1": "Point", "t2": "Polygon", "t3": "LineString"}


def test_tracks_are_the_missions_timed_paths(exported):
    """Each UAV's gx:Track (absolute altitudes) has a time and a position per row of its
    mission's track: mission time t at START + t, [lon, lat, alt m]; it starts at take-off and
    ends at landing, on the base."""
    _, flights, path = exported
    document = fastkml_kml.KML.parse(str(path)).features[0]
    for folder, flight in zip(document.features[2:], flights):
        track = folder.features[0].kml_geometry
        assert track.altitude_mode.value == "absolute"
        times = [(i.when.dt - START).total_seconds() for i in track.track_items]
        coords = np.array([i.coord.coords[0] for i in track.track_items])
        assert times == pytest.approx(list(flight.track[:, 0]), abs=1e-3)
        assert np.allclose(coords[:, :2], flight.track[:, 1:3], atol=1e-8)
        assert np.allclose(coords[:, 2], flight.track[:, 3], atol=0.005)
        assert times[0] == pytest.approx(flight.takeoff_s, abs=1e-3) and times[-1] == pytest.approx(flight.landing_s, abs=1e-3)
        assert np.allclose(coords[0, :2], coords[-1, :2])


def test_task_placemarks_span_the_tasks(exported):
    """Per UAV, one placemark per task it performs, timed from the task's first item to the end
    of its last: u1 performs t2 (1665.0-2565.0 s) and t3, u2 performs t1 and t2."""
    _, flights, path = exported
    document = fastkml_kml.KML.parse(str(path)).features[0]
    for folder, flight in zip(document.features[2:], flights):
        marks = folder.features[1:]
        performed = list(dict.fromkeys(it.task for it in flight.items
                                       if it.role in (ItemRole.TASK_PATH, ItemRole.TASK_LOITER)))
        assert [m.name for m in marks] == [f"{task} by {flight.uav}" for task in performed]
        for mark, task in zip(marks, performed):
            own = [it for it in flight.items if it.task == task and it.role in (ItemRole.TASK_PATH, ItemRole.TASK_LOITER)]
            assert (mark.times.begin.dt - START).total_seconds() == pytest.approx(own[0].start_s, abs=1e-3)
            assert (mark.times.end.dt - START).total_seconds() == pytest.approx(own[-1].end_s, abs=1e-3)
    u1_t2 = document.features[2].features[1]
    assert u1_t2.name == "t2 by u1"
    assert (u1_t2.times.begin.dt - START).total_seconds() == pytest.approx(1665.033, abs=1e-3)
    assert (u1_t2.times.end.dt - START).total_seconds() == pytest.approx(2565.033, abs=1e-3)


def test_written_file_is_indented_utf8_xml(exported):
    """The file starts with an XML declaration, parses with the standard library too, and its
    root is kml in the KML 2.2 namespace."""
    _, _, path = exported
    payload = path.read_bytes()
    assert payload.startswith(b"<?xml version='1.0' encoding='utf-8'?>")
    assert ET.fromstring(payload).tag == f"{{{KML_NS}}}kml"
