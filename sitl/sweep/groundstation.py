"""A ground station inside a campaign run's process: it speaks MAVLink bytes to the
autopilot's GCS link through the link's own handler and reads what the link sends (a stand-in
transport), as a ground station on a UDP port would. Its clock is the sim clock: the 1 Hz
heartbeat and every action happen at sim times, so a run repeats exactly.

What the link sends during a handled message (an ack, a mission request, a HOME_POSITION) is
in the inbox when handle() returns: each exchange is complete at one sim instant, like a link
with no latency.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from pymavlink.dialects.v20 import development as mav

from hauv import mission as msn
from hauv.datagram import DatagramParser
from hauv.modes import name_of

SYSID, COMPID = 255, 190  # a ground station's ids, as QGroundControl's
TARGET = (1, 1)
HEARTBEAT_S = 1.0
MAX_EXCHANGES = 64  # messages for one mission item (a request asked again, a text) at most


class RunError(Exception):
    """The run cannot go on; the message is the row's reason."""


class Link(Protocol):
    """The part of the autopilot's GCS link a ground station uses: its datagram handler."""

    def handle(self, data: bytes, addr: tuple) -> None: ...


class Inbox(Protocol):
    """What the link has sent since the last take(), as datagrams."""

    def take(self) -> list[bytes]: ...


