"""Hostile MAVLink FTP requests, each answered with a NAK of the right error code and nothing
else: unknown and reply opcodes, sizes over 239, offsets at, past and far past the end, unknown
sessions, session exhaustion, paths climbing out with "..", absolute paths elsewhere, names
that are not UTF-8, empty names, truncated payloads, and every write. All of them on the server
itself, then through the link in process (the autopilot answers a heartbeat request after
them), and a set of them through a running hauv-sitl's GCS socket, which still answers a
heartbeat request afterwards."""

import errno
import socket

import pytest
from pymavlink.dialects.v20 import development as dev

from autopilot import paramtable
from autopilot.link import ftp, metadata
from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot, load_values
from tests.helpers.gcsclient import exchange
from tests.helpers.sitlproc import Sitl
from tests.helpers.udpgcs import Gcs

FILES = metadata.build(paramtable.load()).files
SIZE = len(FILES[metadata.GENERAL])
GENERAL = metadata.GENERAL.encode()


def req(seq: int, session: int, opcode: int, data: bytes = b"", offset: int = 0,
        size: int | None = None) -> bytes:
    size = len(data) if size is None else size
    return (ftp.HEADER.pack(seq, session, opcode, size, 0, 0, offset) + data).ljust(251, b"\0")


OPEN = req(0, 3, ftp.OPEN_RO, GENERAL)  # session 3 holds the general file in these cases
# kind: (requests sent first, the hostile one, the error it must get [, its errno])
CASES = {
    "unknown opcode": ([], req(1, 0, 200), ftp.ERR_UNKNOWN_COMMAND),
    "opcode 16 (MAVProxy's list with times)": ([], req(1, 0, 16, b"metadata"),
                                               ftp.ERR_UNKNOWN_COMMAND),
    "an ACK sent as a request": ([], req(1, 0, ftp.ACK), ftp.ERR_UNKNOWN_COMMAND),
    "a NAK sent as a request": ([], req(1, 0, ftp.NAK), ftp.ERR_UNKNOWN_COMMAND),
    "size 240 on a read": ([OPEN], req(1, 3, ftp.READ, size=240), ftp.ERR_INVALID_DATA_SIZE),
    "size 255 on an open": ([], req(1, 0, ftp.OPEN_RO, GENERAL, size=255),
                            ftp.ERR_INVALID_DATA_SIZE),
    "read at the end": ([OPEN], req(1, 3, ftp.READ, offset=SIZE, size=10), ftp.ERR_EOF),
    "read far past the end": ([OPEN], req(1, 3, ftp.READ, offset=2 ** 32 - 1, size=10),
                              ftp.ERR_EOF),
    "read at a negative-looking offset": ([OPEN], req(1, 3, ftp.READ, offset=2 ** 31, size=10),
                                          ftp.ERR_EOF),
    "burst far past the end": ([OPEN], req(1, 3, ftp.BURST, offset=2 ** 32 - 1), ftp.ERR_EOF),
    "list far past the last entry": ([], req(1, 0, ftp.LIST, b"metadata", offset=2 ** 32 - 1),
                                     ftp.ERR_EOF),
    "read of a session never opened": ([OPEN], req(1, 42, ftp.READ, size=10),
                                       ftp.ERR_INVALID_SESSION),
    "burst of a session never opened": ([], req(1, 42, ftp.BURST), ftp.ERR_INVALID_SESSION),
    "terminate of a session never opened": ([], req(1, 42, ftp.TERMINATE),
                                            ftp.ERR_INVALID_SESSION),
    "a session past the limit": ([req(k, 10 + k, ftp.OPEN_RO, GENERAL)
                                  for k in range(ftp.MAX_SESSIONS)],
                                 req(9, 99, ftp.OPEN_RO, GENERAL), ftp.ERR_NO_SESSIONS_AVAILABLE),
    "a path climbing out": ([], req(1, 0, ftp.OPEN_RO, b"metadata/../../etc/passwd"),
                            ftp.ERR_FILE_NOT_FOUND),
    "a path starting above the root": ([], req(1, 0, ftp.OPEN_RO, b"../metadata/general.json"),
                                       ftp.ERR_FILE_NOT_FOUND),
    "a list climbing out": ([], req(1, 0, ftp.LIST, b"/.."), ftp.ERR_FILE_NOT_FOUND),
    "an absolute path elsewhere": ([], req(1, 0, ftp.OPEN_RO, b"/etc/passwd"),
                                   ftp.ERR_FILE_NOT_FOUND),
    "a name that is not UTF-8": ([], req(1, 0, ftp.OPEN_RO, b"metadata/\xff\xfe.json"),
                                 ftp.ERR_FILE_NOT_FOUND),
    "ArduPilot's parameter file": ([], req(1, 0, ftp.OPEN_RO, b"@PARAM/param.pck?withdefaults=1"),
                                   ftp.ERR_FILE_NOT_FOUND),
    "an empty name": ([], req(1, 0, ftp.OPEN_RO), ftp.ERR_FILE_NOT_FOUND),
    "a directory opened": ([], req(1, 0, ftp.OPEN_RO, b"metadata"), ftp.ERR_FAIL_ERRNO,
                           errno.EISDIR),
    "a file listed": ([], req(1, 0, ftp.LIST, GENERAL), ftp.ERR_FAIL_ERRNO, errno.ENOTDIR),
    "a payload cut inside its header": ([], b"\x01\x00\x00\x04\x05",
                                        ftp.ERR_INVALID_DATA_SIZE),
    "a payload shorter than its size": ([], req(1, 0, ftp.OPEN_RO, GENERAL, size=100)[:40],
                                        ftp.ERR_INVALID_DATA_SIZE),
    **{f"write: {name}": ([OPEN], req(1, 3, op, GENERAL), ftp.ERR_FILE_PROTECTED) for name, op in (
        ("CreateFile", ftp.CREATE), ("WriteFile", ftp.WRITE), ("RemoveFile", ftp.REMOVE),
        ("CreateDirectory", ftp.MKDIR), ("RemoveDirectory", ftp.RMDIR),
        ("OpenFileWO", ftp.OPEN_WO), ("TruncateFile", ftp.TRUNCATE), ("Rename", ftp.RENAME))},
}


