"""MAVLink 2 message signing for the ground-station link (`--signing-key FILE`).

The key is sha256 of a passphrase, the first line of FILE, exactly as MAVProxy's `signing setup
PASSPHRASE` derives it. pymavlink signs every message out and checks every one in (the
signature, and a timestamp that must grow per sender stream: a replay fails). A message that
fails, or carries no signature, is acted on only if it reads and changes nothing (READ_ONLY,
and COMMAND_LONG/INT asking for a message), so a ground station without the key can still
watch. Anything else is dropped and counted; a refused command, mode, parameter set or mission
write is answered as a refusal (COMMAND_ACK DENIED, the PARAM_VALUE in force, MISSION_ACK
DENIED) to its sender, with a WARNING STATUSTEXT naming it at most every WARN_EVERY_S per
sender and message. A ground station with another key cannot read those answers: it drops
our signatures as we drop its.
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import development as mavlink

if TYPE_CHECKING:
    from autopilot.link.gcs_link import GcsLink

EPOCH_2015_S = 1420070400  # signing timestamps count 10 us units from 2015-01-01 00:00 UTC
WARN_EVERY_S = 2.0
WARNED_MAX = 256  # remembered (sender, message) pairs before the stale ones are forgotten

READ_ONLY = frozenset({
    mavlink.MAVLINK_MSG_ID_HEARTBEAT,
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST, mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST,
    mavlink.MAVLINK_MSG_ID_MISSION_ACK,  # the end of a download; the link acts on none
    mavlink.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL,  # only ever NAKed here
    mavlink.MAVLINK_MSG_ID_RADIO_STATUS,  # a radio modem cannot sign (ArduPilot lets it in)
})
READ_COMMANDS = frozenset({mavlink.MAV_CMD_REQUEST_MESSAGE,
                           mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES})
COMMANDS = frozenset({mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT})
MISSION_WRITES = frozenset({
    mavlink.MAVLINK_MSG_ID_MISSION_COUNT, mavlink.MAVLINK_MSG_ID_MISSION_ITEM,
    mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT, mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL})
WRITES = COMMANDS | MISSION_WRITES | {  # what a refusal is said for: the link would act on it
    mavlink.MAVLINK_MSG_ID_SET_MODE, mavlink.MAVLINK_MSG_ID_PARAM_SET,
    mavlink.MAVLINK_MSG_ID_MISSION_SET_CURRENT, mavlink.MAVLINK_MSG_ID_MANUAL_CONTROL,
    mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED,
    mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT,
    mavlink.MAVLINK_MSG_ID_REQUEST_DATA_STREAM, mavlink.MAVLINK_MSG_ID_SETUP_SIGNING}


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


class WallClockSigning(mavlink.MAVLinkSigning):
    """pymavlink's signing state with a timestamp never behind the wall clock. pymavlink only
    counts up by one per message from its start, so a link up for long falls minutes behind,
    and a peer that joins later rejects its stream as stale (more than a minute old)."""

    @property
    def timestamp(self) -> int:
        return max(self._stamp, now_10us())

    @timestamp.setter
    def timestamp(self, value: int) -> None:
        self._stamp = value


def setup(mav: mavlink.MAVLink, key: bytes,
          allow_unsigned: Callable[[mavlink.MAVLink, int], bool] | None,
          link_id: int = 0) -> None:
    """Sign every message `mav` packs with `key` and check every one it parses. A frame that
    fails the check (or is unsigned) is parsed only if allow_unsigned(mav, msg_id) says so,
    with get_signed() False; else it comes out as BAD_DATA."""
    signing = WallClockSigning()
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


def read_only(m) -> bool:
    """Whether a message reads and changes nothing, so may come unsigned."""
    mid = m.get_msgId()
    if mid in COMMANDS:
        return m.command in READ_COMMANDS
    return mid in READ_ONLY


class Guard:
    """The GCS link's signing: every message out signed, and in, only the signed ones (or
    read-only ones) let through; `refused` counts the rest."""

    def __init__(self, link: GcsLink, key: bytes) -> None:
        self.link = link
        self.refused = 0
        self._warned: dict[tuple[tuple, int], float] = {}  # (sender, msg id) -> wall s
        setup(link.mav, key, lambda _mav, _msg_id: True)  # admit() decides, on whole messages

    def admit(self, msgs: list, addr: tuple) -> list:
        """The messages the link may act on; each of the others refused."""
        out = []
        for m in msgs:
            if m.get_signed() or read_only(m):
                out.append(m)
            else:
                self.refused += 1
                self._refuse(m, addr)
        return out

    def _refuse(self, m, addr: tuple) -> None:
        """Answer a refused write to its sender as the protocol refuses one, and say why
        (at most every WARN_EVERY_S per sender and message)."""
        lk, mid = self.link, m.get_msgId()
        if mid not in WRITES or not lk._for_us(m):
            return
        src = (m.get_srcSystem(), m.get_srcComponent())
        if mid in COMMANDS or mid == mavlink.MAVLINK_MSG_ID_SET_MODE:
            cmd = m.command if mid in COMMANDS else mavlink.MAVLINK_MSG_ID_SET_MODE
            lk._send(mavlink.MAVLink_command_ack_message(cmd, mavlink.MAV_RESULT_DENIED, 0, 0,
                                                         *src), to=addr)
        elif mid == mavlink.MAVLINK_MSG_ID_PARAM_SET:
            lk.params.in_force(m.param_id, addr)  # as for any refused set
        elif mid in MISSION_WRITES:
            lk._send(mavlink.MAVLink_mission_ack_message(*src, mavlink.MAV_MISSION_DENIED,
                                                         m.mission_type), to=addr)
        now = time.monotonic()
        if now - self._warned.get((addr, mid), -math.inf) < WARN_EVERY_S:
            return
        if len(self._warned) >= WARNED_MAX:
            self._warned = {k: t for k, t in self._warned.items() if now - t < WARN_EVERY_S}
            if len(self._warned) >= WARNED_MAX // 2:  # many senders at once: a flood; the
                return  # protocol's refusals went out, the texts wait until it thins
        self._warned[(addr, mid)] = now
        kind = "badly signed" if m._header.incompat_flags & mavlink.MAVLINK_IFLAG_SIGNED \
            else "unsigned"
        lk._statustext(f"Signing: {kind} {m.get_type()} refused", mavlink.MAV_SEVERITY_WARNING,
                       to=addr)
