"""Network namespaces of a test's own, joined by veth pairs (tests/test_network_split.py).

A hub namespace `<tag>-c` (the coordinator) and one namespace per spoke (`<tag>-<name>`, an
island), each spoke joined to the hub by its own veth pair on its own private /30. The
addresses exist only inside these namespaces: no route to anywhere else, no bridge to the host,
no default route; the veth ends are created inside the namespaces and never exist in the
host's. `close()` deletes the namespaces (and with them the veth pairs)."""
from __future__ import annotations

import os
import secrets
import subprocess
from dataclasses import dataclass, field

__all__ = ["NetnsStar", "Spoke", "netns_usable"]


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], check=check, capture_output=True, text=True, timeout=15)


def netns_usable() -> str | None:
    """None when this machine can run the test (root, `ip netns` works), else why not."""
    if os.geteuid() != 0:
        return "needs root"
    name = f"wrn-{secrets.token_hex(4)}-probe"
    try:
        made = _ip("netns", "add", name, check=False)
    except (OSError, subprocess.SubprocessError) as error:
        return f"no ip netns: {error}"
    if made.returncode != 0:
        return f"ip netns add failed: {made.stderr.strip()}"
    _ip("netns", "delete", name, check=False)
    return None


@dataclass(frozen=True)
class Spoke:
    ns: str
    hub_dev: str
    dev: str
    hub_addr: str  # the hub's address on this link
    addr: str  # the spoke's address


@dataclass
class NetnsStar:
    tag: str = field(default_factory=lambda: f"wrn-{secrets.token_hex(3)}")
    spokes: dict[str, Spoke] = field(default_factory=dict)
    created: list[str] = field(default_factory=list)
    _octet: int = field(default_factory=lambda: secrets.randbelow(200) + 20)

    @property
    def hub(self) -> str:
        return f"{self.tag}-c"

    def exec_prefix(self, ns: str) -> list[str]:
        return ["ip", "netns", "exec", ns]

    def _add_ns(self, ns: str) -> None:
        _ip("netns", "add", ns)
        self.created.append(ns)
        _ip("-n", ns, "link", "set", "lo", "up")

    def open(self, *names: str) -> "NetnsStar":
        self._add_ns(self.hub)
        compact = self.tag.replace("-", "")  # interface names: at most 15 characters
        for k, name in enumerate(names):
            spoke = Spoke(ns=f"{self.tag}-{name}", hub_dev=f"{compact}h{k}", dev=f"{compact}s{k}",
                          hub_addr=f"10.254.{self._octet}.{4 * k + 1}", addr=f"10.254.{self._octet}.{4 * k + 2}")
            self._add_ns(spoke.ns)
            _ip("-n", self.hub, "link", "add", spoke.hub_dev, "type", "veth", "peer", "name", spoke.dev, "netns", spoke.ns)
            for ns, dev, addr in ((self.hub, spoke.hub_dev, spoke.hub_addr), (spoke.ns, spoke.dev, spoke.addr)):
                _ip("-n", ns, "addr", "add", f"{addr}/30", "dev", dev)
                _ip("-n", ns, "link", "set", dev, "up")
            self.spokes[name] = spoke
        return self

    def set_link(self, name: str, up: bool) -> None:
        """Cut (or restore) a spoke's link, from inside the spoke's namespace."""
        spoke = self.spokes[name]
        _ip("-n", spoke.ns, "link", "set", spoke.dev, "up" if up else "down")

    def close(self) -> None:
        while self.created:
            _ip("netns", "delete", self.created.pop(), check=False)