def expect(reply: bytes, hostile: bytes, error: int, errno_: int | None) -> None:
    asked = ftp.parse(hostile)
    seq, session, opcode, size, req_op, _burst, _offset = ftp.HEADER.unpack(reply[:12])
    assert (opcode, req_op, seq, session) == (ftp.NAK, asked.opcode, asked.seq + 1,
                                              asked.session)
    assert reply[12:12 + size] == bytes([error] if errno_ is None else [error, errno_])


def test_there_are_at_least_ten_kinds():
    assert len(CASES) >= 10


@pytest.mark.parametrize("kind", list(CASES))
def test_each_hostile_request_gets_its_nak(kind):
    before, hostile, error, *errno_ = CASES[kind]
    server = ftp.FileServer(FILES)
    for payload in before:
        server.handle((255, 190), payload)
    sessions = dict(server.sessions)
    (reply,) = server.handle((255, 190), hostile)
    expect(reply, hostile, error, errno_[0] if errno_ else None)
    assert server.sessions.keys() == sessions.keys()  # nothing opened, nothing closed


def test_an_empty_payload_is_the_none_opcode_which_the_spec_acks():
    (reply,) = ftp.FileServer(FILES).handle((255, 190), bytes(251))
    assert ftp.HEADER.unpack(reply[:12])[:5] == (1, 0, ftp.ACK, 0, ftp.NONE)


