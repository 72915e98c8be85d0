"""Security of a deployment (issue 6, item 4), on loopback with the real deploy/ configs:
user/password authentication and the access-control list that lets only the coordinator put
the mission and control messages. Credentials are made up in a temporary directory."""
from __future__ import annotations

import json
import queue
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from common.bus.keys import RunKeys
from common.bus.zenoh_config import peer

zenoh = pytest.importorskip("zenoh")

pytestmark = pytest.mark.slow

DEPLOY = Path(__file__).resolve().parents[1] / "deploy"


def deploy_config(name: str, *, listen: list[str], connect: list[str], user: str | None = None, password: str | None = None,
                  dictionary: Path | None = None) -> "zenoh.Config":
    """A deploy/ config with the test's endpoints and credentials put in."""
    config = zenoh.Config.from_json5((DEPLOY / name).read_text())
    config.insert_json5("listen/endpoints", json.dumps(listen))
    config.insert_json5("connect/endpoints", json.dumps(connect))
    if user is not None:
        config.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
    if password is not None:
        config.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    if dictionary is not None:
        config.insert_json5("transport/auth/usrpwd/dictionary_file", json.dumps(str(dictionary)))
    return config


def peers_of(session: "zenoh.Session") -> set[str]:
    return {str(z) for z in session.info.peers_zid()}


def wait_until(condition: "object", timeout_s: float) -> bool:
    tick = threading.Event()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():  # type: ignore[operator]
            return True
        tick.wait(0.05)
    return bool(condition())  # type: ignore[operator]


def delivered(sender: "zenoh.Session", inbox: "queue.Queue[str]", key: str, timeout_s: float = 10.0) -> bool:
    """Put on `key` until it shows in `inbox` (the receiver's subscriber has propagated)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        sender.put(key, b"probe")
        try:
            while True:
                if inbox.get(timeout=0.2) == key:
                    return True
        except queue.Empty:
            pass
    return False


@pytest.fixture
def sessions() -> Iterator[list["zenoh.Session"]]:
    opened: list[zenoh.Session] = []
    yield opened
    for session in reversed(opened):
        session.close()


def test_usrpwd_and_acl_let_in_only_who_belongs(tmp_path: Path, free_port_factory: "object", run_id: str,
                                               sessions: list["zenoh.Session"]) -> None:
    """With deploy/usrpwd-*.json5: a peer without credentials, or with a wrong password, gets
    no link to the coordinator and none of its puts arrive; an island with its credentials joins
    and its fronts arrive, but its puts on the mission and control keys are refused by the ACL,
    both at the coordinator and at a fellow island (which carries the same rule)."""
    dictionary = tmp_path / "credentials.txt"
    dictionary.write_text("coordinator:test-only-c0ord\nisland:test-only-1sland\n")
    coordinator_port, island_port = free_port_factory(), free_port_factory()  # type: ignore[operator]
    coordinator_at, island_at = f"tcp/127.0.0.1:{coordinator_port}", f"tcp/127.0.0.1:{island_port}"
    keys = RunKeys(run_id)
    coordinator = zenoh.open(deploy_config("usrpwd-coordinator.json5", listen=[coordinator_at], connect=[],
                                           password="test-only-c0ord", dictionary=dictionary))
    sessions.append(coordinator)
    arrived: queue.Queue[str] = queue.Queue()
    coordinator.declare_subscriber(f"{keys.root}/**", lambda s: arrived.put(str(s.key_expr)))

    # Strangers: no credentials at all, and the island's user with a wrong password.
    stranger = zenoh.open(zenoh.Config.from_json5(peer(connect=(coordinator_at,))))
    sessions.append(stranger)
    impostor = zenoh.open(deploy_config("usrpwd-island.json5", listen=[], connect=[coordinator_at],
                                        password="wrong", dictionary=dictionary))
    sessions.append(impostor)

    # The real island, listening for its fellow islands too.
    island = zenoh.open(deploy_config("usrpwd-island.json5", listen=[island_at], connect=[coordinator_at],
                                      password="test-only-1sland", dictionary=dictionary))
    sessions.append(island)
    assert wait_until(lambda: str(island.zid()) in peers_of(coordinator), 10.0), "the island with credentials was refused"
    fellow = zenoh.open(deploy_config("usrpwd-island.json5", listen=[], connect=[island_at],
                                      password="test-only-1sland", dictionary=dictionary))
    sessions.append(fellow)
    at_island: queue.Queue[str] = queue.Queue()
    island.declare_subscriber(f"{keys.root}/**", lambda s: at_island.put(str(s.key_expr)))
    assert wait_until(lambda: str(fellow.zid()) in peers_of(island), 10.0), "a fellow island was refused"

    assert str(stranger.zid()) not in peers_of(coordinator) and not peers_of(stranger)
    assert str(impostor.zid()) not in peers_of(coordinator) and not peers_of(impostor)
    for intruder in (stranger, impostor):
        intruder.put(keys.ctl_stop, b"stop!")
        intruder.put(keys.front("x"), b"front")

    # Denied puts first, then an allowed one on the same link: when the allowed one has
    # arrived, the denied ones would have arrived before it. (A session's own subscribers see
    # its own puts, so the fellow goes first.)
    for sender, inbox in ((fellow, at_island), (island, arrived)):
        publisher_keys = [keys.mission, keys.ctl_stop, keys.ctl_topology]
        assert wait_until(lambda: sender.declare_publisher(keys.front("probe")).matching_status.matching, 10.0)
        for key in publisher_keys:
            sender.put(key, b"fake")
        got: list[str] = []
        deadline = time.monotonic() + 10.0
        while keys.front("isl") not in got and time.monotonic() < deadline:
            sender.put(keys.front("isl"), b"a real front")  # again until it arrives
            try:
                while True:
                    got.append(inbox.get(timeout=0.3))
            except queue.Empty:
                pass
        assert keys.front("isl") in got, "an allowed put never arrived"
        assert not set(got) & set(publisher_keys), f"the ACL let through {set(got) & set(publisher_keys)}"
    # The coordinator itself may put control messages: the island receives them.
    coordinator.put(keys.ctl_topology, b"topology")
    deadline = time.monotonic() + 10.0
    seen: list[str] = []
    while keys.ctl_topology not in seen and time.monotonic() < deadline:
        try:
            seen.append(at_island.get(timeout=0.5))
        except queue.Empty:
            pass
    assert keys.ctl_topology in seen, "the coordinator's control message did not reach the island"
