"""The MAVLink mission protocol on the GCS link: upload, download, clear, set current.

Upload: MISSION_COUNT starts it (a repeated COUNT restarts it; another sender's is denied
until this upload ends or times out). Each item is asked for with MISSION_REQUEST_INT,
addressed to the sender; a silent sender is asked again every ITEM_TIMEOUT_S, up to RETRIES
times, then the upload is dropped with the old mission intact.
An unknown command ends it at once with MAV_MISSION_UNSUPPORTED, naming the item. The whole
mission is validated (hauv.mission) before it replaces the old one, and handed to `accepted`
(the state dir writes it) before its MISSION_ACK goes out: an acknowledged mission survives a
kill at any moment.

Seq 0 is the first item (MAVLink and PX4). ArduPilot-made files keep a home slot in line 0,
which MAVProxy's `wp load` sends as seq 0 with `current` set: such an item (NAV_WAYPOINT in
the absolute GLOBAL frame, current 1) is not flown, and a STATUSTEXT says so. That mission
then keeps ArduPilot's numbering on the wire (home at seq 0, DO_JUMP targets counting it;
`Mission.home_slot`), so that a download, MISSION_CURRENT and MISSION_ITEM_REACHED match the
uploader's file; the home sent back is the autopilot's.

Download: MISSION_REQUEST_LIST -> MISSION_COUNT; any MISSION_REQUEST_INT or MISSION_REQUEST, in
any order and repeated, is answered with MISSION_ITEM_INT. Fence and rally lists are empty.
Wall time is passed in.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import development as mavlink

from autopilot.commander import Commander
from hauv import mission as msn

ITEM_TIMEOUT_S = 0.25  # between requests, as the spec's per-item timeout
RETRIES = 5
MISSION = mavlink.MAV_MISSION_TYPE_MISSION
MESSAGE_IDS = frozenset({  # what on_message takes
    mavlink.MAVLINK_MSG_ID_MISSION_COUNT, mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT,
    mavlink.MAVLINK_MSG_ID_MISSION_ITEM, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST,
    mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL, mavlink.MAVLINK_MSG_ID_MISSION_SET_CURRENT})
RESULT_OF_FIELD = {  # MissionError.field -> the precise MAV_MISSION_RESULT
    "command": mavlink.MAV_MISSION_UNSUPPORTED, "frame": mavlink.MAV_MISSION_UNSUPPORTED_FRAME,
    "param1": mavlink.MAV_MISSION_INVALID_PARAM1, "param2": mavlink.MAV_MISSION_INVALID_PARAM2,
    "param3": mavlink.MAV_MISSION_INVALID_PARAM3, "param4": mavlink.MAV_MISSION_INVALID_PARAM4,
    "x": mavlink.MAV_MISSION_INVALID_PARAM5_X, "y": mavlink.MAV_MISSION_INVALID_PARAM6_Y,
    "z": mavlink.MAV_MISSION_INVALID_PARAM7}


@dataclass
class Upload:
    addr: tuple
    sysid: int
    compid: int
    count: int
    items: list[msn.MissionItem | None] = field(default_factory=list)
    asked_at: float = 0.0
    tries: int = 0
    home_slot: bool = False

    @property
    def next_seq(self) -> int:
        return next((i for i, x in enumerate(self.items) if x is None), self.count)


def to_item(m, is_int: bool) -> msn.MissionItem:
    """A MISSION_ITEM_INT (x, y in degE7) or MISSION_ITEM (degrees) as the model's item, frame
    and all as sent (a loiter at 0, 0, 0 is "here": `hauv.mission.is_here`)."""
    k = 1e-7 if is_int else 1.0
    return msn.MissionItem(m.command, m.frame, m.param1, m.param2, m.param3, m.param4,
                           m.x * k, m.y * k, m.z, bool(m.autocontinue))


class MissionService:
    def __init__(self, commander: Callable[[], Commander],
                 send: Callable[[object, tuple | None], None],
                 say: Callable[[str, int], None],
                 accepted: Callable[[msn.Mission], None] | None = None) -> None:
        self._commander = commander  # the autopilot's current one (a restart makes another)
        self.send, self.say = send, say
        self.accepted = accepted  # told each mission that replaces the old one (to keep it)
        self.upload: Upload | None = None
        self._done: tuple | None = None  # the last finished upload: addr, count, ids, result

    @property
    def c(self) -> Commander:
        return self._commander()

    def on_message(self, m, addr, now: float) -> None:
        """One message of MESSAGE_IDS, addressed to this vehicle, from addr (now: wall s)."""
        mid = m.get_msgId()
        if mid == mavlink.MAVLINK_MSG_ID_MISSION_COUNT:
            self.on_count(m, addr, now)
        elif mid in (mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT, mavlink.MAVLINK_MSG_ID_MISSION_ITEM):
            self.on_item(m, addr, now, is_int=mid == mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT)
        elif mid == mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST:
            self.on_request_list(m, addr)
        elif mid in (mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT,
                     mavlink.MAVLINK_MSG_ID_MISSION_REQUEST):
            self.on_request(m, addr)
        elif mid == mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL:
            self.on_clear_all(m, addr)
        elif mid == mavlink.MAVLINK_MSG_ID_MISSION_SET_CURRENT:
            _, why = self.set_current(m.seq)
            if why:
                self.say(why, mavlink.MAV_SEVERITY_WARNING)

    # upload
    def on_count(self, m, addr, now: float) -> None:
        if m.mission_type != MISSION:  # no fence or rally here: only an empty one is taken
            result = mavlink.MAV_MISSION_ACCEPTED if m.count == 0 else \
                mavlink.MAV_MISSION_UNSUPPORTED
            self._ack(addr, m, result, m.mission_type)
            return
        if self.upload is not None and self.upload.addr != addr:  # one upload at a time
            self._ack(addr, m, mavlink.MAV_MISSION_DENIED)
            self.say("Mission: refused: another ground station is uploading one",
                     mavlink.MAV_SEVERITY_WARNING)
            return
        if m.count == 0:
            self._finish(addr, m.get_srcSystem(), m.get_srcComponent(), [])
            return
        if m.count > msn.MAX_ITEMS:
            self._ack(addr, m, mavlink.MAV_MISSION_NO_SPACE)
            self.say(f"Mission: {m.count} items, at most {msn.MAX_ITEMS}",
                     mavlink.MAV_SEVERITY_WARNING)
            return
        self.upload = Upload(addr, m.get_srcSystem(), m.get_srcComponent(), m.count,
                             [None] * m.count)
        self._request(now)

    def _request(self, now: float) -> None:
        up = self.upload
        assert up is not None
        up.asked_at = now
        self.send(mavlink.MAVLink_mission_request_int_message(
            up.sysid, up.compid, up.next_seq, MISSION), up.addr)

    def on_item(self, m, addr, now: float, is_int: bool) -> None:
        up = self.upload
        done = self._done
        if (up is None and done is not None and m.mission_type == MISSION
                and done[0] == addr and m.seq == done[1] - 1):
            # the last item again: its ACK was lost on the way; say the same again
            self._send_ack(addr, done[2], done[3], done[4])
            return
        if m.mission_type != MISSION or up is None or addr != up.addr:
            return  # not part of an upload in progress: nothing to change
        seq = m.seq
        if seq != up.next_seq:  # out of order or a repeat: ask again for the one we need
            self._request(now)
            return
        item = to_item(m, is_int)
        if item.command not in msn.COMMAND_NAMES:
            self.upload = None
            self._ack(addr, m, mavlink.MAV_MISSION_UNSUPPORTED)
            self.say(f"Mission: item {seq}: command {item.command} is not supported",
                     mavlink.MAV_SEVERITY_WARNING)
            return
        up.items[seq] = item
        if seq == 0:
            up.home_slot = bool(m.current)  # ArduPilot's home slot comes flagged current
        up.tries = 0
        if up.next_seq < up.count:
            self._request(now)
            return
        self.upload = None
        items = [x for x in up.items if x is not None]
        result = self._finish(addr, up.sysid, up.compid, items, home_slot=up.home_slot)
        self._done = (addr, up.count, up.sysid, up.compid, result)

    def _finish(self, addr, sysid: int, compid: int, items: list[msn.MissionItem],
                home_slot: bool = False) -> int:
        """Validate and take the mission; send and return the MISSION_ACK's result."""
        try:
            flown, home_slot = msn.split_home_slot(items, home_slot)
            try:
                mission = msn.validate(flown, self.c.site)
            except msn.MissionError as exc:
                if home_slot and exc.seq is not None:  # named as the uploader numbers it
                    raise msn.MissionError(exc.seq + 1, exc.reason, exc.field) from None
                raise
            mission = dataclasses.replace(mission, home_slot=home_slot)
        except msn.MissionError as exc:
            result = RESULT_OF_FIELD.get(exc.field, mavlink.MAV_MISSION_INVALID) \
                if exc.seq is not None else mavlink.MAV_MISSION_ERROR
            self._send_ack(addr, sysid, compid, result)
            self.say(f"Mission refused: {exc}", mavlink.MAV_SEVERITY_WARNING)
            return result
        r = self.c.set_mission(mission)
        if not r.ok:
            self._send_ack(addr, sysid, compid, mavlink.MAV_MISSION_DENIED)
            self.say(r.reason, mavlink.MAV_SEVERITY_WARNING)
            return mavlink.MAV_MISSION_DENIED
        if self.accepted is not None:  # kept (the state dir) before the ACK says it is taken:
            self.accepted(mission)  # a kill between the two must not lose an acknowledged one
        self._send_ack(addr, sysid, compid, mavlink.MAV_MISSION_ACCEPTED)
        slot = ", after a home slot (ArduPilot layout; not flown)" if home_slot else ""
        self.say(f"Mission: {len(mission)} items{slot}", mavlink.MAV_SEVERITY_INFO)
        return mavlink.MAV_MISSION_ACCEPTED

    def poll(self, now: float) -> None:
        """Ask again for a late item; drop an upload that has stalled."""
        up = self.upload
        if up is None or now - up.asked_at < ITEM_TIMEOUT_S:
            return
        if up.tries >= RETRIES:
            self.upload = None
            self._send_ack(up.addr, up.sysid, up.compid, mavlink.MAV_MISSION_OPERATION_CANCELLED)
            self.say("Mission upload timed out; the old mission is kept",
                     mavlink.MAV_SEVERITY_WARNING)
            return
        up.tries += 1
        self._request(now)

    # download
    def on_request_list(self, m, addr) -> None:
        mission = self.c.mission
        count = len(mission) + mission.wire_offset if m.mission_type == MISSION else 0
        self.send(mavlink.MAVLink_mission_count_message(
            m.get_srcSystem(), m.get_srcComponent(), count, m.mission_type), addr)

    def on_request(self, m, addr) -> None:
        mission = self.c.mission
        k = mission.wire_offset
        if m.mission_type != MISSION or not 0 <= m.seq < len(mission) + k:
            self._ack(addr, m, mavlink.MAV_MISSION_INVALID_SEQUENCE, m.mission_type)
            return
        if m.seq < k:  # ArduPilot's home slot: home as it is now
            site = self.c.site
            lat, lon = msn.from_local(*self.c.home_ne_m, site)
            it = msn.MissionItem(msn.NAV_WAYPOINT, msn.FRAME_GLOBAL, 0.0, 0.0, 0.0, 0.0,
                                 lat, lon, site.surface_alt_amsl_m)
        else:
            it = _jump_shift(mission.items[m.seq - k], k)
        current = self.c.mission_seq + k
        if k and self.c.runner is None and self.c.mission_seq == 0:
            current = 0  # not started: ArduPilot's files flag home current
        self.send(mavlink.MAVLink_mission_item_int_message(
            m.get_srcSystem(), m.get_srcComponent(), m.seq, it.frame, it.command,
            int(m.seq == current), int(it.autocontinue), it.param1, it.param2,
            it.param3, it.param4, _deg_e7(it.lat_deg), _deg_e7(it.lon_deg), it.alt_m,
            MISSION), addr)

    def on_clear_all(self, m, addr) -> None:
        if m.mission_type not in (MISSION, mavlink.MAV_MISSION_TYPE_ALL):  # fence, rally:
            # empty already
            self._ack(addr, m, mavlink.MAV_MISSION_ACCEPTED, m.mission_type)
            return
        r = self.c.set_mission(msn.Mission())
        if r.ok and self.accepted is not None:  # kept before the ACK, as an upload
            self.accepted(self.c.mission)
        self._ack(addr, m, mavlink.MAV_MISSION_ACCEPTED if r.ok else mavlink.MAV_MISSION_DENIED)
        if not r.ok:
            self.say(r.reason, mavlink.MAV_SEVERITY_WARNING)

    def set_current(self, seq: float) -> tuple[bool, str]:
        """MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT (seq as on the wire)."""
        k = self.c.mission.wire_offset
        if not (math.isfinite(seq) and k <= seq < len(self.c.mission) + k):
            what = "is home, not flown" if math.isfinite(seq) and 0 <= seq < k else "is not"
            return False, f"Mission: item {seq:g} {what} (items {k}..{len(self.c.mission) + k - 1})"
        index = int(seq) - k
        self.c.mission_seq = index
        if self.c.runner is not None:
            self.c.runner.go_to(index)
        return True, ""

    def _ack(self, addr, m, result: int, mission_type: int = MISSION) -> None:
        self._send_ack(addr, m.get_srcSystem(), m.get_srcComponent(), result, mission_type)

    def _send_ack(self, addr, sysid: int, compid: int, result: int,
                  mission_type: int = MISSION) -> None:
        self.send(mavlink.MAVLink_mission_ack_message(sysid, compid, result, mission_type),
                  addr)


def _jump_shift(item: msn.MissionItem, by: int) -> msn.MissionItem:
    """A DO_JUMP renumbered by `by` (into ArduPilot's layout); other items as they are."""
    if item.command != msn.DO_JUMP:
        return item
    return dataclasses.replace(item, param1=item.param1 + by)


def _deg_e7(deg: float) -> int:
    """Degrees as MISSION_ITEM_INT's degE7; a coordinate no position can have (NaN, or
    beyond int32: only in an item that flies to none, which validation let through) is 0, as
    the protocol has unused x and y."""
    x = deg * 1e7 if math.isfinite(deg) else 0.0
    return round(x) if -2 ** 31 <= x < 2 ** 31 else 0
