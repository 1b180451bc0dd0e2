"""A read-only MAVLink FTP server (https://mavlink.io/en/services/ftp.html) over the component
metadata files (autopilot.link.metadata), and COMPONENT_METADATA naming the general one.

The FILE_TRANSFER_PROTOCOL payload (251 bytes): seq (uint16), session, opcode, size,
req_opcode, burst_complete, padding (uint8 each), offset (uint32), data (239 bytes), little
endian. Every request gets an answer to its sender, seq + 1, its session, opcode and offset
echoed (PX4's mavlink_ftp.cpp answers so):

- ResetSessions ends every session of the sender (its system and component): ACK. Other
  ground stations' transfers go on.
- OpenFileRO opens the file named in data as the session the request names (MAVProxy picks
  its session ids, QGroundControl and MAVSDK take 0): ACK with the size (4 bytes). A session
  the sender already holds is replaced. At most MAX_SESSIONS sessions at once; past that a
  session untouched while STALE_AFTER other requests were answered makes room, else
  NoSessionsAvailable.
- ReadFile: up to `size` bytes (239 if 0) from offset; EOF at or past the end.
- BurstReadFile: ACKs of `size` bytes (239 if 0) from offset, seq counting on; after
  BURST_PACKETS of them the last says burst_complete (the client asks for the next burst), and
  the end of the file is a NAK EOF carrying the file's size as its offset.
- TerminateSession: ACK; ListDirectory: "F<name>\\t<size>" and "D<name>" entries, each with
  its NUL, from the entry at offset, as many as fit, EOF past the last; CalcFileCRC32: MAVLink's
  CRC32 (4 bytes); None: ACK.

NAKs: size > 239, or (a payload shorter than its header or its size) InvalidDataSize; a
session the sender does not hold InvalidSession; a name that is no file (empty, not UTF-8,
above the root, unknown) FileNotFound at once, so MAVProxy's first try at ArduPilot's
@PARAM/param.pck falls back to the parameter protocol without a wait; a directory opened
FailErrno EISDIR, a file listed FailErrno ENOTDIR; every write (CreateFile, WriteFile,
RemoveFile, CreateDirectory, RemoveDirectory, OpenFileWO, TruncateFile, Rename)
FileProtected; any other opcode UnknownCommand. A request repeating the sender's last one for
that session byte for byte gets the same answer again (the spec's re-send rule: a lost ACK of
an open is not a second session, nor of a terminate an InvalidSession); the other requests
are answered anew, which gives the same answer. Paths are relative to the root, a
leading "/" or "." ignored. Pure: no clock (staleness is counted in requests), no I/O.
"""

from __future__ import annotations

import errno
import struct
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from pymavlink.dialects.v20 import development as mavlink

from autopilot.link import compmeta, metadata

CAPABILITY = mavlink.MAV_PROTOCOL_CAPABILITY_FTP  # what this server adds to AUTOPILOT_VERSION
REQUESTABLE: frozenset[int] = frozenset({compmeta.MSG_ID})  # answered by request()

PAYLOAD_LEN, HEADER_LEN, MAX_DATA = 251, 12, 239
HEADER = struct.Struct("<HBBBBBxI")  # seq, session, opcode, size, req_opcode, burst, offset
MAX_SESSIONS = 5  # as ArduPilot (MAVProxy runs up to 5 transfers at once against it)
STALE_AFTER = 64  # requests answered since a session was last used: it may be given away
BURST_PACKETS = 40  # ACKs a burst sends (9.5 kB) before burst_complete
REMEMBERED = 32  # (sender, session) pairs whose last answer is kept for a re-sent request

(NONE, TERMINATE, RESET, LIST, OPEN_RO, READ, CREATE, WRITE, REMOVE, MKDIR, RMDIR, OPEN_WO,
 TRUNCATE, RENAME, CRC32, BURST) = range(16)
ACK, NAK = 128, 129
WRITES = frozenset({CREATE, WRITE, REMOVE, MKDIR, RMDIR, OPEN_WO, TRUNCATE, RENAME})
(ERR_FAIL, ERR_FAIL_ERRNO, ERR_INVALID_DATA_SIZE, ERR_INVALID_SESSION,
 ERR_NO_SESSIONS_AVAILABLE, ERR_EOF, ERR_UNKNOWN_COMMAND, ERR_FILE_EXISTS, ERR_FILE_PROTECTED,
 ERR_FILE_NOT_FOUND) = range(1, 11)

Sender = tuple[int, int]  # system, component
Key = tuple[int, int, int]  # system, component, session


@dataclass(frozen=True)
class Request:
    """One request's header and data (data as far as the payload carries it)."""

    seq: int
    session: int
    opcode: int
    size: int
    offset: int
    data: bytes
    short: bool  # the payload ends before its header or its size


