"""MAVLink 2 signing keys and set-up, shared by the autopilot's link and the ground station.

The key is sha256 of a passphrase, the first line of a key file, exactly as MAVProxy's
`signing setup PASSPHRASE` derives it. `setup` works on the pymavlink MAVLink object it is
given (this package imports no pymavlink): it signs every message out and checks every one in.
"""

from __future__ import annotations

import functools
import hashlib
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

EPOCH_2015_S = 1420070400  # signing timestamps count 10 us units from 2015-01-01 00:00 UTC


def passphrase_key(passphrase: str) -> bytes:
    """The 32-byte secret key of a passphrase: sha256 of its ASCII bytes (MAVProxy's)."""
    return hashlib.sha256(passphrase.encode("ascii")).digest()


def load_key(path: str | Path) -> bytes:
    """The secret key from a passphrase file (its first line, without the line end);
    ValueError naming the file if it is missing, unreadable or empty, or if the passphrase is
    not one word of printable ASCII (MAVProxy's `signing setup` takes one word)."""
    where = f"--signing-key {path}"
    try:
        text = Path(path).read_text(encoding="ascii")
    except OSError as exc:
        raise ValueError(f"{where}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{where}: the passphrase must be printable ASCII") from None
    lines = text.splitlines()
    phrase = lines[0] if lines else ""
    if not phrase:
        raise ValueError(f"{where}: empty; its first line is the passphrase")
    if not all(33 <= ord(ch) <= 126 for ch in phrase):
        raise ValueError(f"{where}: the passphrase must be one word of printable ASCII, "
                         "no spaces (as MAVProxy's `signing setup PASSPHRASE` takes it)")
    return passphrase_key(phrase)


def now_10us() -> int:
    """The wall clock as a signing timestamp (10 us units since 2015)."""
    return int((time.time() - EPOCH_2015_S) * 1e5)


@functools.cache
def _wall_clock_signing(base: type) -> type:
    """pymavlink's signing state class `base` with a timestamp never behind the wall clock.
    pymavlink only counts up by one per message from its start, so a link up for long falls
    minutes behind, and a peer that joins later rejects its stream as stale (over a minute
    old)."""

    class WallClockSigning(base):  # type: ignore[valid-type, misc]
        @property
        def timestamp(self) -> int:
            return max(self._stamp, now_10us())

        @timestamp.setter
        def timestamp(self, value: int) -> None:
            self._stamp = value

    return WallClockSigning


def setup(mav: Any, key: bytes, allow_unsigned: Callable[[Any, int], bool] | None,
          link_id: int = 0) -> None:
    """Sign every message the pymavlink MAVLink object `mav` packs with `key` and check every
    one it parses. A frame that fails the check (or is unsigned) is parsed only if
    allow_unsigned(mav, msg_id) says so, with get_signed() False; else it comes out as
    BAD_DATA."""
    signing = _wall_clock_signing(type(mav.signing))()
    signing.secret_key, signing.sign_outgoing = key, True
    signing.allow_unsigned_callback, signing.link_id = allow_unsigned, link_id
    mav.signing = signing
    check = mav.check_signature

    def check_keeping_streams(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        # pymavlink records a stream's new timestamp before it compares the signature: a forged
        # frame stamped far ahead would make the real sender's frames look like replays
        stream = (msgbuf[-13], src_system, src_component)
        before = signing.stream_timestamps.get(stream)
        if check(msgbuf, src_system, src_component):
            return True
        if before is None:
            signing.stream_timestamps.pop(stream, None)
        else:
            signing.stream_timestamps[stream] = before
        return False

    mav.check_signature = check_keeping_streams


def client_link_id() -> int:
    """A signing link id per ground-station process (1-255), so that two of them with the same
    sysid and compid keep separate timestamp streams."""
    return os.getpid() % 255 + 1
