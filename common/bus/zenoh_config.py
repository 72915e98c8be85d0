"""Zenoh configurations of the island model as JSON5 text, built in one place (docs/ZENOH.md).

Pure text: nothing here imports zenoh. A process turns the text into a session with
`zenoh.Config.from_json5(text)`. The defaults follow docs/ZENOH.md: multicast scouting off (explicit
endpoints only), gossip on (so peers that listen form a mesh), a 2 s link lease so a frozen
island is noticed in about 2 s, implicit shared memory off (it once dropped queries under load),
and the admin space readable (to read back the port of a `tcp/...:0` listener).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, replace
from enum import Enum

__all__ = ["Mode", "ZenohSettings", "config_json5", "peer", "client", "router", "endpoint_host", "is_loopback_endpoint"]


class Mode(str, Enum):
    PEER = "peer"
    CLIENT = "client"
    ROUTER = "router"


@dataclass(frozen=True, slots=True)
class ZenohSettings:
    """What varies between the configs of the coordinator, the islands and a router.

    listen / connect: Zenoh endpoints (`tcp/127.0.0.1:0`, `tls/host:7447`, `unixsock-stream/...`).
    lease_ms: link lease; a peer that stops answering is declared gone after it (docs/ZENOH.md: set it
    on the island, since the holder's lease is what counts).
    """

    mode: Mode = Mode.PEER
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    multicast_scouting: bool = False
    gossip: bool = True
    lease_ms: int = 2000
    keep_alive: int = 4
    shared_memory: bool = False
    adminspace: bool = True
    #: A client gives up at once when its endpoint is down, a peer keeps retrying (docs/ZENOH.md).
    exit_on_connect_failure: bool = False

    def with_endpoints(self, listen: tuple[str, ...] | None = None, connect: tuple[str, ...] | None = None) -> "ZenohSettings":
        return replace(
            self,
            listen=self.listen if listen is None else tuple(listen),
            connect=self.connect if connect is None else tuple(connect),
        )


def config_json5(settings: ZenohSettings) -> str:
    """The whole config as JSON5 text (JSON is JSON5)."""
    config: dict[str, object] = {
        "mode": settings.mode.value,
        "connect": {"endpoints": list(settings.connect)},
        "listen": {"endpoints": list(settings.listen)},
        "scouting": {
            "multicast": {"enabled": settings.multicast_scouting},
            "gossip": {"enabled": settings.gossip},
        },
        "transport": {
            "link": {"tx": {"lease": settings.lease_ms, "keep_alive": settings.keep_alive}},
            "shared_memory": {"enabled": settings.shared_memory},
        },
        "adminspace": {"enabled": settings.adminspace, "permissions": {"read": settings.adminspace, "write": False}},
    }
    if settings.mode is not Mode.ROUTER:
        config["connect"]["exit_on_failure"] = settings.exit_on_connect_failure  # type: ignore[index]
    if settings.listen:
        config["listen"]["exit_on_failure"] = True  # type: ignore[index]
    return json.dumps(config, indent=2)


def peer(listen: tuple[str, ...] = (), connect: tuple[str, ...] = (), lease_ms: int = 2000) -> str:
    """A peer (coordinator or island in the default mesh)."""
    return config_json5(ZenohSettings(Mode.PEER, tuple(listen), tuple(connect), lease_ms=lease_ms))


def client(connect: tuple[str, ...], lease_ms: int = 2000) -> str:
    """A client of a router (islands in a star through a router)."""
    return config_json5(ZenohSettings(Mode.CLIENT, (), tuple(connect), lease_ms=lease_ms))


def router(listen: tuple[str, ...], connect: tuple[str, ...] = ()) -> str:
    """A router that clients (and other routers) connect to."""
    return config_json5(ZenohSettings(Mode.ROUTER, tuple(listen), tuple(connect)))


def endpoint_host(endpoint: str) -> str | None:
    """The host of `proto/host:port` (`tcp/10.0.0.1:7447` -> `10.0.0.1`, `[::1]` -> `::1`)."""
    _, _, address = endpoint.partition("/")
    address = address.split("#", 1)[0].split("?", 1)[0]
    if address.startswith("["):
        return address[1:].split("]", 1)[0]
    host, sep, _ = address.rpartition(":")
    return host if sep else None


def is_loopback_endpoint(endpoint: str) -> bool:
    host = endpoint_host(endpoint)
    return host is not None and (host == "localhost" or host == "::1" or host.startswith("127."))
