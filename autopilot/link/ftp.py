"""MAVLink FTP, answered with a NAK: there is no file system here, and a NAK at once makes
MAVProxy ask for parameters with the parameter protocol instead of waiting 11 s for FTP."""

from __future__ import annotations

from pymavlink.dialects.v20 import development as mavlink

NAK, ERR_UNKNOWN_COMMAND, ERR_FILE_NOT_FOUND = 129, 9, 10
OPEN_FILE_RO = 4
CAPABILITY = 0  # the MAV_PROTOCOL_CAPABILITY bits this server adds to AUTOPILOT_VERSION's
REQUESTABLE: frozenset[int] = frozenset()  # message ids a REQUEST_MESSAGE gets from request()


def nak(m):
    """The FILE_TRANSFER_PROTOCOL NAK answering request m (its seq + 1, session, opcode)."""
    req = bytes(m.payload)
    seq = int.from_bytes(req[0:2], "little") if len(req) >= 2 else 0
    session = req[2] if len(req) > 2 else 0
    opcode = req[3] if len(req) > 3 else 0
    err = ERR_FILE_NOT_FOUND if opcode == OPEN_FILE_RO else ERR_UNKNOWN_COMMAND
    payload = bytearray(251)
    payload[0:2] = ((seq + 1) & 0xFFFF).to_bytes(2, "little")
    payload[2], payload[3], payload[4], payload[5] = session, NAK, 1, opcode
    payload[12] = err
    return mavlink.MAVLink_file_transfer_protocol_message(
        0, m.get_srcSystem(), m.get_srcComponent(), list(payload))


class FtpServer:
    """Answers FILE_TRANSFER_PROTOCOL requests (each a NAK here) and the REQUEST_MESSAGEs of
    REQUESTABLE. table: the parameter table (its declarations are what a file would serve)."""

    def __init__(self, table) -> None:
        self.table = table

    def handle(self, m) -> list:
        """The replies to one FILE_TRANSFER_PROTOCOL message addressed to this autopilot."""
        return [nak(m)]

    def request(self, msg_id: int) -> list:
        """The messages a REQUEST_MESSAGE of msg_id (one of REQUESTABLE) answers with."""
        return []
