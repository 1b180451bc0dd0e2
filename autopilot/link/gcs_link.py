"""The ground-station link: identity and heartbeat, commands and modes (by number and by
standard mode, with AVAILABLE_MODES for names), pilot input, GUIDED targets, parameters
(autopilot.link.param_service), missions (autopilot.link.missions), telemetry streams
(autopilot.link.telemetry) and message requests. Over UDP to 127.0.0.1:14550 and 14540 (and
--out URLs), and to whoever talks to it.

MAVLink FTP is answered by a read-only server of the component metadata files
(autopilot.link.ftp); REQUEST_MESSAGE 397 by COMPONENT_METADATA naming them (a request of
a stream with nothing to send now, no valid position or no floor in sight, is refused as
TEMPORARILY_REJECTED). External
navigation (ODOMETRY, VISION_*, GPS_INPUT, DISTANCE_SENSOR) from a component of this vehicle
(its system id: a companion computer) goes to autopilot.link.extnav. A TIMESYNC request (tc1 0) is
answered as PX4 answers it: tc1 the vehicle's time in ns (the sim clock; before the first
frame, the time since the link started), ts1 echoed; one with tc1 set answers someone else's.
The heartbeat runs on the wall clock (ground stations time out on it); the streams run on the
sim clock, so in lockstep they come as fast as the sim runs. The telemetry after a tick (the
streams, each at its own phase, and what shows at once: a mode, an arming, a mission item, a
rotor wetting, home) runs on even frames only, the odd ones being the autopilot's own slow
groups, so a change shows within 5 ms of sim time; what it sends goes to each destination in
one datagram of several messages (split past BUNDLE_B), as PX4 fills a UDP buffer. The answers
to requests go at once, each in its own datagram. Garbage and messages for other
systems are dropped, never fatal. Dialect: development (common plus the standard modes). With a
key, messages are signed and only read-only ones taken unsigned (autopilot.link.signing), the
others answered as refused.

The identity (MAV_IDENTITY, fixed for the run as the parameter table is) says what the vehicle
presents itself as: generic (MAV_AUTOPILOT_GENERIC, the registry's numbers and names) or px4
(MAV_AUTOPILOT_PX4, PX4's custom_mode and names in the heartbeat, CURRENT_MODE and
AVAILABLE_MODES, PX4's version number in AUTOPILOT_VERSION: hauv.modes). A mode change shows in
a HEARTBEAT at once (QGroundControl's PX4 plugin checks the heartbeat, not an ack).

For a benchmark: `sock` takes any transport in place of the UDP socket, and `stage_timer`
is told the wall seconds of the telemetry sent after each tick.
"""

from __future__ import annotations

import contextlib
import functools
import math
import socket
import struct
import time
from collections.abc import Callable

from pymavlink.dialects.v20 import development as mavlink

from autopilot import failsafe as fs
from autopilot.link import commands, extnav, ftp, signing, telemetry
from autopilot.link.missions import MESSAGE_IDS, MissionService
from autopilot.link.param_service import ParamService, param_name
from autopilot.link.sim_link import Transport
from autopilot.loop import Autopilot, TickOutput
from autopilot.statedir import StateDir
from hauv import modes
from hauv.datagram import DatagramParser

COMPID = 1  # the autopilot; the system id is MAV_SYS_ID, read at start
PEER_TIMEOUT_S = 10.0  # forget a ground station silent this long (wall clock)
# a datagram is read up to this many bytes (about 29 MAVLink 2 frames of 280), the rest dropped
# as a short receive buffer drops it: a 60 kB one took the link 100 ms to parse, between frames
MAV_TYPES = ((2, mavlink.MAV_TYPE_COAXIAL), (3, mavlink.MAV_TYPE_TRICOPTER),
             (4, mavlink.MAV_TYPE_QUADROTOR), (6, mavlink.MAV_TYPE_HEXAROTOR),
             (8, mavlink.MAV_TYPE_OCTOROTOR), (10, mavlink.MAV_TYPE_DECAROTOR),
             (12, mavlink.MAV_TYPE_DODECAROTOR), (16, mavlink.MAV_TYPE_DODECAROTOR))  # by rotors
