"""The MAVLink messages of one UDP datagram, by pymavlink, on the MAVLink object given (this
package imports no pymavlink).

A datagram carries whole messages, and most carry exactly one. pymavlink's `decode` takes one
whole message and checks its length, CRC and signature; the stream parser (`parse_buffer`)
takes any number, byte by byte, at half again the cost. So one message goes to `decode`, and
anything `decode` refuses (two messages, a partial one, garbage) goes to the stream parser, whose
buffer is then emptied: a partial message never bleeds into the next datagram.
"""

from __future__ import annotations

from typing import Any

V2_MARKER = 0xFD  # MAVLink 2's start-of-frame byte
SIGNED_FLAG = 0x01  # MAVLink 2's only incompatibility flag: the message is signed


class DatagramParser:
    """Parses datagrams with the pymavlink MAVLink object `mav` (fresh, robust_parsing on)."""

    def __init__(self, mav: Any) -> None:
        self.mav = mav
        self._fresh_length = mav.expected_length  # what an empty stream parser waits for
        self.leftover = False  # the last datagram ended in part of a message

    def messages(self, data: bytes) -> list[Any] | None:
        """The datagram's messages (pymavlink objects, bad data included as the stream parser
        reports it), or None if pymavlink raised on it."""
        mav = self.mav
        self.leftover = False
        # the stream parser also refuses unknown incompatibility flags (byte 2 of MAVLink 2)
        if len(data) > 2 and (data[0] != V2_MARKER or data[2] & ~SIGNED_FLAG == 0):
            try:
                return [mav.decode(bytearray(data))]
            except Exception:  # noqa: BLE001 - not one whole message: the stream parser's
                pass
        try:
            msgs = mav.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - malformed input is the caller's to count
            msgs = None
        self.leftover = len(mav.buf) > mav.buf_index
        mav.buf, mav.buf_index = bytearray(), 0
        mav.expected_length = self._fresh_length
        return msgs
