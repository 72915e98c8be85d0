"""TLS with mutual authentication (issue 6, item 4), on loopback with the real
deploy/tls-*.json5 configs: only their endpoints and certificate paths are replaced. A
throw-away CA and certificates are made with openssl in a temporary directory."""
from __future__ import annotations

import json
import queue
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from common.bus.keys import RunKeys
from common.bus.zenoh_config import peer
from tls_certs import Certificate, CertificateAuthority, have_openssl
from waiting import wait_for

zenoh = pytest.importorskip("zenoh")

pytestmark = [pytest.mark.slow, pytest.mark.skipif(not have_openssl(), reason="needs the openssl command")]

DEPLOY = Path(__file__).resolve().parents[1] / "deploy"


def tls_deploy_config(name: str, *, listen: list[str], connect: list[str], ca: Path, cert: Certificate) -> "zenoh.Config":
    """deploy/<name> with the test's endpoints and certificate files put in (every other key,
    the ACL included, as shipped)."""
    config = zenoh.Config.from_json5((DEPLOY / name).read_text())
    config.insert_json5("listen/endpoints", json.dumps(listen))
    config.insert_json5("connect/endpoints", json.dumps(connect))
    tls = "transport/link/tls/"
    config.insert_json5(tls + "root_ca_certificate", json.dumps(str(ca)))
    config.insert_json5(tls + "listen_certificate", json.dumps(str(cert.cert)))
    config.insert_json5(tls + "listen_private_key", json.dumps(str(cert.key)))
    if name == "tls-island.json5":
        config.insert_json5(tls + "connect_certificate", json.dumps(str(cert.cert)))
        config.insert_json5(tls + "connect_private_key", json.dumps(str(cert.key)))
    return config


def peers_of(session: "zenoh.Session") -> set[str]:
    return {str(z) for z in session.info.peers_zid()}


def collect(inbox: "queue.Queue[tuple[str, bytes]]", until: Callable[[list[tuple[str, bytes]]], bool], timeout_s: float,
            action: Callable[[], None] = lambda: None) -> list[tuple[str, bytes]]:
    """Do `action` (e.g. put again) and gather what arrives until `until(got)` or the timeout."""
    got: list[tuple[str, bytes]] = []
    deadline = time.monotonic() + timeout_s
    while not until(got) and time.monotonic() < deadline:
        action()
        try:
            while True:
                got.append(inbox.get(timeout=0.2))
        except queue.Empty:
            pass
    return got


@pytest.fixture
def sessions() -> Iterator[list["zenoh.Session"]]:
    opened: list[zenoh.Session] = []
    yield opened
    for session in reversed(opened):
        session.close()


def test_mutual_tls_lets_in_only_certificates_of_the_run_ca(tmp_path: Path, free_port_factory: Callable[[], int],
                                                          run_id: str, sessions: list["zenoh.Session"]) -> None:
    """With deploy/tls-*.json5: an island whose certificate the run's CA signed gets a link to
    the coordinator and its fronts arrive; a peer with no client certificate, and one whose
    certificate another CA signed (though it trusts the coordinator), get no link and none of
    their puts arrive. The ACL matches certificate CNs: the island's puts on the mission and
    control keys are refused, the coordinator's control messages reach the island."""
    ca = CertificateAuthority.create(tmp_path / "ca")
    coordinator_cert = ca.issue(tmp_path / "ca", "coordinator")
    island_cert = ca.issue(tmp_path / "ca", "island")
    rogue_ca = CertificateAuthority.create(tmp_path / "rogue", "rogue-ca")
    rogue_cert = rogue_ca.issue(tmp_path / "rogue", "island")  # the right CN, the wrong CA
    coordinator_at = f"tls/127.0.0.1:{free_port_factory()}"
    keys = RunKeys(run_id)

    coordinator = zenoh.open(tls_deploy_config("tls-coordinator.json5", listen=[coordinator_at], connect=[],
                                               ca=ca.cert, cert=coordinator_cert))
    sessions.append(coordinator)
    arrived: queue.Queue[tuple[str, bytes]] = queue.Queue()
    coordinator.declare_subscriber(f"{keys.root}/**", lambda s: arrived.put((str(s.key_expr), s.payload.to_bytes())))

    # No client certificate at all: trusts the CA (so the server is fine), but cannot present one.
    bare = zenoh.Config.from_json5(peer(connect=(coordinator_at,)))
    bare.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(str(ca.cert)))
    no_certificate = zenoh.open(bare)
    sessions.append(no_certificate)
    # A certificate with CN "island" from another CA, trusting the coordinator's CA.
    other_ca = zenoh.open(tls_deploy_config("tls-island.json5", listen=[], connect=[coordinator_at], ca=ca.cert,
                                            cert=rogue_cert))
    sessions.append(other_ca)

    island = zenoh.open(tls_deploy_config("tls-island.json5", listen=[], connect=[coordinator_at], ca=ca.cert,
                                          cert=island_cert))
    sessions.append(island)
    assert wait_for(lambda: str(island.zid()) in peers_of(coordinator), 10.0), "the island with a CA certificate was refused"
    at_island: queue.Queue[tuple[str, bytes]] = queue.Queue()
    island.declare_subscriber(f"{keys.root}/**", lambda s: at_island.put((str(s.key_expr), s.payload.to_bytes())))

    # The island's front arrives (again until it does: the subscription propagates first).
    got = collect(arrived, lambda g: (keys.front("isl"), b"real") in g, 10.0,
                  lambda: island.put(keys.front("isl"), b"real"))
    assert (keys.front("isl"), b"real") in got, "the island's put never arrived"

    # The intruders: no link either way, and for a while of putting nothing of theirs arrives.
    for intruder in (no_certificate, other_ca):
        assert str(intruder.zid()) not in peers_of(coordinator)
        assert not peers_of(intruder), "an intruder got a link"

    def intrude() -> None:
        for intruder in (no_certificate, other_ca):
            intruder.put(keys.front("isl"), b"intruder")
            intruder.put(keys.ctl_stop, b"intruder")
        island.put(keys.front("isl"), b"heartbeat")

    got = collect(arrived, lambda g: False, 2.0, intrude)
    assert (keys.front("isl"), b"heartbeat") in got, "the island's link went away"
    assert not [k for k, payload in got if payload == b"intruder"], "an intruder's put arrived"
    for intruder in (no_certificate, other_ca):
        assert str(intruder.zid()) not in peers_of(coordinator) and not peers_of(intruder)

    # ACL on certificate CN "island": denied puts first, then an allowed one on the same link.
    denied = {keys.mission, keys.ctl_stop, keys.ctl_topology}
    for key in denied:
        island.put(key, b"fake")
    got = collect(arrived, lambda g: (keys.front("isl"), b"after") in g, 10.0,
                  lambda: island.put(keys.front("isl"), b"after"))
    assert (keys.front("isl"), b"after") in got
    assert not {k for k, _ in got} & denied, "the ACL let an island put on the mission or control keys"
    # The coordinator (CN "coordinator") may: its control message reaches the island.
    got = collect(at_island, lambda g: any(k == keys.ctl_topology for k, _ in g), 10.0,
                  lambda: coordinator.put(keys.ctl_topology, b"topology"))
    assert any(k == keys.ctl_topology for k, _ in got), "the coordinator's control message did not reach the island"