MAX_DATAGRAM_B = 8192
BUNDLE_B = 1400  # a telemetry datagram's most bytes (PX4 fills a UDP buffer so): under an MTU
MAX_PEERS = 16  # ground stations answered at once besides --out (a flood of senders is capped)
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                | ftp.CAPABILITY)
GLOBAL_FRAMES = frozenset({mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                           mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                           mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                           mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})
INT32_MAX = 2 ** 31 - 1  # COMMAND_INT x, y: not given
GUIDED_ITEM = 2  # MISSION_ITEM current = 2: a GUIDED target, not part of an upload
VERSION = (0, 1, 0)  # AUTOPILOT_VERSION's flight_sw_version under generic: ours
PX4_VERSION = (1, 15, 0)  # under px4: the PX4 release whose behaviour is presented
AUTOPILOT = {modes.GENERIC: mavlink.MAV_AUTOPILOT_GENERIC, modes.PX4: mavlink.MAV_AUTOPILOT_PX4}


def sw_version(major: int, minor: int, patch: int,
               kind: int = mavlink.FIRMWARE_VERSION_TYPE_DEV) -> int:
    """flight_sw_version as PX4 packs it: major << 24 | minor << 16 | patch << 8 | type."""
    return major << 24 | minor << 16 | patch << 8 | kind


def parse_udp(url: str) -> tuple[str, int]:
    """'udp:HOST:PORT' or 'udpout:HOST:PORT' -> (HOST, PORT); ValueError otherwise."""
    scheme, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if scheme not in ("udp", "udpout") or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"expected udp:HOST:PORT, got {url!r}")
    return host or "127.0.0.1", int(port)


