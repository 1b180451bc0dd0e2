"""The ground-station link: heartbeat, commands and modes, pilot input, GUIDED targets, and the
core telemetry, over UDP to 127.0.0.1:14550 (and --gcs URLs) and to whoever talks to it.

This is the first part of the MAVLink services (issue 4 adds parameters, the mission protocol,
message intervals and the rest of the streams). The heartbeat runs on the wall clock (ground
stations time out on it); the streams run on the sim clock, so in lockstep they come as fast as
the sim runs. Garbage and messages for other systems are dropped, never fatal.
"""

from __future__ import annotations

import contextlib
import math
import socket
import time

from pymavlink.dialects.v20 import common as mavlink

from autopilot.link import commands
from autopilot.loop import Autopilot, TickOutput
from autopilot.modes.nav import VehicleState
from hauv import mission as msn

SYSID, COMPID = 1, 1
STREAMS_HZ = {"attitude": 10.0, "position": 5.0, "status": 1.0}
PEER_TIMEOUT_S = 10.0  # forget a ground station silent this long (wall clock)
WET_NAME = b"WET"  # NAMED_VALUE_INT: bit i set = rotor i in water (motor order)
MEDIUM_NAME = b"MEDIUM"  # NAMED_VALUE_INT: 0 air, 1 crossing, 2 water


def parse_udp(url: str) -> tuple[str, int]:
    """'udp:HOST:PORT' or 'udpout:HOST:PORT' -> (HOST, PORT); ValueError otherwise."""
    scheme, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if scheme not in ("udp", "udpout") or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"expected udp:HOST:PORT, got {url!r}")
    return host or "127.0.0.1", int(port)


