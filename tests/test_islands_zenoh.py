"""The island model over real Zenoh sessions on 127.0.0.1 (random free ports, fresh run ids).

Every wait is on an event or a queue with a timeout; no fixed sleeps.
"""
from __future__ import annotations

import queue
import time
from collections.abc import Callable

import pytest

from common.keys import RunKeys
from common.wire import ENCODING, MigrantsMessage
from samples import DIMS, assert_same_plans, random_plans

zenoh = pytest.importorskip("zenoh")

pytestmark = pytest.mark.slow


def _wait_matching(publisher: object, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    done = queue.Queue()  # type: queue.Queue[bool]
    while time.monotonic() < deadline:
        if publisher.matching_status.matching:  # type: ignore[attr-defined]
            return True
        try:
            done.get(timeout=0.02)
        except queue.Empty:
            pass
    return False


def test_two_sessions_move_a_migrants_message(zenoh_session: Callable[..., object], free_port: int, run_id: str) -> None:
    """A MigrantsMessage put by one session arrives intact at a subscriber of another, over
    tcp/127.0.0.1 on a free port."""
    endpoint = f"tcp/127.0.0.1:{free_port}"
    keys = RunKeys(run_id)
    receiver = zenoh_session(listen=(endpoint,))
    sender = zenoh_session(connect=(endpoint,))
    inbox: queue.Queue[bytes] = queue.Queue()
    receiver.declare_subscriber(keys.migrants_inbox("b"), lambda sample: inbox.put(sample.payload.to_bytes()))  # type: ignore[attr-defined]
    publisher = sender.declare_publisher(  # type: ignore[attr-defined]
        keys.migrants("b", "a"), congestion_control=zenoh.CongestionControl.BLOCK, encoding=zenoh.Encoding(ENCODING)
    )
    assert _wait_matching(publisher, 10.0), "the subscriber never became visible to the publisher"
    plans = random_plans(5)
    publisher.put(MigrantsMessage(run_id, "a", "b", 3, plans).encode())
    got = MigrantsMessage.decode(inbox.get(timeout=10.0), run=run_id, dims=DIMS)
    assert (got.sender, got.to, got.generation) == ("a", "b", 3)
    assert_same_plans(plans, got.plans)
