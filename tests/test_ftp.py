"""The MAVLink FTP server (autopilot.link.ftp) by itself: the files download whole by burst
(as QGroundControl and MAVProxy read) and by ReadFile (as MAVSDK without burst does), each
reply to its request's seq + 1, session and opcode; directories list PX4's way; sessions are
the sender's, bounded, replaced, given back; a re-sent request gets the same answer; and
arbitrary payloads, one by one or in a sequence, never raise and always get a well-formed
answer (hypothesis)."""

import lzma
import struct

from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import development as dev

from autopilot import paramtable
from autopilot.link import ftp, metadata

FILES = metadata.build(paramtable.load()).files
QGC, MAVSDK = (255, 190), (245, 190)
LINK_SERVER = ftp.FtpServer(paramtable.load())  # one for all examples: state carries on


def req(seq: int, session: int, opcode: int, data: bytes = b"", offset: int = 0,
        size: int | None = None) -> bytes:
    size = len(data) if size is None else size
    return (ftp.HEADER.pack(seq, session, opcode, size, 0, 0, offset) + data).ljust(251, b"\0")


def head(reply: bytes) -> dict:
    seq, session, opcode, size, req_op, burst, offset = ftp.HEADER.unpack(reply[:12])
    return {"seq": seq, "session": session, "opcode": opcode, "size": size, "req": req_op,
            "burst": burst, "offset": offset, "data": reply[12:12 + size]}


def one(server: ftp.FileServer, sender, payload: bytes) -> dict:
    (reply,) = server.handle(sender, payload)
    return head(reply)


def burst_download(server: ftp.FileServer, sender, path: str, session: int = 0,
                   chunk: int = 239) -> tuple[bytes, int]:
    """QGroundControl's download: open, bursts until a NAK EOF, ResetSessions; the bytes and
    the bursts it took."""
    opened = one(server, sender, req(1, session, ftp.OPEN_RO, path.encode()))
    assert opened["opcode"] == ftp.ACK and opened["size"] == 4
    size = struct.unpack("<I", opened["data"])[0]
    got, seq, bursts = bytearray(), 3, 0
    while True:
        bursts += 1
        replies = [head(r) for r in server.handle(sender, req(seq, session, ftp.BURST,
                                                              offset=len(got), size=chunk))]
        assert [r["seq"] for r in replies] == [(seq + 1 + i) & 0xFFFF for i in range(len(replies))]
        for r in replies:
            assert r["req"] == ftp.BURST and r["session"] == session
            if r["opcode"] == ftp.ACK:
                assert r["offset"] == len(got) and r["size"] <= chunk
                got += r["data"]
        last = replies[-1]
        seq = last["seq"] + 1
        if last["opcode"] == ftp.NAK:
            assert last["data"] == bytes([ftp.ERR_EOF]) and last["offset"] == size
            break
        assert last["burst"] == 1  # the burst ends so, and the client asks for the next
    assert one(server, sender, req(seq, session, ftp.RESET))["opcode"] == ftp.ACK
    assert len(got) == size
    return bytes(got), bursts


