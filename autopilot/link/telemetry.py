"""The telemetry streams a ground station gets by default, each message built from the
autopilot's estimate and state (never from the sim's truth), on the sim clock.

Rates follow PX4's and ArduPilot's defaults for a GCS link; SET_MESSAGE_INTERVAL changes one
(by message id), REQUEST_DATA_STREAM all of them (MAVProxy sends it). Each stream goes at its
own phase (Streams); the link checks them every other frame, so at 400 Hz no stream goes
faster than 200 Hz. The medium and each
rotor's wet state go as NAMED_VALUE_INT `MEDIUM` (0 air, 1 crossing, 2 water) and `WET` (bit i
set: motor i + 1 in water); SERVO_OUTPUT_RAW gives motors 1 to 16 as servo1..16 (0 past the
vehicle's rotor count). SYSTEM_TIME gives the sim clock as time_boot_ms and, as
time_unix_usec, the wall clock at the autopilot's start plus the sim clock (a lockstep run's
dates agree with its own clock, not with the wall's).

LOCAL_POSITION_NED and GLOBAL_POSITION_INT go while the horizontal position is valid, whatever
its source (GPS, an external aid, dead reckoning within DR_MAX_S: VehicleState.pos_valid), as
PX4 sends LOCAL_POSITION_NED only while xy_valid; otherwise neither is sent (a request of
either is refused as TEMPORARILY_REJECTED), and the height, climb and heading still go in
VFR_HUD, the loss in SYS_STATUS (GPS unhealthy) and ESTIMATOR_STATUS (POS_HORIZ_* cleared).
ESTIMATOR_STATUS (with NAMED_VALUE_INT `NAVSRC`, the sources in use) and DISTANCE_SENSOR (the
height above the floor while a DVL sees it) are autopilot.link.navstatus's.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import development as mavlink

from autopilot import failsafe as fs
from autopilot.link import navstatus
from hauv import media, modes
from hauv import mission as msn
from hauv.frames import euler_321
from hauv.media import AIR, MEDIUM_NUMBER, WATER
from hauv.modes import MODES

if TYPE_CHECKING:
    from autopilot.loop import Autopilot

UINT16_MAX = 65535
SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
           | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | mavlink.MAV_SYS_STATUS_SENSOR_GPS
           | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
           | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
           | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
           | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
           | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
           | mavlink.MAV_SYS_STATUS_AHRS
           | mavlink.MAV_SYS_STATUS_PREARM_CHECK)  # healthy: it would arm (MAVSDK's is_armable)
IMU = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
       | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE)
UNHEALTHY = {  # failsafe kind -> the SYS_STATUS bits it clears (a lost GCS has none to clear)
    fs.SIM: IMU,
    fs.BATT_LOW: mavlink.MAV_SYS_STATUS_SENSOR_BATTERY,
    fs.BATT_CRT: mavlink.MAV_SYS_STATUS_SENSOR_BATTERY,
    fs.FENCE_ALT: mavlink.MAV_SYS_STATUS_GEOFENCE,
    fs.FENCE_DEPTH: mavlink.MAV_SYS_STATUS_GEOFENCE,
    fs.CROSSING: mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL,
    fs.EKF: mavlink.MAV_SYS_STATUS_AHRS | mavlink.MAV_SYS_STATUS_SENSOR_GPS,
}


def _i16(x: float) -> int:
    return max(-32768, min(32767, round(x)))


def _ms(ap: Autopilot) -> int:
    return int(ap.state.time_s * 1000) & 0xFFFFFFFF  # type: ignore[union-attr]


def _finite(*xs: float) -> bool:
    return all(math.isfinite(x) for x in xs)


def attitude(ap: Autopilot) -> list:
    att = ap.attitude
    if att is None or not _finite(*att.quat):
        return []
    roll, pitch, yaw = euler_321(*att.quat)
    p, q, r = att.rate_frd_rad_s
    return [mavlink.MAVLink_attitude_message(_ms(ap), roll, pitch, yaw, p, q, r),
            mavlink.MAVLink_attitude_quaternion_message(_ms(ap), *att.quat, p, q, r,
                                                        [0.0, 0.0, 0.0, 0.0])]


def position(ap: Autopilot) -> list:
    st, c = ap.state, ap.commander
    n, e = st.pos_ne_m  # type: ignore[union-attr]
    vn, ve = st.vel_ne_m_s  # type: ignore[union-attr]
    if not st.pos_valid:  # type: ignore[union-attr]
        return []  # no position to show (VFR_HUD still has the height)
    if not _finite(n, e, vn, ve, st.height_m, st.climb_m_s, st.yaw_rad):  # type: ignore
        return []  # a broken estimate is not sent as numbers (SYS_STATUS says unhealthy)
    lat, lon = msn.from_local(n, e, c.site)
    h = st.height_m  # type: ignore[union-attr]
    return [
        mavlink.MAVLink_local_position_ned_message(_ms(ap), n, e, -h, vn, ve,
                                                   -st.climb_m_s),  # type: ignore
        mavlink.MAVLink_global_position_int_message(
            _ms(ap), round(lat * 1e7), round(lon * 1e7),
            round((c.site.surface_alt_amsl_m + h) * 1000), round(h * 1000),
            _i16(vn * 100), _i16(ve * 100), _i16(-st.climb_m_s * 100),  # type: ignore
            round(math.degrees(st.yaw_rad) % 360.0 * 100) % 36000)]  # type: ignore


def medium(ap: Autopilot) -> list:
    wet = ap.wet
    bits = sum(1 << i for i, w in enumerate(wet) if w)
    med = MEDIUM_NUMBER[media.of_rotors(wet)]
    return [mavlink.MAVLink_named_value_int_message(_ms(ap), b"WET", bits),
            mavlink.MAVLink_named_value_int_message(_ms(ap), b"MEDIUM", med)]


def vfr_hud(ap: Autopilot) -> list:
    st = ap.state
    out = ap.last_output
    if not _finite(*st.vel_ne_m_s, st.height_m, st.climb_m_s, st.yaw_rad):  # type: ignore
        return []
    throttle = 0 if out is None else round(100 * sum(out.commands) / len(out.commands))
    return [mavlink.MAVLink_vfr_hud_message(
        0.0, math.hypot(*st.vel_ne_m_s), round(math.degrees(st.yaw_rad)) % 360,  # type: ignore
        throttle, st.height_m, st.climb_m_s)]  # type: ignore[union-attr]


def gps_raw(ap: Autopilot) -> list:
    fix = ap.last_fix
    if fix is None:
        return [mavlink.MAVLink_gps_raw_int_message(0, mavlink.GPS_FIX_TYPE_NO_GPS, 0, 0, 0,
                                                    UINT16_MAX, UINT16_MAX, UINT16_MAX,
                                                    UINT16_MAX, 255)]
    vel = math.hypot(fix.vel_ned_m_s[0], fix.vel_ned_m_s[1])
    cog = round(math.degrees(math.atan2(fix.vel_ned_m_s[1], fix.vel_ned_m_s[0])) % 360 * 100)
    alt = fix.alt_amsl_m if math.isfinite(fix.alt_amsl_m) else 0.0
    return [mavlink.MAVLink_gps_raw_int_message(
        int(fix.time_s * 1e6), 3 if fix.fix_3d else 1, round(fix.lat_deg * 1e7),
        round(fix.lon_deg * 1e7), round(alt * 1000), UINT16_MAX, UINT16_MAX,
        min(UINT16_MAX, round(vel * 100)), cog % 36000, fix.satellites)]


def sys_status(ap: Autopilot) -> list:
    st, c = ap.state, ap.commander
    healthy = SENSORS
    if not (ap.att_est.ready and ap.hgt_est.ready):
        healthy &= ~(mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
                     | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE)
    if st is None or not st.pos_valid:
        healthy &= ~mavlink.MAV_SYS_STATUS_SENSOR_GPS
    present = SENSORS
    if ap.v["FENCE_ENABLE"]:
        present |= mavlink.MAV_SYS_STATUS_GEOFENCE
    healthy |= mavlink.MAV_SYS_STATUS_GEOFENCE  # breached: cleared below
    for kind in ap.failsafes.active:
        healthy &= ~UNHEALTHY.get(kind, 0)
    if c.prearm_failures():
        healthy &= ~mavlink.MAV_SYS_STATUS_PREARM_CHECK
    enabled = present if c.armed else present & ~mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    volt, amp = ap.battery
    return [mavlink.MAVLink_sys_status_message(
        present, enabled, healthy, 0,
        round(volt * 1000) if math.isfinite(volt) else UINT16_MAX,
        round(amp * 100) if math.isfinite(amp) else -1, -1, 0, 0, 0, 0, 0, 0)]


def battery(ap: Autopilot) -> list:
    volt, amp = ap.battery
    cells = [UINT16_MAX] * 10
    if math.isfinite(volt):
        cells[0] = min(UINT16_MAX - 1, round(volt * 1000))  # the pack as one "cell", as PX4
    return [mavlink.MAVLink_battery_status_message(
        0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, 32767, cells,
        round(amp * 100) if math.isfinite(amp) else -1, -1, -1, -1)]


def servo_output(ap: Autopilot) -> list:
    out = ap.last_output
    cmds = [0.0] * len(ap.geom) if out is None else out.commands
    pwm = [round(1000 + 1000 * max(0.0, min(1.0, x))) for x in cmds[:16]]  # servo1..16
    pwm += [0] * (16 - len(pwm))
    t = 0 if ap.state is None else int(ap.state.time_s * 1e6) & 0xFFFFFFFF
    return [mavlink.MAVLink_servo_output_raw_message(t, 0, *pwm)]


def status(ap: Autopilot) -> list:
    c = ap.commander
    landed = (mavlink.MAV_LANDED_STATE_ON_GROUND if c.landed or not c.armed
              else mavlink.MAV_LANDED_STATE_IN_AIR)
    return [mavlink.MAVLink_extended_sys_state_message(mavlink.MAV_VTOL_STATE_UNDEFINED, landed),
            mission_current(ap), *current_mode(ap)]


def mission_progress(ap: Autopilot) -> tuple[int, int, int, int]:
    """MISSION_CURRENT's fields (seq, total, mission_state, mission_mode), in the wire's
    numbering, without the message: what a tick compares to see whether it changed."""
    c = ap.commander
    k, n = c.mission.wire_offset, len(c.mission)
    runner = c.runner
    if n == 0:
        state = mavlink.MISSION_STATE_NO_MISSION
    elif runner is not None and runner.finished:
        state = mavlink.MISSION_STATE_COMPLETE
    elif c.mode.name == "AUTO" and c.armed:
        state = mavlink.MISSION_STATE_ACTIVE
    elif runner is not None:
        state = mavlink.MISSION_STATE_PAUSED
    else:
        state = mavlink.MISSION_STATE_NOT_STARTED
    in_auto = 1 if c.mode.name == "AUTO" else 2
    return min(c.mission_seq, max(n - 1, 0)) + k, n + k if n else 0, state, in_auto


def mission_current(ap: Autopilot, progress: tuple[int, int, int, int] | None = None):
    """MISSION_CURRENT in the wire's numbering, with the total and the mission's state
    (progress: mission_progress(ap), if it is at hand)."""
    return mavlink.MAVLink_mission_current_message(*(progress or mission_progress(ap)))


def current_mode(ap: Autopilot) -> list:
    """CURRENT_MODE: the mode as the identity numbers it (hauv.modes.face)."""
    c = ap.commander
    f = modes.face(c.mode, ap.params.identity, c.taking_off)
    return [mavlink.MAVLink_current_mode_message(standard_number(f.standard), f.custom_mode,
                                                 f.custom_mode)]


def system_time(ap: Autopilot, start_unix_us: int | None = None) -> list:
    """SYSTEM_TIME: the sim clock in ms, and start_unix_us (the wall clock at the autopilot's
    start, us since 1970) plus the sim clock; time_unix_usec 0 (MAVLink's "unknown") without
    a start."""
    t_us = round(ap.state.time_s * 1e6)  # type: ignore[union-attr]
    unix = 0 if start_unix_us is None else max(0, start_unix_us + t_us)
    return [mavlink.MAVLink_system_time_message(unix, _ms(ap))]


def home_position(ap: Autopilot) -> list:
    """Home: where RTL lands (the pad unless DO_SET_HOME moved it), on the surface; x, y its
    north and east in the local frame (LOCAL_POSITION_NED's), z 0."""
    c = ap.commander
    n, e = c.home_ne_m
    lat, lon = msn.from_local(n, e, c.site)
    return [mavlink.MAVLink_home_position_message(
        round(lat * 1e7), round(lon * 1e7), round(c.site.surface_alt_amsl_m * 1000),
        n, e, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)]


def gps_global_origin(ap: Autopilot) -> list:
    """The local frame's origin: the launch pad, on the surface (it never moves)."""
    site = ap.commander.site
    return [mavlink.MAVLink_gps_global_origin_message(
        round(site.home_lat_deg * 1e7), round(site.home_lon_deg * 1e7),
        round(site.surface_alt_amsl_m * 1000))]


def standard_number(name: str | None) -> int:
    """MAV_STANDARD_MODE number of a registry `standard` name (NON_STANDARD if None)."""
    if name is None:
        return mavlink.MAV_STANDARD_MODE_NON_STANDARD
    return getattr(mavlink, f"MAV_STANDARD_MODE_{name}")


def available_modes(index: int = 0, ident: str = modes.GENERIC) -> list:
    """AVAILABLE_MODES for mode `index` (1-based), or all of them for 0, as the identity
    names and numbers them."""
    out = []
    every = modes.faces(ident)
    for i, f in enumerate(every, start=1):
        if index not in (0, i):
            continue
        out.append(mavlink.MAVLink_available_modes_message(
            len(every), i, standard_number(f.standard), f.custom_mode, 0, f.name.encode()))
    return out


def mode_by_standard(number: int, in_water: bool, ident: str = modes.GENERIC
                     ) -> modes.Face | None:
    """The mode for a MAV_STANDARD_MODE in the current medium (the registry's `standard`;
    under px4 also TAKEOFF, PX4's Takeoff), as the identity shows it, or None."""
    want = WATER if in_water else AIR
    matches = [m for m in MODES if m.standard is not None
               and standard_number(m.standard) == number]
    found = next((m for m in matches if want in m.media), matches[0] if matches else None)
    if found is not None:
        return modes.face(found, ident)
    return next((f for f in modes.faces(ident) if f.takeoff and f.standard is not None
                 and standard_number(f.standard) == number), None)


# message id -> (default rate Hz, builder)
STREAMS: dict[int, tuple[float, Callable[[Autopilot], list]]] = {
    mavlink.MAVLINK_MSG_ID_ATTITUDE: (10.0, attitude),
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: (5.0, position),
    mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT: (5.0, medium),
    mavlink.MAVLINK_MSG_ID_VFR_HUD: (4.0, vfr_hud),
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: (2.0, gps_raw),
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: (1.0, sys_status),
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: (1.0, battery),
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: (2.0, servo_output),
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: (1.0, status),
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: (1.0, system_time),  # Streams gives it the start
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: (0.2, home_position),
    mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: (0.2, gps_global_origin),
    mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS: (1.0, navstatus.estimator_status),  # and NAVSRC
    mavlink.MAVLINK_MSG_ID_DISTANCE_SENSOR: (5.0, navstatus.distance_sensor),  # the position's
}
ALIASES = {  # messages sent with another stream: their interval is that stream's
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
    mavlink.MAVLINK_MSG_ID_CURRENT_MODE: mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
}
STATELESS = frozenset({  # answered before the first sensor frame: they need no vehicle state
    mavlink.MAVLINK_MSG_ID_HOME_POSITION, mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN,
    mavlink.MAVLINK_MSG_ID_CURRENT_MODE, mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT})
ON_REQUEST: dict[int, Callable[[Autopilot], list]] = {
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    mavlink.MAVLINK_MSG_ID_CURRENT_MODE: current_mode,
    mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES: lambda ap: available_modes(0, ap.params.identity),
    **{mid: fn for mid, (_, fn) in STREAMS.items()},
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: lambda ap: [mission_current(ap)],
}


PHASE_STEP_S = 0.005  # stream i's times are offset i of these from the first (sim s) ...
EPS_S = 1e-6  # ... and a time this close to one is on it (sums of float seconds)


class Streams:
    """When each stream is next due, on the sim clock; intervals settable per message.
    start_unix_us: the wall clock at the autopilot's start (default: now), SYSTEM_TIME's
    origin.

    Each stream keeps to its own times, its phase (PHASE_STEP_S times its place in STREAMS,
    within its interval) plus whole intervals from its origin, so that the streams take
    turns rather than all going in one frame: the origin is the first call of due() (a clock
    gone back, a new simulation, starts them all again). A set interval sends the stream's
    next message at once (off too); its origin is then one interval after that."""

    def __init__(self, start_unix_us: int | None = None) -> None:
        self.start_unix_us = time.time_ns() // 1000 if start_unix_us is None else start_unix_us
        self.builders: dict[int, Callable[[Autopilot], list]] = {
            mid: functools.partial(system_time, start_unix_us=self.start_unix_us)
            if build is system_time else build for mid, (_, build) in STREAMS.items()}
        self.interval_s = {mid: 1.0 / hz for mid, (hz, _) in STREAMS.items()}
        self.phase_s = {mid: i * PHASE_STEP_S for i, mid in enumerate(STREAMS)}
        self._origin_s: dict[int, float] = {}  # sim s; empty until the first due()
        self._at_once: set[int] = set()  # streams whose interval was set: one now
        self._last_s = -math.inf
        self._due = dict.fromkeys(STREAMS, 0.0)
        self.next_due_s = 0.0  # the soonest of them: before it, no tick has any to build

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL: -1 off, 0 the default, else microseconds. False if unknown."""
        mid = ALIASES.get(msg_id, msg_id)
        if mid not in STREAMS or not math.isfinite(interval_us):
            return False
        if interval_us == 0:
            self.interval_s[mid] = 1.0 / STREAMS[mid][0]
        elif interval_us < 0:
            self.interval_s[mid] = math.inf
        else:
            self.interval_s[mid] = max(1e-3, interval_us * 1e-6)
        self._due[mid] = self.next_due_s = 0.0
        self._at_once.add(mid)
        return True

    def set_all(self, rate_hz: float, on: bool) -> None:
        """REQUEST_DATA_STREAM for all streams: on at rate_hz (0: defaults), or off."""
        for mid in STREAMS:
            if not on:
                self.interval_s[mid] = math.inf
            elif rate_hz > 0:
                self.interval_s[mid] = 1.0 / rate_hz
            else:
                self.interval_s[mid] = 1.0 / STREAMS[mid][0]

    def build(self, msg_id: int, ap: Autopilot) -> list:
        """The messages of ON_REQUEST's msg_id, as the streams would send them now."""
        return self.builders.get(msg_id, ON_REQUEST[msg_id])(ap)

    def _after(self, mid: int, t_s: float) -> float:
        """The stream's first time after t_s and not before its origin (sim s)."""
        period = self.interval_s[mid]
        if period == math.inf:
            return math.inf
        origin = self._origin_s[mid]
        anchor = origin + self.phase_s[mid] % period
        t_s = max(t_s, origin - 2 * EPS_S)
        return anchor + (math.floor((t_s + EPS_S - anchor) / period) + 1) * period

    def due(self, ap: Autopilot, now_s: float) -> list:
        """The messages due at now_s (sim s)."""
        due = self._due
        if now_s < self._last_s or not self._origin_s:  # the first call, or a new clock
            self._origin_s = dict.fromkeys(STREAMS, now_s)
            for mid in due:
                due[mid] = 0.0 if mid in self._at_once else self._after(mid, now_s - 2 * EPS_S)
            self.next_due_s = min(due.values())
        self._last_s = now_s
        if now_s < self.next_due_s - EPS_S:
            return []
        out = []
        for mid, build in self.builders.items():
            if now_s >= due[mid] - EPS_S:
                if mid in self._at_once:
                    self._at_once.discard(mid)
                    period = self.interval_s[mid]
                    self._origin_s[mid] = now_s + (period if period < math.inf else 0.0)
                due[mid] = self._after(mid, now_s)
                out += build(ap)
        self.next_due_s = min(due.values())
        return out
