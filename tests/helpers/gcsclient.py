"""A ground station's side of the GCS link, in process: send a datagram, let the link handle
it, and collect what it answered (development dialect, as the link speaks)."""

from __future__ import annotations

import socket

from pymavlink.dialects.v20 import development as mav

from autopilot.link.gcs_link import GcsLink


def replies(gcs: socket.socket, wait_s: float = 0.005) -> list:
    """Every message waiting on the ground station's socket (the link answers within its
    handler, so on loopback the answers are queued by the time this is called)."""
    out, parser = [], mav.MAVLink(None, 255, 190)
    gcs.settimeout(wait_s)
    while True:
        try:
            out += parser.parse_buffer(gcs.recv(65535)) or []
        except TimeoutError:
            return out


def exchange(lk: GcsLink, gcs: socket.socket, data: bytes) -> list:
    """Send data to the link as the GCS would, let it handle it, return what came back."""
    gcs.sendto(data, lk.address)
    got, addr = lk.sock.recvfrom(65535)
    lk.handle(got, addr)
    return replies(gcs)