def test_every_file_downloads_whole_by_burst_as_qgc_reads():
    server = ftp.FileServer(FILES)
    for path, data in FILES.items():
        got, bursts = burst_download(server, QGC, "/" + path)  # QGC's path: "/" first
        assert got == data
        assert bursts == -(-len(data) // (ftp.BURST_PACKETS * 239))  # a burst each 9.5 kB
    assert lzma.decompress(FILES[metadata.PARAMETERS_XZ]) == FILES[metadata.PARAMETERS]
    assert not server.sessions  # ResetSessions gave it back


def test_a_file_of_whole_chunks_ends_its_burst_with_eof():
    for size in (0, 239, 2 * 239, ftp.BURST_PACKETS * 239, ftp.BURST_PACKETS * 239 + 1):
        data = bytes(k % 251 for k in range(size))
        server = ftp.FileServer({"f": data})
        if size == 0:
            r = server.handle(QGC, req(1, 0, ftp.OPEN_RO, b"f"))
            assert [head(x)["data"] for x in server.handle(QGC, req(3, 0, ftp.BURST))] == [
                bytes([ftp.ERR_EOF])] and head(r[0])["opcode"] == ftp.ACK
            continue
        got, bursts = burst_download(server, QGC, "f")
        assert got == data and bursts == (2 if size > ftp.BURST_PACKETS * 239 else 1)


def test_a_burst_honours_the_chunk_size_asked_for():
    server = ftp.FileServer(FILES)
    got, _ = burst_download(server, QGC, metadata.GENERAL, session=95, chunk=100)
    assert got == FILES[metadata.GENERAL]


def test_read_file_downloads_as_mavsdk_does_without_burst():
    server = ftp.FileServer(FILES)
    data = FILES[metadata.PARAMETERS_XZ]
    opened = one(server, MAVSDK, req(0, 0, ftp.OPEN_RO, (metadata.PARAMETERS_XZ + "\0").encode()))
    assert (opened["seq"], opened["req"], struct.unpack("<I", opened["data"])[0]) == (
        1, ftp.OPEN_RO, len(data))
    got, seq = bytearray(), 1
    while len(got) < len(data):
        r = one(server, MAVSDK, req(seq, 0, ftp.READ, offset=len(got),
                                    size=min(239, len(data) - len(got))))
        assert (r["opcode"], r["seq"], r["offset"]) == (ftp.ACK, seq + 1, len(got))
        got += r["data"]
        seq += 1
    assert bytes(got) == data
    assert one(server, MAVSDK, req(seq, 0, ftp.READ, offset=len(data), size=10))["data"] == bytes(
        [ftp.ERR_EOF])  # at the end: EOF
    assert one(server, MAVSDK, req(seq + 1, 0, ftp.TERMINATE))["opcode"] == ftp.ACK
    assert one(server, MAVSDK, req(seq + 2, 0, ftp.READ, size=10))["data"] == bytes(
        [ftp.ERR_INVALID_SESSION])  # gone


def list_all(server: ftp.FileServer, path: str) -> list[str]:
    """MAVSDK's and QGroundControl's listing: from entry 0 on until EOF."""
    entries, seq = [], 0
    while True:
        r = one(server, QGC, req(seq, 0, ftp.LIST, path.encode(), offset=len(entries)))
        seq += 2
        if r["opcode"] == ftp.NAK:
            assert r["data"] == bytes([ftp.ERR_EOF])
            return entries
        assert r["data"].endswith(b"\0")
        entries += r["data"][:-1].decode().split("\0")


def test_directories_list_files_with_sizes_and_directories():
    server = ftp.FileServer(FILES)
    assert list_all(server, "/") == list_all(server, "") == ["Dmetadata"]
    assert list_all(server, "metadata") == [
        f"F{name.split('/')[1]}\t{len(FILES[name])}" for name in sorted(FILES)]
    r = one(server, QGC, req(9, 0, ftp.LIST, b"metadata", offset=2))  # from the third entry
    assert r["data"] == f"Fparameters.json.xz\t{len(FILES[metadata.PARAMETERS_XZ])}\0".encode()


def test_the_crc_of_a_file_is_mavlink_s_as_clients_compute_it():
    server = ftp.FileServer(FILES)
    for path, data in FILES.items():
        r = one(server, QGC, req(0, 0, ftp.CRC32, path.encode()))
        assert struct.unpack("<I", r["data"]) == (metadata.mavlink_crc32(data),)


def test_a_resent_request_gets_the_same_answer_and_no_second_session():
    server = ftp.FileServer(FILES)
    open_ = req(4, 0, ftp.OPEN_RO, b"metadata/general.json")
    first = server.handle(QGC, open_)
    assert server.handle(QGC, open_) == first and len(server.sessions) == 1
    end = req(5, 0, ftp.TERMINATE)
    assert head(server.handle(QGC, end)[0])["opcode"] == ftp.ACK
    assert head(server.handle(QGC, end)[0])["opcode"] == ftp.ACK  # its ACK again, not a NAK
    assert head(server.handle(QGC, req(6, 0, ftp.TERMINATE))[0])["data"] == bytes(
        [ftp.ERR_INVALID_SESSION])  # a new terminate of a session gone


def test_sessions_are_the_sender_s_bounded_replaced_and_given_back():
    server = ftp.FileServer(FILES)
    general = metadata.GENERAL.encode()
    assert one(server, QGC, req(0, 0, ftp.OPEN_RO, general))["opcode"] == ftp.ACK
    assert one(server, MAVSDK, req(0, 0, ftp.OPEN_RO, general))["opcode"] == ftp.ACK
    assert one(server, QGC, req(2, 0, ftp.RESET))["opcode"] == ftp.ACK  # QGC's own only
    assert list(server.sessions) == [(*MAVSDK, 0)]
    r = one(server, MAVSDK, req(1, 0, ftp.OPEN_RO, metadata.PARAMETERS.encode()))  # again
    assert struct.unpack("<I", r["data"])[0] == len(FILES[metadata.PARAMETERS])
    assert list(server.sessions) == [(*MAVSDK, 0)]  # replaced, not a second one
    for s in range(1, ftp.MAX_SESSIONS):
        assert one(server, QGC, req(10 + s, s, ftp.OPEN_RO, general))["opcode"] == ftp.ACK
    full = one(server, QGC, req(20, 77, ftp.OPEN_RO, general))
    assert (full["opcode"], full["data"]) == (ftp.NAK, bytes([ftp.ERR_NO_SESSIONS_AVAILABLE]))
    for k in range(ftp.STALE_AFTER):  # a transfer goes on in session 1; the others idle
        one(server, QGC, req(30 + k, 1, ftp.READ, size=10))
    assert one(server, QGC, req(200, 77, ftp.OPEN_RO, general))["opcode"] == ftp.ACK
    assert (*MAVSDK, 0) not in server.sessions and (*QGC, 1) in server.sessions  # the stalest


payloads = st.binary(min_size=0, max_size=300)
senders = st.tuples(st.integers(0, 255), st.integers(0, 255))
headers = st.builds(  # requests near the real ones: valid opcodes, paths that exist or not
    lambda seq, session, op, offset, size, path: req(seq, session, op, path, offset, size),
    st.integers(0, 0xFFFF), st.integers(0, 8), st.integers(0, 20) | st.integers(0, 255),
    st.sampled_from([0, 1, 238, 239, 240, 6000, 2 ** 31, 2 ** 32 - 1])
    | st.integers(0, 2 ** 32 - 1),
    st.none() | st.integers(0, 255),
    st.sampled_from([b"", b"/", b"metadata", b"/metadata/general.json", b"metadata/../..",
                     metadata.PARAMETERS_XZ.encode(), b"\xff\xfe", b"@PARAM/param.pck"])
    | st.binary(max_size=239))


def check(request: bytes, replies: list[bytes]) -> None:
    """Every reply well formed: 251 bytes, ACK or NAK, for request's opcode and session, seq
    counting from request's + 1, a NAK with its one error (and an errno for FailErrno)."""
    asked = ftp.parse(request)
    assert replies
    for i, reply in enumerate(replies):
        assert len(reply) == 251
        r = head(reply)
        assert r["opcode"] in (ftp.ACK, ftp.NAK) and r["req"] == asked.opcode
        assert r["session"] == asked.session and r["seq"] == (asked.seq + 1 + i) & 0xFFFF
        assert r["size"] <= ftp.MAX_DATA
        if r["opcode"] == ftp.NAK:
            assert 1 <= r["data"][0] <= 10
            assert r["size"] == (2 if r["data"][0] == ftp.ERR_FAIL_ERRNO else 1)
    assert len(replies) == 1 or asked.opcode == ftp.BURST


@settings(max_examples=400, deadline=None)
@given(senders, payloads | headers)
def test_any_payload_gets_a_well_formed_answer(sender, payload):
    server = ftp.FileServer(FILES)
    check(payload, server.handle(sender, payload))


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([QGC, MAVSDK, (1, 1)]), payloads | headers),
                max_size=40))