def test_through_the_link_every_kind_is_answered_and_a_heartbeat_request_after():
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    lk = GcsLink(Autopilot(load_values()), [gcs.getsockname()])
    g = dev.MAVLink(None, 255, 190)
    try:
        for kind, (before, hostile, error, *errno_) in CASES.items():
            lk.ftp.server.handle((255, 190), req(0, 0, ftp.RESET))
            for payload in before:
                exchange(lk, gcs, g.file_transfer_protocol_encode(
                    0, 1, 1, list(payload.ljust(251, b"\0"))).pack(g))
            got = exchange(lk, gcs, g.file_transfer_protocol_encode(
                0, 1, 1, list(hostile.ljust(251, b"\0"))).pack(g))
            (reply,) = [m for m in got if m.get_type() == "FILE_TRANSFER_PROTOCOL"]
            if len(hostile) >= 12 and ftp.parse(hostile).size <= len(hostile) - 12:
                expect(bytes(reply.payload), hostile, error, errno_[0] if errno_ else None)
            else:  # the wire pads a short payload with zeros: a whole, harmless request
                assert reply.payload[3] in (ftp.ACK, ftp.NAK), kind
        got = exchange(lk, gcs, g.command_long_encode(
            1, 1, dev.MAV_CMD_REQUEST_MESSAGE, 0, dev.MAVLINK_MSG_ID_HEARTBEAT,
            0, 0, 0, 0, 0, 0).pack(g))
        assert {m.get_type() for m in got} >= {"COMMAND_ACK", "HEARTBEAT"}
        assert lk.bad_datagrams == 0
    finally:
        lk.close()
        gcs.close()


WIRE = ["unknown opcode", "size 240 on a read", "read far past the end",
        "read of a session never opened", "a session past the limit", "a path climbing out",
        "an absolute path elsewhere", "a name that is not UTF-8", "ArduPilot's parameter file",
        "write: RemoveFile", "write: CreateFile", "a file listed"]


@pytest.mark.sitl
def test_through_a_running_sitl_s_socket(tmp_path):
    sitl = Sitl(tmp_path / "logs")
    gcs = None
    try:
        gcs = Gcs(sitl.ports.gcs, keep=("FILE_TRANSFER_PROTOCOL",))
        gcs.wait(lambda: gcs.last["HEARTBEAT"], 30, "the first heartbeat")
        for n, kind in enumerate(WIRE):
            before, hostile, error, *errno_ = CASES[kind]
            gcs.conn.mav.file_transfer_protocol_send(0, 1, 1, list(req(0, 0, ftp.RESET)))
            for payload in [*before, hostile]:
                seq = 100 * n + len(gcs.all["FILE_TRANSFER_PROTOCOL"])  # each its own seq
                payload = seq.to_bytes(2, "little") + payload[2:]
                gcs.conn.mav.file_transfer_protocol_send(0, 1, 1, list(payload))
                gcs.wait(lambda s=seq: any(bytes(m.payload[:2]) == ((s + 1) & 0xFFFF).to_bytes(
                    2, "little") for m in gcs.all["FILE_TRANSFER_PROTOCOL"]), 5, kind)
            reply = next(m for m in reversed(gcs.all["FILE_TRANSFER_PROTOCOL"])
                         if bytes(m.payload[:2]) == (seq + 1).to_bytes(2, "little"))
            expect(bytes(reply.payload), payload, error, errno_[0] if errno_ else None)
            assert (reply.target_system, reply.target_component) == (255, 190)
        gcs.last.pop("HEARTBEAT")
        gcs.command(dev.MAV_CMD_REQUEST_MESSAGE, dev.MAVLINK_MSG_ID_HEARTBEAT)
        gcs.wait(lambda: gcs.last["HEARTBEAT"], 2, "the heartbeat asked for")
        assert sitl.proc.poll() is None
    finally:
        if gcs is not None:
            gcs.conn.close()
        sitl.close()
    assert "Traceback" not in sitl.log("autopilot")