def parse(payload: bytes) -> Request:
    """The request in a payload of any length (zeros taken for a missing header)."""
    head = payload[:HEADER_LEN].ljust(HEADER_LEN, b"\0")
    seq, session, opcode, size, _req, _burst, offset = HEADER.unpack(head)
    data = payload[HEADER_LEN:HEADER_LEN + size]
    return Request(seq, session, opcode, size, offset, data,
                   len(payload) < HEADER_LEN or len(data) < size)


def answer(req: Request, opcode: int, data: bytes = b"", *, step: int = 1,
           offset: int | None = None, burst_complete: bool = False) -> bytes:
    """A reply payload to req: seq + step, req's session and offset (unless given)."""
    head = HEADER.pack((req.seq + step) & 0xFFFF, req.session, opcode, len(data), req.opcode,
                       int(burst_complete), req.offset if offset is None else offset)
    return (head + data).ljust(PAYLOAD_LEN, b"\0")


def nak(req: Request, error: int, errno_: int | None = None, **kw) -> bytes:
    """A NAK: the error, and for FailErrno the errno after it."""
    return answer(req, NAK, bytes([error] if errno_ is None else [error, errno_]), **kw)


def resolve(raw: bytes) -> str | None:
    """A path as data carries it (up to a NUL) relative to the root ("" the root itself), or
    None where it cannot name anything here: not UTF-8, or climbing above the root."""
    try:
        text = raw.split(b"\0", 1)[0].decode("utf-8")
    except UnicodeDecodeError:
        return None
    parts: list[str] = []
    for part in text.split("/"):
        if part == "..":
            if not parts:
                return None
            parts.pop()
        elif part not in ("", "."):
            parts.append(part)
    return "/".join(parts)


@dataclass
class Session:
    """An open file: its bytes, and when it was last read."""

    data: bytes
    used: int  # the request count when it was last used