def test_any_sequence_of_requests_never_raises_nor_leaks_sessions(steps):
    server = ftp.FileServer(FILES)
    for sender, payload in steps:
        check(payload, server.handle(sender, payload))
        assert len(server.sessions) <= ftp.MAX_SESSIONS
    assert burst_download(server, (9, 9), metadata.GENERAL)[0] == FILES[metadata.GENERAL]


def wire(payload: bytes, sender) -> object:
    """payload as the link gets it: framed by sender's pymavlink, decoded by the link's."""
    frame = dev.MAVLink(None, *sender).file_transfer_protocol_encode(
        0, 1, 1, list(payload.ljust(251, b"\0")[:251]))
    return dev.MAVLink(None, 1, 1).decode(bytearray(frame.pack(dev.MAVLink(None, *sender))))


@settings(max_examples=150, deadline=None)
@given(senders, payloads | headers)
def test_the_link_s_server_answers_in_messages_pymavlink_packs(sender, payload):
    mav = dev.MAVLink(None, 1, 1)
    for reply in LINK_SERVER.handle(wire(payload, sender)):
        assert (reply.target_system, reply.target_component) == sender  # to its sender
        back = dev.MAVLink(None, 255, 190).decode(bytearray(reply.pack(mav)))
        assert bytes(back.payload) == bytes(reply.payload)
