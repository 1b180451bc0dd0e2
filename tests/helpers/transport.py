"""A transport for the links in process: it keeps what was sent, and to whom."""

from __future__ import annotations


class Recorder:
    """A socket stand-in with sendto and close (what SimLink's and GcsLink's `sock` take)."""

    def __init__(self) -> None:
        self.sent: list[tuple[bytes, tuple]] = []

    def sendto(self, data: bytes, addr: tuple) -> int:
        self.sent.append((data, addr))
        return len(data)

    def close(self) -> None:
        pass