class GcsLink:
    def __init__(self, ap: Autopilot, outs: list[tuple[str, int]],
                 bind: tuple[str, int] = ("127.0.0.1", 0)) -> None:
        self.ap = ap
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.mav = mavlink.MAVLink(None, srcSystem=SYSID, srcComponent=COMPID)
        self.mav.robust_parsing = True
        self.outs = list(outs)
        self.peers: dict[tuple[str, int], float] = {}  # address -> last heard (wall s)
        self.bad_datagrams = 0
        self._next_hb = 0.0
        self._due: dict[str, float] = dict.fromkeys(STREAMS_HZ, 0.0)
        self._boot_wall = time.monotonic()
        self._seen_state: tuple[bool, int] | None = None
        self._text_id = 0
        self._last_refusal = ("", 0.0)
        ap.commander.listeners.append(self._statustext)

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def close(self) -> None:
        self.sock.close()

    # sending
    def _send(self, msg, to: tuple[str, int] | None = None) -> None:
        data = msg.pack(self.mav)
        for addr in ([to] if to else [*self.outs, *(p for p in self.peers
                                                    if p not in self.outs)]):
            with contextlib.suppress(OSError):
                self.sock.sendto(data, addr)

    def heartbeat(self) -> None:
        c = self.ap.commander
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if c.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        status = mavlink.MAV_STATE_ACTIVE if c.armed else mavlink.MAV_STATE_STANDBY
        self._send(mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_OCTOROTOR, mavlink.MAV_AUTOPILOT_GENERIC, base, c.mode.number,
            status, 3))
        self._seen_state = (c.armed, c.mode.number)

    def _statustext(self, text: str, severity: int = mavlink.MAV_SEVERITY_INFO) -> None:
        """STATUSTEXT; a text over 50 bytes goes in chunks sharing an id (MAVLink 2)."""
        data = text.encode("utf-8", "replace")
        if len(data) <= 50:
            self._send(mavlink.MAVLink_statustext_message(severity, data))
            return
        self._text_id = self._text_id % 65535 + 1
        chunks = [data[i:i + 50] for i in range(0, len(data), 50)]
        if len(chunks[-1]) == 50:
            chunks.append(b"")  # a full last chunk needs an empty one to end the text
        for seq, chunk in enumerate(chunks):
            self._send(mavlink.MAVLink_statustext_message(severity, chunk, self._text_id, seq))

    # the clocks
    def wall(self) -> None:
        """Call often: the 1 Hz heartbeat, and forgetting silent ground stations."""
        now = time.monotonic()
        if now >= self._next_hb:
            self._next_hb = now + 1.0
            self.heartbeat()
            for p in [p for p, t in self.peers.items() if now - t > PEER_TIMEOUT_S]:
                del self.peers[p]

    def after_tick(self, _out: TickOutput) -> None:
        """Call after each tick: the streams due on the sim clock, and the commander's news."""
        ap, c = self.ap, self.ap.commander
        st = ap.state
        if st is None:
            return
        if self._seen_state != (c.armed, c.mode.number):
            self.heartbeat()  # an arm, disarm or mode change shows at once
        now = st.time_s
        due = self._due
        if now >= due["attitude"]:
            due["attitude"] = now + 1.0 / STREAMS_HZ["attitude"]
            self._attitude(st)
        if now >= due["position"]:
            due["position"] = now + 1.0 / STREAMS_HZ["position"]
            self._position(st)
        if now >= due["status"]:
            due["status"] = now + 1.0 / STREAMS_HZ["status"]
            self._status(st)

    def _ms(self, st: VehicleState) -> int:
        return int(st.time_s * 1000) & 0xFFFFFFFF

    def _attitude(self, st: VehicleState) -> None:
        att = self.ap.attitude
        if att is None:
            return
        from hauv.frames import euler_321
        roll, pitch, yaw = euler_321(*att.quat)
        p, q, r = att.rate_frd_rad_s
        self._send(mavlink.MAVLink_attitude_message(self._ms(st), roll, pitch, yaw, p, q, r))

    def _position(self, st: VehicleState) -> None:
        if not all(map(math.isfinite, (*st.pos_ne_m, *st.vel_ne_m_s, st.height_m,
                                       st.climb_m_s, st.yaw_rad))):
            return  # a broken estimate is not sent as numbers (SYS_STATUS will say why)
        c = self.ap.commander
        n, e = st.pos_ne_m
        vn, ve = st.vel_ne_m_s
        self._send(mavlink.MAVLink_local_position_ned_message(
            self._ms(st), n, e, -st.height_m, vn, ve, -st.climb_m_s))
        lat, lon = msn.from_local(n, e, c.site)
        self._send(mavlink.MAVLink_global_position_int_message(
            self._ms(st), round(lat * 1e7), round(lon * 1e7),
            round((c.site.surface_alt_amsl_m + st.height_m) * 1000), round(st.height_m * 1000),
            _i16(vn * 100), _i16(ve * 100), _i16(-st.climb_m_s * 100),
            round(math.degrees(st.yaw_rad) % 360.0 * 100) % 36000))
        wet = self.ap.wet
        bits = sum(1 << i for i, w in enumerate(wet) if w)
        medium = 2 if all(wet) else (1 if any(wet) else 0)
        self._send(mavlink.MAVLink_named_value_int_message(self._ms(st), WET_NAME, bits))
        self._send(mavlink.MAVLink_named_value_int_message(self._ms(st), MEDIUM_NAME, medium))

    def _status(self, st: VehicleState) -> None:
        c = self.ap.commander
        landed = (mavlink.MAV_LANDED_STATE_ON_GROUND if c.landed or not c.armed
                  else mavlink.MAV_LANDED_STATE_IN_AIR)
        self._send(mavlink.MAVLink_extended_sys_state_message(
            mavlink.MAV_VTOL_STATE_UNDEFINED, landed))
        self._send(mavlink.MAVLink_mission_current_message(c.mission_seq))

    # receiving
    def handle(self, data: bytes, addr: tuple) -> None:
        """One datagram from a ground station."""
        mav = self.mav
        try:
            msgs = mav.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - malformed input is counted, never fatal
            msgs = []
            self.bad_datagrams += 1
        leftover = len(mav.buf) - mav.buf_index  # a frame cut short: a datagram holds whole ones
        mav.buf, mav.buf_index = bytearray(), 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        good = [m for m in msgs if m.get_type() != "BAD_DATA"]
        if len(good) < len(msgs) or leftover:
            self.bad_datagrams += 1
        msgs = good
        if msgs:  # a ground station: answer it from now on
            self.peers[addr] = time.monotonic()
        for m in msgs:
            try:
                self._dispatch(m, addr)
            except (ValueError, TypeError, OverflowError):
                self.bad_datagrams += 1  # a field the handler could not take: dropped

    def _for_us(self, m, component: bool = True) -> bool:
        if getattr(m, "target_system", SYSID) not in (0, SYSID):
            return False
        return not component or getattr(m, "target_component", COMPID) in (0, COMPID)

    def _dispatch(self, m, addr) -> None:
        st = self.ap.state
        mid = m.get_msgId()
        if mid in (mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT):
            if not self._for_us(m):
                return
            if mid == mavlink.MAVLINK_MSG_ID_COMMAND_LONG:
                p = [m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7]
            else:
                p = [m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z]
            if st is None:
                result, why = mavlink.MAV_RESULT_TEMPORARILY_REJECTED, "No sensor data yet"
            else:
                result, why = commands.command(self.ap.commander, st, m.command, p)
            self._send(mavlink.MAVLink_command_ack_message(m.command, result, 0, 0,
                                                           m.get_srcSystem(),
                                                           m.get_srcComponent()), to=addr)
            if why:
                self._statustext(why, mavlink.MAV_SEVERITY_WARNING)
            self.after_command()
        elif st is None:
            return
        elif mid == mavlink.MAVLINK_MSG_ID_SET_MODE and self._for_us(m, component=False):
            result, why = commands.set_mode(self.ap.commander, st, m.base_mode, m.custom_mode)
            # ArduPilot answers SET_MODE with a COMMAND_ACK for command 11; clients wait on it
            self._send(mavlink.MAVLink_command_ack_message(mavlink.MAVLINK_MSG_ID_SET_MODE,
                                                           result, 0, 0, m.get_srcSystem(),
                                                           m.get_srcComponent()), to=addr)
            if why:
                self._statustext(why, mavlink.MAV_SEVERITY_WARNING)
            self.after_command()
        elif mid == mavlink.MAVLINK_MSG_ID_MANUAL_CONTROL and m.target in (0, SYSID):
            commands.manual_control(self.ap.commander, st, m)
        elif (mid == mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED
              and self._for_us(m)):
            _, why = commands.position_target_local(self.ap.commander, st, m)
            now = time.monotonic()
            if why and (why != self._last_refusal[0] or now - self._last_refusal[1] > 2.0):
                self._last_refusal = (why, now)  # setpoints stream: say it once in a while
                self._statustext(why, mavlink.MAV_SEVERITY_WARNING)

    def after_command(self) -> None:
        c = self.ap.commander
        if self._seen_state != (c.armed, c.mode.number):
            self.heartbeat()


def _i16(x: float) -> int:
    return max(-32768, min(32767, round(x)))
