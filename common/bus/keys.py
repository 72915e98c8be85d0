"""Zenoh key expressions of a run, all built here (docs/PROTOCOL.md lists them).

Every key lives under the run's namespace `wrnsga/<run>/`, so two runs on one Zenoh network
never see each other's traffic. Run and island ids are restricted to `[A-Za-z0-9_.-]` (no key
expression wildcards, no `/`), and checked on the way in.
"""
from __future__ import annotations

import os
import re
import secrets
import socket
from dataclasses import dataclass

__all__ = [
    "NAMESPACE",
    "ANY_RUN_COORDINATORS",
    "ANY_RUN_MISSIONS",
    "RunKeys",
    "check_id",
    "is_valid_id",
    "new_run_id",
    "new_island_id",
    "run_of_key",
]

NAMESPACE = "wrnsga"
_ID_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")

#: Liveliness pattern matching the coordinator of any run (to find the one run on a network).
ANY_RUN_COORDINATORS = f"{NAMESPACE}/*/alive/coordinator"
#: The mission queryables of every run.
ANY_RUN_MISSIONS = f"{NAMESPACE}/*/mission"


def is_valid_id(text: str) -> bool:
    """Whether `text` may be a run or island id: 1-64 of `[A-Za-z0-9_.-]`, not starting with `.`,
    `_` or `-`."""
    return isinstance(text, str) and _ID_PATTERN.fullmatch(text) is not None


def check_id(text: str, what: str = "id") -> str:
    """`text` if it is a valid id (see `is_valid_id`), else ValueError saying what was wrong."""
    if not is_valid_id(text):
        raise ValueError(f"{what} must be 1-64 characters of [A-Za-z0-9_.-] starting with a letter or digit; got {text!r}")
    return text


def new_run_id() -> str:
    """A fresh random run id, e.g. `r3f9a1c2e`."""
    return "r" + secrets.token_hex(4)


def new_island_id() -> str:
    """A fresh island id from the host name, the process id and a random suffix."""
    host = re.sub(r"[^A-Za-z0-9_.-]", "-", socket.gethostname())[:24].strip(".-_") or "host"
    return f"{host}-{os.getpid()}-{secrets.token_hex(2)}"


def run_of_key(key: str) -> str | None:
    """The run id of a key under `wrnsga/<run>/...`, or None if the key is not one of ours."""
    parts = str(key).split("/")
    if len(parts) >= 2 and parts[0] == NAMESPACE and is_valid_id(parts[1]):
        return parts[1]
    return None


@dataclass(frozen=True, slots=True)
class RunKeys:
    """The key expressions of one run.

    mission                      queryable + publication of the mission (coordinator)
    migrants/<to>/<from>         elite plans from island <from> to island <to>
    front/<island>               an island's non-dominated set and progress (heartbeat)
    ctl/stop, ctl/topology       the coordinator's word to every island
    ctl/epoch                    the coordinator's word on a sync run's epochs
    alive/coordinator            the coordinator's liveliness token
    alive/island/<island>        an island's liveliness token
    """

    run: str

    def __post_init__(self) -> None:
        check_id(self.run, "run id")

    @property
    def root(self) -> str:
        return f"{NAMESPACE}/{self.run}"

    @property
    def everything(self) -> str:
        return f"{self.root}/**"

    @property
    def mission(self) -> str:
        return f"{self.root}/mission"

    def migrants(self, to: str, sender: str) -> str:
        return f"{self.root}/migrants/{check_id(to, 'island id')}/{check_id(sender, 'island id')}"

    def migrants_inbox(self, island: str) -> str:
        """Every migrant addressed to `island`, from any sender."""
        return f"{self.root}/migrants/{check_id(island, 'island id')}/*"

    @property
    def migrants_all(self) -> str:
        return f"{self.root}/migrants/*/*"

    def front(self, island: str) -> str:
        return f"{self.root}/front/{check_id(island, 'island id')}"

    @property
    def fronts(self) -> str:
        return f"{self.root}/front/*"

    @property
    def ctl_stop(self) -> str:
        return f"{self.root}/ctl/stop"

    @property
    def ctl_topology(self) -> str:
        return f"{self.root}/ctl/topology"

    @property
    def ctl_epoch(self) -> str:
        return f"{self.root}/ctl/epoch"

    @property
    def ctl_all(self) -> str:
        return f"{self.root}/ctl/*"

    @property
    def alive_coordinator(self) -> str:
        return f"{self.root}/alive/coordinator"

    def alive_island(self, island: str) -> str:
        return f"{self.root}/alive/island/{check_id(island, 'island id')}"

    @property
    def alive_islands(self) -> str:
        return f"{self.root}/alive/island/*"

    def _tail(self, key: str, prefix: str, n_parts: int) -> list[str] | None:
        text = str(key)
        head = f"{self.root}/{prefix}/"
        if not text.startswith(head):
            return None
        parts = text[len(head):].split("/")
        if len(parts) != n_parts or not all(is_valid_id(p) for p in parts):
            return None
        return parts

    def island_of_front(self, key: str) -> str | None:
        """`<island>` of `front/<island>`, or None if `key` is not such a key."""
        parts = self._tail(key, "front", 1)
        return parts[0] if parts else None

    def island_of_alive(self, key: str) -> str | None:
        """`<island>` of `alive/island/<island>`, or None."""
        parts = self._tail(key, "alive/island", 1)
        return parts[0] if parts else None

    def ends_of_migrants(self, key: str) -> tuple[str, str] | None:
        """(`<to>`, `<from>`) of `migrants/<to>/<from>`, or None."""
        parts = self._tail(key, "migrants", 2)
        return (parts[0], parts[1]) if parts else None
