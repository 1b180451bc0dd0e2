"""MAVLink 2 message signing for the ground-station link (`--signing-key FILE`; the key and its
set-up: hauv.signing).

pymavlink signs every message out and checks every one in (the signature, and a timestamp that
must grow per sender stream: a replay fails). A message that fails, or carries no signature, is
acted on only if it reads and changes nothing (READ_ONLY, and COMMAND_LONG/INT asking for a
message), so a ground station without the key can still watch. Anything else is dropped and
counted; a refused command, mode, parameter set or mission write is answered as a refusal
(COMMAND_ACK DENIED, the PARAM_VALUE in force, MISSION_ACK DENIED) to its sender, with a
WARNING STATUSTEXT naming it at most every WARN_EVERY_S per sender and message. A ground
station with another key cannot read those answers: it drops our signatures as we drop its.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import development as mavlink

from hauv.signing import setup

WARN_EVERY_S = 2.0
WARNED_MAX = 256  # remembered (sender, message) pairs before the stale ones are forgotten

READ_ONLY = frozenset({
    mavlink.MAVLINK_MSG_ID_HEARTBEAT,
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST, mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST,
    mavlink.MAVLINK_MSG_ID_MISSION_ACK,  # the end of a download; the link acts on none
    mavlink.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL,  # a read-only server: it changes nothing
    mavlink.MAVLINK_MSG_ID_RADIO_STATUS,  # a radio modem cannot sign (ArduPilot lets it in)
    mavlink.MAVLINK_MSG_ID_TIMESYNC,  # answered with the vehicle's clock; it changes nothing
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


def read_only(m) -> bool:
    """Whether a message reads and changes nothing, so may come unsigned."""
    mid = m.get_msgId()
    if mid in COMMANDS:
        return m.command in READ_COMMANDS
    return mid in READ_ONLY


@dataclass(frozen=True)
class Refusal:
    """The answer owed to the sender of a refused write, in this order: `ack` (COMMAND_ACK
    or MISSION_ACK DENIED), or for a PARAM_SET the PARAM_VALUE in force of `param_id`; then
    `warning`, the text of a WARNING STATUSTEXT, when one is due."""

    ack: mavlink.MAVLink_message | None = None
    param_id: str | bytes | None = None
    warning: str | None = None


class Guard:
    """The GCS link's signing: every message out signed, and in, only the signed ones (or
    read-only ones) let through; `refused` counts the rest. It decides; the link, which
    owns the socket and the services, sends the answers."""

    def __init__(self, mav: mavlink.MAVLink, key: bytes) -> None:
        """mav: the link's packer and parser, set up here to sign with key."""
        self.refused = 0
        self._warned: dict[tuple[tuple, int], float] = {}  # (sender, msg id) -> wall s
        setup(mav, key, lambda _mav, _msg_id: True)  # admit() decides, on whole messages

    @property
    def warned(self) -> int:
        """How many (sender, message) pairs have their last warning remembered."""
        return len(self._warned)

    def admit(self, msgs: list) -> tuple[list, list]:
        """(the messages the link may act on, the refused ones); each refused one counted."""
        taken, refused = [], []
        for m in msgs:
            (taken if m.get_signed() or read_only(m) else refused).append(m)
        self.refused += len(refused)
        return taken, refused

    def refuse(self, m, addr: tuple) -> Refusal | None:
        """The answer to the sender at addr of refused message m, addressed to this vehicle,
        as the protocol refuses one, with the reason at most every WARN_EVERY_S per sender and
        message; None for a message that is not a write."""
        mid = m.get_msgId()
        if mid not in WRITES:
            return None
        src = (m.get_srcSystem(), m.get_srcComponent())
        ack, param_id = None, None
        if mid in COMMANDS or mid == mavlink.MAVLINK_MSG_ID_SET_MODE:
            cmd = m.command if mid in COMMANDS else mavlink.MAVLINK_MSG_ID_SET_MODE
            ack = mavlink.MAVLink_command_ack_message(cmd, mavlink.MAV_RESULT_DENIED, 0, 0, *src)
        elif mid == mavlink.MAVLINK_MSG_ID_PARAM_SET:
            param_id = m.param_id  # as for any refused set
        elif mid in MISSION_WRITES:
            ack = mavlink.MAVLink_mission_ack_message(*src, mavlink.MAV_MISSION_DENIED,
                                                      m.mission_type)
        return Refusal(ack, param_id, self._warning(m, addr))

    def _warning(self, m, addr: tuple) -> str | None:
        """The text saying why m was refused, if one is due to addr."""
        mid, now = m.get_msgId(), time.monotonic()
        if now - self._warned.get((addr, mid), -math.inf) < WARN_EVERY_S:
            return None
        if len(self._warned) >= WARNED_MAX:
            self._warned = {k: t for k, t in self._warned.items() if now - t < WARN_EVERY_S}
            if len(self._warned) >= WARNED_MAX // 2:  # many senders at once: a flood; the
                return None  # protocol's refusals went out, the texts wait until it thins
        self._warned[(addr, mid)] = now
        signed = m.get_header().incompat_flags & mavlink.MAVLINK_IFLAG_SIGNED
        return f"Signing: {'badly signed' if signed else 'unsigned'} {m.get_type()} refused"
