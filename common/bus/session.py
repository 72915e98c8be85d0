"""Zenoh sessions, opened in one place for the island and the coordinator, and the few Zenoh
names they use: nothing outside `common/bus` imports zenoh (tests/test_layering.py).

`open_session` builds the config (ours, or a whole config file's text with our endpoints set on
it) and turns on Zenoh's own log at the level of ours, so that what Zenoh's layer refuses (a TLS
handshake, a wrong password, an ACL) is seen, not silent (docs/ZENOH.md).
"""
from __future__ import annotations

import json
import logging
import threading

import zenoh
from zenoh import LivelinessToken, Publisher, Query, Sample, SampleKind, Session

from common.bus.wire import ENCODING
from common.bus.zenoh_config import ZenohSettings, config_json5

__all__ = [
    "BLOCK",
    "LivelinessToken",
    "Publisher",
    "Query",
    "Sample",
    "SampleKind",
    "Session",
    "message_encoding",
    "open_session",
    "session_config",
]

log = logging.getLogger(__name__)

#: Fronts, migrants and control are never dropped under load (Zenoh's default is DROP).
BLOCK = zenoh.CongestionControl.BLOCK

_ZENOH_LEVELS = ((logging.DEBUG, "debug"), (logging.INFO, "info"), (logging.WARNING, "warn"), (logging.ERROR, "error"))
_log_started = threading.Lock()
_log_on = False


def message_encoding() -> zenoh.Encoding:
    """The encoding every wire message is put with (msgpack; Zenoh has no constant for it)."""
    return zenoh.Encoding(ENCODING)


def session_config(settings: ZenohSettings, config_text: str | None = None) -> zenoh.Config:
    """Our config from `settings`, or a whole config file's JSON5 text (deploy/) with the
    endpoints of `settings`, where given, set on it."""
    if config_text is None:
        return zenoh.Config.from_json5(config_json5(settings))
    config = zenoh.Config.from_json5(config_text)
    if settings.listen:
        config.insert_json5("listen/endpoints", json.dumps(list(settings.listen)))
    if settings.connect:
        config.insert_json5("connect/endpoints", json.dumps(list(settings.connect)))
    return config


def open_session(settings: ZenohSettings, config_text: str | None = None) -> Session:
    """A session on `session_config(settings, config_text)`; use it with `with`."""
    _start_zenoh_log()
    return zenoh.open(session_config(settings, config_text))


def _start_zenoh_log() -> None:
    """Zenoh's own log (Rust, written to stdout by Zenoh) at our level, once per process;
    RUST_LOG, when set, decides instead."""
    global _log_on
    with _log_started:
        if _log_on:
            return
        ours = log.getEffectiveLevel()
        level = next((name for value, name in _ZENOH_LEVELS if ours <= value), "error")
        zenoh.init_log_from_env_or(level)
        _log_on = True
