"""Key expressions: every key sits under `wrnsga/<run>/`, ids cannot inject wildcards."""
from __future__ import annotations

import pytest

from common.bus.keys import ANY_RUN_COORDINATORS, RunKeys, check_id, is_valid_id, new_island_id, new_run_id, run_of_key


def test_keys_of_a_run() -> None:
    keys = RunKeys("r1")
    assert keys.mission == "wrnsga/r1/mission"
    assert keys.migrants("b", "a") == "wrnsga/r1/migrants/b/a"
    assert keys.migrants_inbox("b") == "wrnsga/r1/migrants/b/*"
    assert keys.front("a") == "wrnsga/r1/front/a"
    assert keys.fronts == "wrnsga/r1/front/*"
    assert keys.ctl_stop == "wrnsga/r1/ctl/stop" and keys.ctl_topology == "wrnsga/r1/ctl/topology"
    assert keys.alive_coordinator == "wrnsga/r1/alive/coordinator"
    assert keys.alive_island("a") == "wrnsga/r1/alive/island/a"
    assert ANY_RUN_COORDINATORS == "wrnsga/*/alive/coordinator"


def test_parsing_keys_back() -> None:
    keys = RunKeys("r1")
    assert keys.island_of_front("wrnsga/r1/front/i-3") == "i-3"
    assert keys.island_of_front("wrnsga/r2/front/i-3") is None
    assert keys.island_of_front("wrnsga/r1/front/i-3/x") is None
    assert keys.island_of_alive("wrnsga/r1/alive/island/i.4") == "i.4"
    assert keys.ends_of_migrants("wrnsga/r1/migrants/b/a") == ("b", "a")
    assert keys.ends_of_migrants("wrnsga/r1/migrants/b") is None
    assert run_of_key("wrnsga/r7/alive/coordinator") == "r7"
    assert run_of_key("other/r7") is None


@pytest.mark.parametrize("bad", ["", "a/b", "*", "a*", "$x", "-a", ".a", "a b", "x" * 65, "a?b", "a#b"])
def test_bad_ids_are_refused(bad: str) -> None:
    assert not is_valid_id(bad)
    with pytest.raises(ValueError):
        check_id(bad)
    with pytest.raises(ValueError):
        RunKeys(bad)


def test_generated_ids_are_valid_and_fresh() -> None:
    assert is_valid_id(new_run_id()) and new_run_id() != new_run_id()
    assert is_valid_id(new_island_id()) and new_island_id() != new_island_id()
