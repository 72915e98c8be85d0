"""Process lifecycle shared by every long-running part: signals turn into a stop Event.

Not transport and not search, but island and coordinator processes both need it, and neither
may import the other (CONTRIBUTING.md, "Architecture").
"""
from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["stop_on_signals"]

log = logging.getLogger(__name__)


@contextmanager
def stop_on_signals(event: threading.Event) -> Iterator[None]:
    """SIGINT and SIGTERM set `event` (a clean stop after the current step); a second signal
    raises SystemExit so that `finally` blocks close the sessions (an open Zenoh session with
    callbacks would otherwise keep the interpreter from exiting). Outside the main thread, where
    signal handlers cannot be installed, it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, _frame: object) -> None:
        if event.is_set():
            raise SystemExit(128 + signum)
        log.warning("event=signal signal=%s action=stop", signal.Signals(signum).name)
        event.set()

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
