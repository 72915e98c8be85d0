"""A TCP relay on loopback that a test can cut like a pulled cable (tests/test_network_split.py).

`Relay(target_port)` listens on 127.0.0.1 (a free port) and forwards every connection to
127.0.0.1:`target_port`, both ways. `cut()` stops moving bytes and accepting connections without
closing anything: the two ends see silence, not a reset, so they find out the way they would on
a real split (their Zenoh link lease runs out), and a reconnect attempt opens a TCP connection
that never answers. `restore()` moves bytes again: what was queued in the meantime arrives late,
as retransmitted segments would, and connections that an end closed during the cut are closed
on the other side too. `delay_s` holds every chunk (and every close) that long before passing
it on, in order: a slow link, such as one between sites. Nothing here uses an address other
than 127.0.0.1.
"""
from __future__ import annotations

import heapq
import itertools
import selectors
import socket
import threading
import time

__all__ = ["Relay"]

_CHUNK = 1 << 16
_TICK_S = 0.02


class Relay:
    def __init__(self, target_port: int, delay_s: float = 0.0) -> None:
        self.target_port = target_port
        self.delay_s = delay_s
        # (due, sequence, source, data): data b"" closes the pair. The sequence keeps the order.
        self._due: list[tuple[float, int, socket.socket, bytes]] = []
        self._sequence = itertools.count()
        self._listener = socket.create_server(("127.0.0.1", 0), backlog=64)
        self._listener.setblocking(False)
        self.port = int(self._listener.getsockname()[1])
        self._selector = selectors.DefaultSelector()
        self._selector.register(self._listener, selectors.EVENT_READ, None)
        self._peer: dict[socket.socket, socket.socket] = {}
        self._flowing = threading.Event()
        self._flowing.set()
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"relay-{self.port}", daemon=True)
        self._thread.start()

    @property
    def endpoint(self) -> str:
        """The Zenoh endpoint to connect to instead of the target."""
        return f"tcp/127.0.0.1:{self.port}"

    def cut(self) -> None:
        self._flowing.clear()

    def restore(self) -> None:
        self._flowing.set()

    def close(self) -> None:
        self._closing.set()
        self._flowing.set()
        self._thread.join(5.0)
        for sock in [self._listener, *self._peer]:
            sock.close()
        self._selector.close()

    def _run(self) -> None:
        while not self._closing.is_set():
            if not self._flowing.wait(_TICK_S):
                continue
            wait_s = _TICK_S if not self._due else min(_TICK_S, max(0.0, self._due[0][0] - time.monotonic()))
            for key, _ in self._selector.select(wait_s):
                if not self._flowing.is_set():
                    break  # cut while handling this batch: leave the rest in the kernel's buffers
                if key.fileobj is self._listener:
                    self._accept()
                else:
                    self._receive(key.fileobj)  # type: ignore[arg-type]
            while self._due and self._due[0][0] <= time.monotonic() and self._flowing.is_set():
                _, _, source, data = heapq.heappop(self._due)
                self._send(source, data)

    def _accept(self) -> None:
        try:
            client, _ = self._listener.accept()
        except BlockingIOError:
            return
        try:
            upstream = socket.create_connection(("127.0.0.1", self.target_port), timeout=2.0)
        except OSError:
            client.close()  # the target is down: the connecting end sees its attempt fail
            return
        for sock in (client, upstream):
            sock.setblocking(True)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._peer[client], self._peer[upstream] = upstream, client
        for sock in (client, upstream):
            self._selector.register(sock, selectors.EVENT_READ, None)

    def _receive(self, source: socket.socket) -> None:
        if source not in self._peer:
            return
        try:
            data = source.recv(_CHUNK)
        except OSError:
            data = b""
        if not data:
            self._selector.unregister(source)  # nothing more to read; the close follows the data
        if self.delay_s > 0:
            heapq.heappush(self._due, (time.monotonic() + self.delay_s, next(self._sequence), source, data))
        else:
            self._send(source, data)

    def _send(self, source: socket.socket, data: bytes) -> None:
        destination = self._peer.get(source)
        if destination is None:
            return  # the pair was closed meanwhile
        if data:
            try:
                destination.sendall(data)
                return
            except OSError:
                pass
        self._drop(source, destination)

    def _drop(self, *socks: socket.socket) -> None:
        for sock in socks:
            if self._peer.pop(sock, None) is not None and sock in self._selector.get_map():
                self._selector.unregister(sock)
            sock.close()