class GcsLink:
    def __init__(self, ap: Autopilot, outs: list[tuple[str, int]],
                 bind: tuple[str, int] = ("127.0.0.1", 0),
                 state: StateDir | None = None, key: bytes | None = None,
                 sock: Transport | None = None) -> None:
        """sock: where datagrams go instead of a UDP socket bound to bind (not opened then)."""
        self.ap = ap
        self.table = ap.params  # the one parameter table: what a PARAM_SET sets
        self.state = state
        if sock is None:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(bind)
            sock.setblocking(False)
        self.sock = sock
        self.stage_timer: Callable[[str, float], None] | None = None  # ("telemetry", wall s)
        self.sysid = int(ap.v["MAV_SYS_ID"])  # fixed for the run, as PX4's (a set: next start)
        self.identity = self.table.identity  # fixed for the run, as the names the table serves
        self._generic = self.identity == modes.GENERIC
        self.mav = mavlink.MAVLink(None, srcSystem=self.sysid, srcComponent=COMPID)
        self.mav.robust_parsing = True
        self._parser = DatagramParser(self.mav)
        self.signing = signing.Guard(self.mav, key) if key is not None else None
        self.outs = list(outs)
        self.peers: dict[tuple[str, int], float] = {}  # address -> last heard (wall s)
        self.mirror: tuple[str, int] | None = None  # gets a copy of what ground stations send
        self.bad_datagrams = 0
        self.unsendable = 0  # messages dropped because a field did not fit its type
        self._next_hb = 0.0
        self.streams = telemetry.Streams()
        self.missions = MissionService(lambda: ap.commander, lambda msg, to: self._send(msg, to=to),
                                       self.statustext, self._keep_mission)
        self.params = ParamService(self.table, state, self._send, self.statustext)
        self.ftp = ftp.FtpServer(self.table)
        self._reached_sent = 0
        self._boot_ns = time.monotonic_ns()  # TIMESYNC's clock until the sim clock runs
        self._seen_state: tuple[bool, int, int] = (False, -1, 0)
        self._seen_wet: list[bool] = []  # the rotors' media last sent (WET, MEDIUM)
        self._seen_home: tuple[float, float] | None = None  # home last sent
        self._gcs_heard: float | None = None  # clock() of the last GCS heartbeat
        self.clock = time.monotonic  # the GCS link failsafe's wall clock (s)
        self._seen_mission: tuple[int, int, int] | None = None
        self._text_id = 0
        self._last_refusal = ("", 0.0)
        self._bundle: list[bytes] | None = None  # while telemetry runs: what it sends
        ap.commander.listeners.append(self.statustext)

    @property
    def address(self) -> tuple[str, int]:
        """The address ground stations reach (of a socket; a transport may have none)."""
        return self.sock.getsockname()  # type: ignore[attr-defined]

    def close(self) -> None:
        self.sock.close()

    # sending
    def _send(self, msg, to: tuple[str, int] | None = None) -> None:
        """msg to `to`, or to every out and ground station (while the telemetry of a frame
        runs: in its datagram)."""
        try:
            data = msg.pack(self.mav)
        except (struct.error, OverflowError, ValueError):  # a field beyond its type: an
            self.unsendable += 1  # estimate gone wild (1e21 m) is not worth a crash
            return
        if to is None and self._bundle is not None:
            self._bundle.append(data)
            return
        for addr in ([to] if to else self._everyone()):
            with contextlib.suppress(OSError):
                self.sock.sendto(data, addr)

    def _everyone(self) -> list[tuple[str, int]]:
        """The outs, and the ground stations heard from that are not among them."""
        outs = self.outs
        return [*outs, *(p for p in self.peers if p not in outs)] if self.peers else outs

    def _flush(self, packed: list[bytes]) -> None:
        """Messages to everyone, as few datagrams of at most BUNDLE_B bytes as hold them whole
        (ground stations parse a datagram as a stream of messages)."""
        datagrams, size = [], 0
        for data in packed:
            if not datagrams or size + len(data) > BUNDLE_B:
                datagrams.append([data])
                size = len(data)
            else:
                datagrams[-1].append(data)
                size += len(data)
        joined = [parts[0] if len(parts) == 1 else b"".join(parts) for parts in datagrams]
        sendto = self.sock.sendto
        for addr in self._everyone():
            for data in joined:
                with contextlib.suppress(OSError):
                    sendto(data, addr)

    @functools.cached_property
    def mav_type(self) -> int:
        """HEARTBEAT type: the multirotor of the vehicle's rotor count (MAVProxy and QGC name
        a vehicle's frame, and MAVProxy its modes, by it), the next larger where MAVLink has
        none of that count."""
        n = len(self.ap.geom)
        return next(t for k, t in MAV_TYPES if n <= k)

    def custom_mode(self) -> int:
        """HEARTBEAT.custom_mode of the mode now, as the identity numbers it."""
        c = self.ap.commander
        if self._generic:
            return c.mode.number
        return modes.custom_mode(c.mode, self.identity, c.taking_off)

    def heartbeat(self) -> None:
        c = self.ap.commander
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if c.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        status = self._status()
        number = self.custom_mode()
        self._send(mavlink.MAVLink_heartbeat_message(
            self.mav_type, AUTOPILOT[self.identity], base, number, status, 3))
        self._seen_state = (c.armed, number, status)

    def _status(self) -> int:
        """HEARTBEAT system_status: EMERGENCY or CRITICAL while a failsafe is active."""
        f = self.ap.failsafes
        if f.active:
            return mavlink.MAV_STATE_EMERGENCY if f.grave else mavlink.MAV_STATE_CRITICAL
        return mavlink.MAV_STATE_ACTIVE if self.ap.commander.armed else mavlink.MAV_STATE_STANDBY

    def statustext(self, text: str, severity: int = mavlink.MAV_SEVERITY_INFO,
                   to: tuple[str, int] | None = None) -> None:
        """STATUSTEXT; a text over 50 bytes goes in chunks sharing an id (MAVLink 2)."""
        data = text.encode("utf-8", "replace")
        if len(data) <= 50:
            self._send(mavlink.MAVLink_statustext_message(severity, data), to=to)
            return
        self._text_id = self._text_id % 65535 + 1
        chunks = [data[i:i + 50] for i in range(0, len(data), 50)]
        if len(chunks[-1]) == 50:
            chunks.append(b"")  # a full last chunk needs an empty one to end the text
        for seq, chunk in enumerate(chunks):
            self._send(mavlink.MAVLink_statustext_message(severity, chunk, self._text_id, seq),
                       to=to)

    # the clocks
    def wall(self, now: float | None = None) -> None:
        """Call often: the 1 Hz heartbeat, mission upload timeouts, forgetting silent ground
        stations (now: wall-clock seconds, monotonic)."""
        now = time.monotonic() if now is None else now
        self.missions.poll(now)
        if now >= self._next_hb:
            self._next_hb = now + 1.0
            self.heartbeat()
            if fs.SIM in self.ap.failsafes.active and self.ap.state is not None:
                for msg in telemetry.sys_status(self.ap):  # no ticks, so no streams: say it
                    self._send(msg)
            for p in [p for p, t in self.peers.items() if now - t > PEER_TIMEOUT_S]:
                del self.peers[p]

    def after_tick(self, _out: TickOutput) -> None:
        """Call after each tick: on even frames (the odd ones are the autopilot's own slow
        groups), the streams due on the sim clock, each at its own phase, and a changed mode,
        mission item, medium or home, all in one datagram per destination (split past
        BUNDLE_B)."""
        ap = self.ap
        if ap.frame % 2 or ap.state is None:
            return
        if ap.trace is not None:
            ap.trace(ap.frame, "telemetry")
        timer = self.stage_timer
        t0 = 0.0 if timer is None else time.perf_counter()
        self._bundle = []
        try:
            self._telemetry()
        finally:  # what was built goes, even if a builder raised
            packed, self._bundle = self._bundle, None
            if packed:
                self._flush(packed)
        if timer is not None:
            timer("telemetry", time.perf_counter() - t0)

    def _telemetry(self) -> None:
        ap, c = self.ap, self.ap.commander
        heard = self._gcs_heard
        ap.gcs_silent_s = None if heard is None else self.clock() - heard
        # the mission's news before the state's: a landing that ends the mission says its
        # last item reached and the mission complete, then disarmed (a ground station that
        # stops listening at the disarm has heard them)
        progress = telemetry.mission_progress(ap)
        if progress[:3] != self._seen_mission:  # a new item, mission or state shows at once
            self._seen_mission = progress[:3]
            self._send(telemetry.mission_current(ap, progress))
        runner = c.runner
        if runner is not None and runner.reached_total != self._reached_sent:
            new = min(runner.reached_total - self._reached_sent, len(runner.reached))
            for seq in list(runner.reached)[-new:] if new > 0 else []:
                self._send(mavlink.MAVLink_mission_item_reached_message(
                    seq + c.mission.wire_offset))
            self._reached_sent = runner.reached_total
        if self._seen_state != (c.armed, self.custom_mode(), self._status()):
            self.heartbeat()  # an arm, disarm, mode change or failsafe shows at once
            for msg in telemetry.current_mode(ap):
                self._send(msg)
        if ap.wet != self._seen_wet:  # a rotor wetting or drying shows at once (crossings
            self._seen_wet = list(ap.wet)  # last tenths of a second: 5 Hz would blur them)
            for msg in telemetry.medium(ap):
                self._send(msg)
        if c.home_ne_m is not self._seen_home:  # a DO_SET_HOME shows at once (PX4 does)
            self._seen_home = c.home_ne_m
            for msg in telemetry.home_position(ap):
                self._send(msg)
        for msg in self.streams.due(ap, ap.state.time_s):
            self._send(msg)

    def time_ns(self) -> int:
        """The vehicle's time for TIMESYNC, ns, never 0: the sim clock, or before the first
        frame the monotonic time since the link started."""
        st = self.ap.state
        ns = round(st.time_s * 1e9) if st is not None else time.monotonic_ns() - self._boot_ns
        return max(1, ns)

    def timesync(self, m):
        """The answer to TIMESYNC request m: tc1 our time, ts1 echoed, addressed to its sender
        where the dialect has the target fields (MAVLink 2 extensions)."""
        cls = mavlink.MAVLink_timesync_message
        if "target_system" in cls.fieldnames:
            return cls(self.time_ns(), m.ts1, m.get_srcSystem(), m.get_srcComponent())
        return cls(self.time_ns(), m.ts1)

    def autopilot_version(self):
        """AUTOPILOT_VERSION: ours under generic (0.1.0, packed 0x00010000), PX4's under px4
        (1.15.0 dev, as PX4 packs it: QGroundControl warns below 1.4.1)."""
        version = (sw_version(*PX4_VERSION) if self.identity == modes.PX4
                   else VERSION[0] << 24 | VERSION[1] << 16 | VERSION[2] << 8)
        return mavlink.MAVLink_autopilot_version_message(
            CAPABILITIES, version, 0, 0, 0, b"hauv\0\0\0\0", b"\0" * 8, b"\0" * 8,
            0, 0, 0, [0] * 18)

    # receiving
    def handle(self, data: bytes, addr: tuple) -> None:
        """One datagram from a ground station (its first MAX_DATAGRAM_B bytes)."""
        bad = len(data) > MAX_DATAGRAM_B
        if bad:
            data = data[:MAX_DATAGRAM_B]
        msgs = self._parser.messages(data)
        if msgs is None:
            msgs, bad = [], True
        leftover = self._parser.leftover  # a frame cut short: a datagram holds whole ones
        good = [m for m in msgs if m.get_type() != "BAD_DATA"]
        if bad or len(good) < len(msgs) or leftover:
            self.bad_datagrams += 1
        msgs = good
        if msgs and self.mirror is not None:  # the uplink, for a two-way tlog
            with contextlib.suppress(OSError):
                self.sock.sendto(data, self.mirror)
        if self.signing is not None:
            msgs, refused = self.signing.admit(good)
            for m in refused:
                if self._for_us(m):
                    self._answer(self.signing.refuse(m, addr), m, addr)
        if msgs:  # a ground station: answer it from now on
            if addr not in self.peers and len(self.peers) >= MAX_PEERS:
                del self.peers[min(self.peers, key=self.peers.__getitem__)]  # the stalest
            self.peers[addr] = time.monotonic()
        for m in msgs:
            try:
                self._dispatch(m, addr)
            except (ValueError, TypeError, OverflowError):
                self.bad_datagrams += 1  # a field the handler could not take: dropped

    def _answer(self, r: signing.Refusal | None, m, addr) -> None:
        """The refusal owed to the sender of message m, which the signing guard refused."""
        if r is None:
            return
        if r.ack is not None:
            self._send(r.ack, to=addr)
        if r.param_id is not None:
            self.params.in_force(m, addr)  # and PARAM_ERROR PERMISSION_DENIED
        if r.warning is not None:
            self.statustext(r.warning, mavlink.MAV_SEVERITY_WARNING, to=addr)

    def _for_us(self, m, component: bool = True) -> bool:
        if getattr(m, "target_system", self.sysid) not in (0, self.sysid):
            return False
        return not component or getattr(m, "target_component", COMPID) in (0, COMPID)

    def _dispatch(self, m, addr) -> None:
        st = self.ap.state
        mid = m.get_msgId()
        if mid == mavlink.MAVLINK_MSG_ID_HEARTBEAT and m.type == mavlink.MAV_TYPE_GCS:
            if self.signing is None or m.get_signed():  # a watcher without the key cannot
                self._gcs_heard = self.clock()  # hide the loss of the operator's link
        elif mid in (mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT):
            if not self._for_us(m):
                return
            frame = None
            if mid == mavlink.MAVLINK_MSG_ID_COMMAND_LONG:
                p = [m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7]
            else:
                frame = m.frame
                k = 1e-7 if frame in GLOBAL_FRAMES else 1e-4  # degE7, or local metres * 1e4
                p = [m.param1, m.param2, m.param3, m.param4,
                     math.nan if m.x == INT32_MAX else m.x * k,
                     math.nan if m.y == INT32_MAX else m.y * k, m.z]
            link_level = self._link_command(m.command, p, addr)
            if link_level is not None:
                result, why = link_level
            elif st is None:
                result, why = mavlink.MAV_RESULT_TEMPORARILY_REJECTED, "No sensor data yet"
            else:
                result, why = commands.command(self.ap.commander, st, m.command, p, frame)
            self._send(mavlink.MAVLink_command_ack_message(m.command, result, 0, 0,
                                                           m.get_srcSystem(),
                                                           m.get_srcComponent()), to=addr)
            severity = (mavlink.MAV_SEVERITY_INFO if why == "PreArm: checks passed"
                        else mavlink.MAV_SEVERITY_WARNING)
            for line in why.splitlines():
                self.statustext(line, severity)
            self.after_command()
        elif mid in MESSAGE_IDS and self._for_us(m):
            if getattr(m, "current", 0) == GUIDED_ITEM and getattr(m, "mission_type", 0) == 0:
                ok, why = commands.guided_item(self.ap.commander, st, m)
                self._send(mavlink.MAVLink_mission_ack_message(
                    m.get_srcSystem(), m.get_srcComponent(),
                    mavlink.MAV_MISSION_ACCEPTED if ok else mavlink.MAV_MISSION_ERROR, 0),
                    to=addr)
                if why:
                    self.statustext(why, mavlink.MAV_SEVERITY_WARNING)
            else:
                self.missions.on_message(m, addr, time.monotonic())
        elif mid == mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST and self._for_us(m):
            self.params.on_request_list(addr)
        elif mid == mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ and self._for_us(m):
            self.params.on_request_read(m, addr)
        elif mid == mavlink.MAVLINK_MSG_ID_PARAM_SET and self._for_us(m):
            version = self.table.version
            self.params.on_set(m, addr)
            if self.table.version != version:  # taken: the same value's other names too
                for name in self.table.sharing(param_name(m.param_id)):
                    self._send(self.params.value_message(self.table.index(name)))
        elif mid == mavlink.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL and self._for_us(m):
            for reply in self.ftp.handle(m):
                self._send(reply, to=addr)
        elif mid == mavlink.MAVLINK_MSG_ID_REQUEST_DATA_STREAM and self._for_us(m):
            if m.req_stream_id == mavlink.MAV_DATA_STREAM_ALL:
                self.streams.set_all(m.req_message_rate, bool(m.start_stop))
        elif mid == mavlink.MAVLINK_MSG_ID_TIMESYNC and m.tc1 == 0 and self._for_us(m):
            self._send(self.timesync(m), to=addr)  # tc1 != 0: a reply to another's request
        elif st is None:
            return
        elif mid == mavlink.MAVLINK_MSG_ID_SET_MODE and self._for_us(m, component=False):
            result, why = commands.set_mode(self.ap.commander, st, m.base_mode, m.custom_mode)
            # ArduPilot answers SET_MODE with a COMMAND_ACK for command 11; clients wait on it
            self._send(mavlink.MAVLink_command_ack_message(mavlink.MAVLINK_MSG_ID_SET_MODE,
                                                           result, 0, 0, m.get_srcSystem(),
                                                           m.get_srcComponent()), to=addr)
            if why:
                self.statustext(why, mavlink.MAV_SEVERITY_WARNING)
            self.after_command()
        elif mid in extnav.MESSAGE_IDS and m.get_srcSystem() == self.sysid:
            extnav.on_message(self.ap, m)  # a companion's (a component of this vehicle)
        elif mid == mavlink.MAVLINK_MSG_ID_MANUAL_CONTROL and m.target in (0, self.sysid):
            commands.manual_control(self.ap.commander, st, m)
        elif (mid in (mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED,
                      mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT)
              and self._for_us(m)):
            target = (commands.position_target_local
                      if mid == mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED
                      else commands.position_target_global)
            _, why = target(self.ap.commander, st, m)
            now = time.monotonic()
            if why and (why != self._last_refusal[0] or now - self._last_refusal[1] > 2.0):
                self._last_refusal = (why, now)  # setpoints stream: say it once in a while
                self.statustext(why, mavlink.MAV_SEVERITY_WARNING)

    def _link_command(self, cmd: int, p: list[float], addr) -> tuple[int, str] | None:
        """Commands the link answers itself (messages, intervals, standard modes); None for
        the commander's."""
        ok, no = mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_DENIED
        if cmd in (mavlink.MAV_CMD_REQUEST_MESSAGE,
                   mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES):
            want = mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION \
                if cmd == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES else p[0]
            if not math.isfinite(want):
                return no, "Request: message id not finite"
            want = int(want)
            if want == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
                self.heartbeat()  # a ground station need not wait for the 1 Hz one
                return ok, ""
            if want == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
                msgs = [self.autopilot_version()]
            elif want == mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES:
                idx = int(p[1]) if math.isfinite(p[1]) and 0 <= p[1] <= 255 else 0
                msgs = telemetry.available_modes(idx, self.identity)
            elif want in ftp.REQUESTABLE:
                msgs = self.ftp.request(want)
            elif want in telemetry.ON_REQUEST:
                if self.ap.state is None and want not in telemetry.STATELESS:
                    return mavlink.MAV_RESULT_TEMPORARILY_REJECTED, "No sensor data yet"
                msgs = self.streams.build(want, self.ap)
                if not msgs:  # nothing to say now: no valid position, no floor in sight
                    return mavlink.MAV_RESULT_TEMPORARILY_REJECTED, ""
            else:
                return mavlink.MAV_RESULT_UNSUPPORTED, ""
            for msg in msgs:
                self._send(msg, to=addr)
            return ok, ""
        if cmd == mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN:  # param1: 0 nothing, 1 reboot
            if p[0] == 0.0:
                return ok, ""
            if p[0] != 1.0:
                return mavlink.MAV_RESULT_UNSUPPORTED, "Reboot: only a reboot (param1 1)"
            if self.ap.commander.armed:
                return no, "Reboot: disarm first"
            self.ap.restart("Rebooting")
            return ok, ""
        if cmd == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
            good, why = self.missions.set_current(p[0])
            return (ok, "") if good else (no, why)
        if cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            if not math.isfinite(p[0]) or not self.streams.set_interval(int(p[0]), p[1]):
                return no, "Interval: not a stream this autopilot sends"
            return ok, ""
        if cmd == mavlink.MAV_CMD_DO_SET_STANDARD_MODE:
            st = self.ap.state
            if st is None or not math.isfinite(p[0]):
                return mavlink.MAV_RESULT_TEMPORARILY_REJECTED, "No sensor data yet"
            f = telemetry.mode_by_standard(int(p[0]), st.in_water, self.identity)
            if f is None:
                return no, f"Mode: no mode for standard mode {int(p[0])}"
            return commands.switch_to(self.ap.commander, st, f)
        return None

    def _keep_mission(self, mission) -> None:
        """An accepted mission goes to the state dir (atomically), if there is one."""
        if self.state is None:
            return
        try:
            self.state.save_mission(mission)
        except OSError as exc:
            self.statustext(f"Mission: accepted, not saved: {exc.strerror}",
                            mavlink.MAV_SEVERITY_ERROR)

    def after_command(self) -> None:
        """A HEARTBEAT at once if the command changed the arming, mode or status."""
        c = self.ap.commander
        if self._seen_state != (c.armed, self.custom_mode(), self._status()):
            self.heartbeat()

