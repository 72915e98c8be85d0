"""Shared fixtures: a free TCP port on 127.0.0.1, a fresh run id, Zenoh sessions closed at teardown.

Zenoh tests use loopback only, multicast scouting off, explicit endpoints (docs/ZENOH.md, "Tests on
one machine"); sessions must be closed or the interpreter hangs at exit (docs/ZENOH.md pitfall 1).
"""
from __future__ import annotations

import socket
from collections.abc import Callable, Iterator

import pytest

from common.bus.keys import new_run_id


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture
def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    return _free_port()


@pytest.fixture
def free_port_factory() -> Callable[[], int]:
    """Call for as many free ports as a test needs."""
    return _free_port


@pytest.fixture
def run_id() -> str:
    """A fresh run id, so that tests never see each other's traffic."""
    return new_run_id()


@pytest.fixture
def zenoh_session() -> Iterator[Callable[..., object]]:
    """`open(listen=(...), connect=(...), mode="peer")` -> an open zenoh Session on loopback,
    closed when the test ends."""
    import zenoh

    from common.bus.zenoh_config import Mode, ZenohSettings, config_json5

    sessions: list[zenoh.Session] = []

    def open_session(listen: tuple[str, ...] = (), connect: tuple[str, ...] = (), mode: str = "peer") -> zenoh.Session:
        text = config_json5(ZenohSettings(Mode(mode), tuple(listen), tuple(connect)))
        session = zenoh.open(zenoh.Config.from_json5(text))
        sessions.append(session)
        return session

    yield open_session
    for session in reversed(sessions):
        session.close()
