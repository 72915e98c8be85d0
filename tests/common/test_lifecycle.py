"""Signals to a stop event (common/lifecycle.py)."""
from __future__ import annotations

import os
import signal
import threading

import pytest

from common.lifecycle import stop_on_signals


def test_a_signal_sets_the_event_a_second_one_exits_and_handlers_are_restored() -> None:
    """SIGTERM inside the block sets the event (a clean stop); a second one raises SystemExit
    with 128 + the signal number; the previous handler is back afterwards."""
    before = signal.getsignal(signal.SIGTERM)
    stop = threading.Event()
    with pytest.raises(SystemExit) as exit_info:
        with stop_on_signals(stop):
            os.kill(os.getpid(), signal.SIGTERM)
            assert stop.wait(5.0)
            os.kill(os.getpid(), signal.SIGTERM)
    assert exit_info.value.code == 128 + signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) == before


def test_outside_the_main_thread_it_does_nothing() -> None:
    """Handlers can only be set in the main thread: elsewhere the block runs unchanged."""
    stop = threading.Event()
    errors: list[BaseException] = []

    def body() -> None:
        try:
            with stop_on_signals(stop):
                pass
        except BaseException as error:  # noqa: BLE001 - reported below
            errors.append(error)

    thread = threading.Thread(target=body)
    thread.start()
    thread.join(5.0)
    assert not errors and not stop.is_set()