class GroundStation:
    """The latest message of each type, every STATUSTEXT, and the requests a mission flight
    needs: home, upload, MISSION_START, MISSION_CURRENT."""

    def __init__(self, link: Link, inbox: Inbox, clock: Callable[[], float],
                 addr: tuple[str, int]) -> None:
        self.link, self.inbox, self.clock, self.addr = link, inbox, clock, addr
        self.mav = mav.MAVLink(None, srcSystem=SYSID, srcComponent=COMPID)
        parser = mav.MAVLink(None)
        parser.robust_parsing = True
        self.parser = DatagramParser(parser)
        self.last: dict[str, object] = {}
        self.texts: list[tuple[float, int, str]] = []  # (sim s, severity, text)
        self.next_heartbeat_s = 0.0
        self.text_id = 0  # the id of the last text's chunks (0: not chunked)

    # the link both ways
    def send(self, msg) -> list:
        """Send a message; what the link answered at once."""
        self.link.handle(msg.pack(self.mav), self.addr)
        return self.read()

    def read(self) -> list:
        """Parse what the link has sent; keep the latest of each type and the texts."""
        out = []
        for data in self.inbox.take():
            for m in self.parser.messages(data) or []:
                kind = m.get_type()
                if kind == "BAD_DATA":
                    continue
                self.last[kind] = m
                if kind == "STATUSTEXT":
                    self.text(m)
                out.append(m)
        return out

    def text(self, m) -> None:
        """Keep a STATUSTEXT; a chunk of a long one (same id, chunk_seq > 0) joins it."""
        if m.id and m.id == self.text_id and m.chunk_seq > 0 and self.texts:
            t, severity, text = self.texts[-1]
            self.texts[-1] = (t, severity, text + m.text)
        else:
            self.texts.append((self.clock(), m.severity, m.text))
        self.text_id = m.id

    def tick(self) -> None:
        """Once a frame: the heartbeat when due, and what has arrived."""
        if self.clock() >= self.next_heartbeat_s:
            self.next_heartbeat_s = self.clock() + HEARTBEAT_S
            self.send(self.mav.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID,
                                                0, 0, 0))
        self.read()

    # what it knows
    @property
    def heard(self) -> bool:
        return "HEARTBEAT" in self.last

    @property
    def armed(self) -> bool:
        hb = self.last.get("HEARTBEAT")
        return hb is not None and bool(hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)

    def mode(self) -> str:
        hb = self.last.get("HEARTBEAT")
        if hb is None:
            return "unknown"
        return name_of(hb.custom_mode, hb.autopilot) or str(hb.custom_mode)

    def warning(self) -> str:
        """The last warning (or graver) text, or the last text, with its sim time."""
        bad = [x for x in self.texts if x[1] <= mav.MAV_SEVERITY_WARNING]
        pick = bad[-1] if bad else (self.texts[-1] if self.texts else None)
        return "" if pick is None else f'"{pick[2]}" at {pick[0]:.2f} s'

    def where(self) -> str:
        """Mode, armed, mission item and the last warning: what a row's reason says."""
        cur = self.last.get("MISSION_CURRENT")
        item = f"item {cur.seq + 1}/{cur.total}" if cur is not None else "no mission"
        text = self.warning()
        return (f"t={self.clock():.2f} s, mode {self.mode()}, "
                f"{'armed' if self.armed else 'disarmed'}, {item}"
                + (f", last text {text}" if text else ""))

    # requests
    def command(self, cmd: int, *p: float) -> tuple[int, str]:
        """COMMAND_LONG; (MAV_RESULT, the texts that came with the answer)."""
        p7 = [*p, *([0.0] * (7 - len(p)))]
        got = self.send(mav.MAVLink_command_long_message(*TARGET, cmd, 0, *p7))
        acks = [m for m in got if m.get_type() == "COMMAND_ACK" and m.command == cmd]
        texts = "; ".join(m.text for m in got if m.get_type() == "STATUSTEXT")
        if not acks:
            raise RunError(f"no COMMAND_ACK for command {cmd} ({self.where()})")
        return acks[-1].result, texts

    def origin(self) -> msn.Site:
        """The vehicle's local origin (the pad), asked for (GPS_GLOBAL_ORIGIN), as the site a
        mission in metres is read against."""
        result, why = self.command(mav.MAV_CMD_REQUEST_MESSAGE,
                                   mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN)
        o = self.last.get("GPS_GLOBAL_ORIGIN")
        if result != mav.MAV_RESULT_ACCEPTED or o is None:
            raise RunError(f"no GPS_GLOBAL_ORIGIN (result {result}: {why})")
        return msn.Site(o.latitude * 1e-7, o.longitude * 1e-7, o.altitude * 1e-3)

    def upload(self, items: list[msn.MissionItem]) -> None:
        """The MAVLink mission protocol, seq 0 the first item; RunError with the
        MAV_MISSION_RESULT's name and the vehicle's reason if it is refused."""
        got = self.send(mav.MAVLink_mission_count_message(*TARGET, len(items), 0))
        for _ in range(MAX_EXCHANGES * (len(items) + 1)):
            acks = [m for m in got if m.get_type() == "MISSION_ACK"]
            if acks:
                if acks[-1].type != mav.MAV_MISSION_ACCEPTED:
                    name = mav.enums["MAV_MISSION_RESULT"][acks[-1].type].name
                    raise RunError(f"mission refused: {name} {self.warning()}")
                return
            reqs = [m for m in got if m.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST")]
            if not reqs:
                raise RunError("the mission upload stalled: no request and no MISSION_ACK")
            seq = reqs[-1].seq
            it = items[seq]
            got = self.send(mav.MAVLink_mission_item_int_message(
                *TARGET, seq, it.frame, it.command, 0, int(it.autocontinue), it.param1,
                it.param2, it.param3, it.param4, round(it.lat_deg * 1e7),
                round(it.lon_deg * 1e7), it.alt_m, 0))
        raise RunError("the mission upload never ended")

    def start_mission(self) -> tuple[bool, str]:
        """MISSION_START (arms and flies AUTO): (accepted, the refusal's texts)."""
        result, why = self.command(mav.MAV_CMD_MISSION_START)
        return result == mav.MAV_RESULT_ACCEPTED, why

    def mission_state(self) -> tuple[bool, str]:
        """(the mission is complete, where it is), from a MISSION_CURRENT asked for."""
        self.last.pop("MISSION_CURRENT", None)
        self.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_MISSION_CURRENT)
        cur = self.last.get("MISSION_CURRENT")
        if cur is None:
            return False, f"no MISSION_CURRENT ({self.where()})"
        return cur.mission_state == mav.MISSION_STATE_COMPLETE, self.where()