class FileServer:
    """MAVLink FTP over read-only files in memory (path relative to the root -> bytes)."""

    def __init__(self, files: Mapping[str, bytes]) -> None:
        self.files = dict(files)
        self.sessions: dict[Key, Session] = {}
        self.requests = 0  # answered so far: the clock of STALE_AFTER
        self._last: dict[Key, tuple[bytes, list[bytes]]] = {}  # the re-send rule's answers
        self._ops: dict[int, Callable[[Sender, Key, Request], list[bytes]]] = {
            TERMINATE: self._terminate, RESET: self._reset, LIST: self._list,
            OPEN_RO: self._open, READ: self._read, CRC32: self._crc32, BURST: self._burst}

    def handle(self, sender: Sender, payload: bytes) -> list[bytes]:
        """The reply payloads (251 bytes each) to one request payload from sender."""
        self.requests += 1
        payload = bytes(payload[:PAYLOAD_LEN])
        req = parse(payload)
        key = (sender[0], sender[1], req.session)
        last = self._last.pop(key, None)
        if req.opcode not in (OPEN_RO, TERMINATE):  # the others do the same again anyway
            return self._answer(sender, key, req)
        replies = last[1] if last is not None and last[0] == payload else \
            self._answer(sender, key, req)
        self._last[key] = (payload, replies)
        if len(self._last) > REMEMBERED:
            del self._last[next(iter(self._last))]
        return list(replies)

    def _answer(self, sender: Sender, key: Key, req: Request) -> list[bytes]:
        if req.size > MAX_DATA or req.short:
            return [nak(req, ERR_INVALID_DATA_SIZE)]
        if req.opcode == NONE:
            return [answer(req, ACK)]
        if req.opcode in WRITES:
            return [nak(req, ERR_FILE_PROTECTED)]
        op = self._ops.get(req.opcode)
        return [nak(req, ERR_UNKNOWN_COMMAND)] if op is None else op(sender, key, req)

    # paths
    def _is_dir(self, path: str) -> bool:
        return path == "" or any(f.startswith(path + "/") for f in self.files)

    def _file(self, req: Request) -> tuple[bytes | None, bytes]:
        """(the file req's data names, b"") or (None, the NAK that says why there is none)."""
        path = resolve(req.data)
        if path is not None and path in self.files:
            return self.files[path], b""
        if path and self._is_dir(path):
            return None, nak(req, ERR_FAIL_ERRNO, errno.EISDIR)
        return None, nak(req, ERR_FILE_NOT_FOUND)

    def _entries(self, path: str) -> list[bytes]:
        """A directory's entries, directories first, each by name."""
        prefix = f"{path}/" if path else ""
        dirs, files = set(), []
        for name, data in self.files.items():
            if name.startswith(prefix):
                head, sep, _ = name[len(prefix):].partition("/")
                if sep:
                    dirs.add(head)
                else:
                    files.append((head, len(data)))
        return ([f"D{d}".encode() for d in sorted(dirs)]
                + [f"F{f}\t{n}".encode() for f, n in sorted(files)])

    # sessions
    def _close(self, key: Key) -> None:
        self.sessions.pop(key, None)
        self._last.pop(key, None)

    def _room(self) -> bool:
        """Whether a new session fits, giving a stale one's place away if need be."""
        if len(self.sessions) < MAX_SESSIONS:
            return True
        oldest = min(self.sessions, key=lambda k: self.sessions[k].used)
        if self.requests - self.sessions[oldest].used < STALE_AFTER:
            return False
        self._close(oldest)
        return True

    def _session(self, key: Key) -> Session | None:
        s = self.sessions.get(key)
        if s is not None:
            s.used = self.requests
        return s

    # the operations
    def _open(self, _sender: Sender, key: Key, req: Request) -> list[bytes]:
        found, why = self._file(req)
        if found is None:
            return [why]
        self.sessions.pop(key, None)  # a sender's new open of a session it holds replaces it
        if not self._room():
            return [nak(req, ERR_NO_SESSIONS_AVAILABLE)]
        self.sessions[key] = Session(found, self.requests)
        return [answer(req, ACK, struct.pack("<I", len(found)))]

    def _read(self, _sender: Sender, key: Key, req: Request) -> list[bytes]:
        s = self._session(key)
        if s is None:
            return [nak(req, ERR_INVALID_SESSION)]
        if req.offset >= len(s.data):
            return [nak(req, ERR_EOF)]
        n = req.size if 0 < req.size <= MAX_DATA else MAX_DATA
        return [answer(req, ACK, s.data[req.offset:req.offset + n])]

    def _burst(self, _sender: Sender, key: Key, req: Request) -> list[bytes]:
        s = self._session(key)
        if s is None:
            return [nak(req, ERR_INVALID_SESSION)]
        n = req.size if 0 < req.size <= MAX_DATA else MAX_DATA
        out: list[bytes] = []
        at, size = req.offset, len(s.data)
        while at < size and len(out) < BURST_PACKETS:
            last = len(out) + 1 == BURST_PACKETS and at + n < size  # more after this burst
            out.append(answer(req, ACK, s.data[at:at + n], step=len(out) + 1, offset=at,
                              burst_complete=last))
            at += n
        if at >= size:
            out.append(nak(req, ERR_EOF, step=len(out) + 1, offset=size))
        return out

    def _terminate(self, _sender: Sender, key: Key, req: Request) -> list[bytes]:
        if key not in self.sessions:
            return [nak(req, ERR_INVALID_SESSION)]
        self._close(key)
        return [answer(req, ACK)]

    def _reset(self, sender: Sender, _key: Key, req: Request) -> list[bytes]:
        for k in [k for k in self.sessions if k[:2] == sender]:
            self._close(k)
        return [answer(req, ACK)]

    def _list(self, _sender: Sender, _key: Key, req: Request) -> list[bytes]:
        path = resolve(req.data)
        if path is not None and path in self.files:
            return [nak(req, ERR_FAIL_ERRNO, errno.ENOTDIR)]
        if path is None or not self._is_dir(path):
            return [nak(req, ERR_FILE_NOT_FOUND)]
        data = b""
        for entry in self._entries(path)[req.offset:]:
            if len(data) + len(entry) + 1 > MAX_DATA:
                break
            data += entry + b"\0"
        return [answer(req, ACK, data)] if data else [nak(req, ERR_EOF)]

    def _crc32(self, _sender: Sender, _key: Key, req: Request) -> list[bytes]:
        found, why = self._file(req)
        if found is None:
            return [why]
        return [answer(req, ACK, struct.pack("<I", metadata.mavlink_crc32(found)))]


class FtpServer:
    """The link's FTP: answers FILE_TRANSFER_PROTOCOL requests over the metadata files of the
    parameter table (built once: a table's names never change), and COMPONENT_METADATA."""

    def __init__(self, table) -> None:
        self.table = table
        self.metadata = metadata.build(table)
        self.server = FileServer(self.metadata.files)

    def handle(self, m) -> list:
        """The replies to one FILE_TRANSFER_PROTOCOL message addressed to this autopilot,
        each addressed to its sender."""
        to_sys, to_comp = m.get_srcSystem(), m.get_srcComponent()
        return [mavlink.MAVLink_file_transfer_protocol_message(0, to_sys, to_comp, list(p))
                for p in self.server.handle((to_sys, to_comp), bytes(m.payload))]

    def request(self, msg_id: int) -> list:
        """The messages a REQUEST_MESSAGE of msg_id (one of REQUESTABLE) answers with."""
        if msg_id != compmeta.MSG_ID:
            return []
        md = self.metadata  # time_boot_ms 0: the link keeps the clock, and no client reads it
        return [compmeta.ComponentMetadataMessage(0, md.general_crc,
                                                  md.general_uri.encode("ascii"))]
