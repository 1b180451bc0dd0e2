"""The MAVLink messages of one UDP datagram, by pymavlink, on the MAVLink object given (this
package imports no pymavlink).

A datagram carries whole messages: most one, some several (the sim's ESC array or GPS with
its HIL_SENSOR, a ground station's burst). pymavlink's `decode` takes one whole message and
checks its length, CRC and signature; the stream parser (`parse_buffer`) takes any number,
byte by byte, at half again the cost. So the datagram is cut where each message's own header
says it ends (MAVLink 2: 10-byte header, payload, 2-byte CRC and a 13-byte signature when
signed; MAVLink 1: 6-byte header, payload, CRC) and each piece goes to `decode`, which still
reads every byte of it. From the first piece `decode` refuses (garbage, a partial message, an
unknown incompatibility flag) the rest goes to the stream parser, whose buffer is then
emptied: a partial message never bleeds into the next datagram.
"""

from __future__ import annotations

from typing import Any

V2_MARKER = 0xFD  # MAVLink 2's start-of-frame byte
V1_MARKER = 0xFE  # MAVLink 1's
SIGNED_FLAG = 0x01  # MAVLink 2's only incompatibility flag: the message is signed
V2_OVERHEAD = 12  # bytes around a MAVLink 2 payload: header 10, CRC 2
V1_OVERHEAD = 8  # MAVLink 1: header 6, CRC 2
SIGNATURE_LEN = 13


class DatagramParser:
    """Parses datagrams with the pymavlink MAVLink object `mav` (fresh, robust_parsing on)."""

    def __init__(self, mav: Any) -> None:
        self.mav = mav
        self._fresh_length = mav.expected_length  # what an empty stream parser waits for
        self.leftover = False  # the last datagram ended in part of a message

    def messages(self, data: bytes) -> list[Any] | None:
        """The datagram's messages (pymavlink objects, bad data included as the stream parser
        reports it), or None if pymavlink raised on it."""
        self.leftover = False
        decode = self.mav.decode
        n = len(data)
        msgs: list[Any] = []
        start = 0
        while n - start > 2:
            marker = data[start]
            if marker == V2_MARKER:
                flags = data[start + 2]
                if flags & ~SIGNED_FLAG:  # the stream parser's to refuse
                    break
                end = (start + V2_OVERHEAD + data[start + 1]
                       + (SIGNATURE_LEN if flags else 0))
            elif marker == V1_MARKER:
                end = start + V1_OVERHEAD + data[start + 1]
            else:
                break
            if end > n:  # cut short
                break
            try:
                msgs.append(decode(bytearray(data) if end - start == n
                                   else bytearray(data[start:end])))
            except Exception:  # noqa: BLE001 - not a whole message: the stream parser's
                break
            start = end
        if start == n:
            return msgs
        rest = self._stream(data[start:] if start else data)
        return None if rest is None else msgs + rest

    def _stream(self, data: bytes) -> list[Any] | None:
        """What the stream parser makes of data, its buffer emptied after."""
        mav = self.mav
        try:
            msgs = mav.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - malformed input is the caller's to count
            msgs = None
        self.leftover = len(mav.buf) > mav.buf_index
        mav.buf, mav.buf_index = bytearray(), 0
        mav.expected_length = self._fresh_length
        return msgs
