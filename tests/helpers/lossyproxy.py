"""A loopback UDP proxy that loses and repeats datagrams: between a ground station (which sends
to `port`) and the autopilot's GCS port. Each datagram, in each direction, is dropped with
probability `drop` and otherwise sent twice with probability `dup`, from a seeded generator."""

from __future__ import annotations

import contextlib
import random
import select
import socket
import threading


class LossyProxy:
    def __init__(self, target: tuple[str, int], drop: float = 0.2, dup: float = 0.05,
                 seed: int = 1) -> None:
        self.target, self.drop, self.dup = target, drop, dup
        self.rng = random.Random(seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.client: tuple[str, int] | None = None
        self.counts = {"in": 0, "dropped": 0, "duplicated": 0}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _pass(self, sock: socket.socket, data: bytes, to: tuple[str, int]) -> None:
        self.counts["in"] += 1
        r = self.rng.random()
        if r < self.drop:
            self.counts["dropped"] += 1
            return
        copies = 2 if r < self.drop + self.dup else 1
        self.counts["duplicated"] += copies - 1
        for _ in range(copies):
            with contextlib.suppress(OSError):
                sock.sendto(data, to)

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65535)
                except OSError:
                    continue
                if sock is self.front:
                    self.client = addr
                    self._pass(self.back, data, self.target)
                elif self.client is not None:
                    self._pass(self.front, data, self.client)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self.front.close()
        self.back.close()
