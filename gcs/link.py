"""Where a vehicle is, as --connect names it (a UDP or TCP socket, or a serial device), and
the pymavlink connection opened on it; nothing here speaks to the vehicle."""

from __future__ import annotations

import contextlib
import io
import os
import re
from dataclasses import dataclass

from pymavlink import mavutil

from gcs.errors import GcsError

LINKS = ("udpin:HOST:PORT", "udpout:HOST:PORT", "udp:HOST:PORT (as udpin)", "tcp:HOST:PORT",
         "tcpin:HOST:PORT", "a serial device: /dev/ttyUSB0 or COM3, optionally ,BAUD")
SCHEMES = ("udpin", "udpout", "udp", "tcp", "tcpin")
SERIAL_BAUD = 57600  # MAVProxy's default --baudrate (a telemetry radio's); USB ignores it
TCP_TRIES = 3  # a TCP vehicle refusing the connection is tried this often (pymavlink's)


@dataclass(frozen=True)
class Link:
    """Where a vehicle is, as --connect names it: a socket (`scheme` one of SCHEMES, with
    `host` and `port`) or a serial `device` at `baud`."""

    url: str
    scheme: str  # SCHEMES, or "serial"
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = SERIAL_BAUD


def parse_link(url: str) -> Link:
    """The link `url` names; GcsError (exit 2) naming LINKS for anything else. Nothing is
    opened."""
    def bad(why: str) -> GcsError:
        return GcsError(f"--connect {url!r}: {why}", 2)
    if url.startswith("/dev/") or re.fullmatch(r"(?i)COM\d+(,\d+)?", url):
        device, comma, baud = url.rpartition(",") if "," in url else (url, "", "")
        if comma and not (baud.isdigit() and 0 < int(baud) <= 10_000_000):
            raise bad("a serial device's BAUD is a whole number of bits per second")
        return Link(url, "serial", device=device, baud=int(baud) if comma else SERIAL_BAUD)
    scheme, _, rest = url.partition(":")
    if scheme not in SCHEMES:
        raise bad(f"not a link; give {', '.join(LINKS[:-1])} or {LINKS[-1]}")
    host, _, port = rest.rpartition(":")
    if not host or not port:
        raise bad(f"give {scheme}:HOST:PORT")
    lowest = 0 if scheme in ("udpin", "udp", "tcpin") else 1  # 0: bind a free port
    if not (port.isdigit() and lowest <= int(port) <= 65535):
        raise bad(f"the port must be a number, {lowest} to 65535, not {port!r}")
    return Link(url, scheme, host, int(port))


def open_link(url: str, timeout_s: float):
    """A pymavlink connection on the link `url` names (parse_link); GcsError (exit 2) if it
    cannot be opened: a serial device that is not there, or without pyserial installed; a
    TCP vehicle refusing, TCP_TRIES times within timeout_s."""
    link = parse_link(url)
    mavutil.set_dialect("development")
    ids = {"source_system": 255, "source_component": 190}
    try:
        if link.scheme == "serial":
            if link.device.startswith("/dev/") and not os.path.exists(link.device):
                raise GcsError(f"cannot open {link.device}: no such device", 2)
            try:
                import serial  # noqa: F401  (pyserial: pymavlink's serial link needs it)
            except ImportError:
                raise GcsError(f"cannot open {link.device}: a serial link needs pyserial "
                               "(pip install pyserial)", 2) from None
            # mavserial itself: mavlink_connection takes a device name with a ':' (as
            # /dev/serial/by-path/ names have) for a UDP address
            return mavutil.mavserial(link.device, baud=link.baud, **ids)
        # pymavlink prints each refused TCP try ("... sleeping"): one line says why instead
        with contextlib.redirect_stdout(io.StringIO()):
            return mavutil.mavlink_connection(url, retries=TCP_TRIES,
                                              reconnect_delay=min(1.0, timeout_s / TCP_TRIES),
                                              **ids)
    except OSError as exc:  # pyserial's SerialException too (its strerror repeats the name)
        why = (os.strerror(exc.errno) if link.scheme == "serial" and (exc.errno or 0) > 0
               else exc.strerror or str(exc))
        raise GcsError(f"cannot open {link.device or url}: {why}", 2) from None
    except (OverflowError, ValueError) as exc:  # a malformed address
        raise GcsError(f"cannot open {url}: {exc}", 2) from None
