"""MAVLink commands and requests -> commander calls -> MAV_RESULT. The only place that knows
both the wire's numbers and the commander's API.

Heights: NAV_TAKEOFF's altitude (param 7) and SET_POSITION_TARGET_LOCAL_NED's -z are metres
above the water surface at home (ArduPilot's relative convention; home sits on the surface);
under the px4 identity NAV_TAKEOFF's is AMSL, as PX4 and QGroundControl take it, and a
NAV_TAKEOFF before the arming waits for it (QGroundControl's takeoff: NAV_TAKEOFF, then arm).
Global targets (DO_REPOSITION, SET_POSITION_TARGET_GLOBAL_INT, a GUIDED mission item) take
their altitude as their frame says: AMSL in GLOBAL(_INT), above home in GLOBAL_RELATIVE_ALT
(_INT); DO_REPOSITION in a COMMAND_LONG has no frame and is AMSL, as PX4 and MAVSDK take it.
A reason with several lines is sent as one STATUSTEXT per line.

Modes: under generic, SET_MODE's custom_mode and DO_SET_MODE's param2 are the registry's
numbers, and DO_SET_MODE also takes PX4's AUTO sub modes (param2 4, param3 the sub mode:
MAVSDK's mission start, hold, RTL and land for a generic autopilot); under px4, both are PX4's
(SET_MODE's custom_mode main << 16 | sub << 24, DO_SET_MODE's param2 main and param3 sub).
What each PX4 mode asks for is hauv.modes' (switch()).
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander import Commander, Reply
from autopilot.modes.nav import PilotInput, VehicleState
from hauv import mission as msn
from hauv import modes

INT16_MAX = 32767
PX4_AUTO = 4  # PX4 main mode AUTO; its sub modes, as MAVSDK sends them in param3 for a generic
PX4_AUTO_SUB = (2, 3, 4, 5, 6)  # autopilot: takeoff (GUIDED), hold, mission, RTL, land
FORCE_MAGIC = 21196  # COMPONENT_ARM_DISARM param2: disarm in flight
MAX_RANGE_M = msn.MAX_RANGE_M
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED
FAILED = mavlink.MAV_RESULT_FAILED
# SET_POSITION_TARGET_*: bits that ignore x, y, z
IGNORE_POS = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
              | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE)


def _result(r: Reply) -> tuple[int, str]:
    return (ACCEPTED, "") if r.ok else (DENIED, r.reason)


def command(c: Commander, st: VehicleState, cmd: int, p: list[float],
            frame: int | None = None) -> tuple[int, str]:
    """Carry out `cmd` with params p[0..6] (a COMMAND_INT's x, y already in degrees, NaN if
    not set) and the COMMAND_INT's frame (None: a COMMAND_LONG): (MAV_RESULT, reason)."""
    if cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
        if p[0] == 1.0:
            return _result(c.arm(st))
        if p[0] == 0.0:
            return _result(c.disarm(st, force=p[1] == FORCE_MAGIC))
        return DENIED, "Arm: param1 must be 1 (arm) or 0 (disarm)"
    px4 = c.params.identity == modes.PX4
    if cmd == mavlink.MAV_CMD_DO_SET_MODE:
        if not (_whole(p[0]) and _whole(p[1])) \
                or not int(p[0]) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return DENIED, "Mode: set MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and a custom mode"
        if px4:
            sub = int(p[2]) if _whole(p[2]) else 0  # NaN (MAVSDK's unused): no sub mode
            return switch(c, st, modes.px4_custom_mode(int(p[1]), sub))
        if p[1] == PX4_AUTO and _whole(p[2]) and int(p[2]) in PX4_AUTO_SUB:
            # PX4's encoding (main mode AUTO in param2, sub mode in param3), which MAVSDK uses
            # for a generic autopilot: its mission start, hold, RTL and land
            f = modes.decode(modes.px4_custom_mode(PX4_AUTO, int(p[2])), modes.PX4)
            assert f is not None
            return _result(c.set_mode(modes.hold_mode(st.in_water) if f.hold else f.mode, st))
        return _result(c.set_mode(int(p[1]), st))
    if cmd == mavlink.MAV_CMD_NAV_TAKEOFF:
        if not (c.armed or px4):
            return DENIED, "Takeoff: not armed"
        h = p[6] - c.site.surface_alt_amsl_m if px4 else p[6]  # px4: AMSL
        if not (math.isnan(h) or 0.3 <= h <= 100.0):
            return DENIED, "Takeoff: altitude must be 0.3 to 100 m above the surface" + (
                f" (AMSL: the surface is at {c.site.surface_alt_amsl_m:g} m)" if px4 else "")
        return takeoff(c, st, h)
    if cmd == mavlink.MAV_CMD_NAV_LAND:
        return _result(c.set_mode("LAND", st))
    if cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        return _result(c.set_mode("RTL", st))
    if cmd == mavlink.MAV_CMD_MISSION_START:
        return _result(c.start_mission(st))
    if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
        if p[0] not in (0.0, 1.0):  # 0 airspeed, 1 ground speed; 2, 3 climb and descent
            return DENIED, "Speed: only horizontal speed (type 0 or 1) can be set"
        return _result(c.change_speed(p[1]))
    if cmd == mavlink.MAV_CMD_DO_REPOSITION:
        return reposition(c, st, p, mavlink.MAV_FRAME_GLOBAL if frame is None else frame)
    if cmd == mavlink.MAV_CMD_DO_SET_HOME:
        return set_home(c, st, p, frame)
    if cmd == mavlink.MAV_CMD_RUN_PREARM_CHECKS:
        failed = c.prearm_failures()
        return ACCEPTED, "\n".join(f"PreArm: {f}" for f in failed) or "PreArm: checks passed"
    return UNSUPPORTED, ""


def takeoff(c: Commander, st: VehicleState, height_m: float) -> tuple[int, str]:
    """Into GUIDED and up to height_m above the surface (NaN: TKOFF_ALT_M); under px4,
    disarmed, the takeoff waits for the arming."""
    if c.mode.name != "GUIDED":
        r = c.set_mode("GUIDED", st)
        if not r.ok:
            return _result(r)
    return _result(c.takeoff(height_m, st, when_armed=c.params.identity == modes.PX4))


def switch(c: Commander, st: VehicleState, custom_mode: int) -> tuple[int, str]:
    """A mode change to custom_mode as the table's identity numbers it (switch_to)."""
    f = modes.decode(custom_mode, c.params.identity)
    if f is None:
        if c.params.identity == modes.PX4:
            main, sub = modes.px4_main_sub(custom_mode)
            return DENIED, f"Mode: no PX4 mode {main}.{sub} here"
        return _result(c.set_mode(custom_mode, st))  # refused, naming the modes
    return switch_to(c, st, f)


def switch_to(c: Commander, st: VehicleState, f: modes.Face) -> tuple[int, str]:
    """A mode change to a mode as an identity shows it: PX4's Takeoff takes off (to
    TKOFF_ALT_M, PX4's MIS_TAKEOFF_ALT) and its Hold is GUIDED holding where it is (a climb or
    a leg in GUIDED stops there); any other, its mode."""
    if f.takeoff:
        return takeoff(c, st, math.nan)
    if f.hold and c.mode.name == "GUIDED" and c.armed and not c.landed:
        return _result(c.goto(math.nan, math.nan, st.height_m, st))
    return _result(c.set_mode(f.mode, st))


def set_home(c: Commander, st: VehicleState, p: list[float], frame: int | None
             ) -> tuple[int, str]:
    """DO_SET_HOME: p[0] 1 the current position, else p[4], p[5] latitude and longitude
    (deg); the altitude (p[6]) and yaw (p[3]) are not taken (home's altitude is the
    surface's). A COMMAND_INT must be in a global frame."""
    if p[0] == 1.0:
        return _result(c.set_home(math.nan, math.nan, st))
    if p[0] != 0.0:
        return DENIED, "Home: param1 must be 1 (the current position) or 0 (the given one)"
    if frame is not None and frame not in msn.AMSL_FRAMES | msn.RELATIVE_FRAMES:
        return DENIED, f"Home: frame {frame} is not a global frame"
    lat, lon = p[4], p[5]
    if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90.0
            and abs(lon) <= 180.0):
        return DENIED, "Home: latitude and longitude must be given, within +-90 and +-180 deg"
    return _result(c.set_home(*msn.to_local(lat, lon, c.site), st))


def reposition(c: Commander, st: VehicleState, p: list[float], frame: int) -> tuple[int, str]:
    """DO_REPOSITION: p[0] speed (m/s, -1 none), p[1] flags, p[4..6] lat, lon (deg; NaN:
    here), alt. Switches to GUIDED when flagged to (as MAVSDK's goto does) or already there."""
    flagged = _whole(p[1]) and int(p[1]) & mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
    if c.mode.name != "GUIDED" and not flagged:
        return DENIED, "Reposition: switch to GUIDED first (or set the change-mode flag)"
    speed = p[0] if math.isfinite(p[0]) and p[0] > 0.0 else -1.0  # -1: no change
    if not 0.1 <= speed <= 50.0 and speed != -1.0:
        return _result(c.change_speed(speed))  # refused, before anything changes
    r, why = global_target(c, st, frame, p[4], p[5], p[6], switch=True)
    if r == ACCEPTED:
        return _result(c.change_speed(speed))
    return r, why


def global_target(c: Commander, st: VehicleState, frame: int, lat_deg: float, lon_deg: float,
                  alt_m: float, switch: bool = False) -> tuple[int, str]:
    """A GUIDED target at WGS84 lat, lon (NaN: where the vehicle is) and alt (in `frame`;
    NaN: the current height); switch: enter GUIDED first."""
    if frame in msn.AMSL_FRAMES:
        height = alt_m - c.site.surface_alt_amsl_m
    elif frame in msn.RELATIVE_FRAMES:
        height = alt_m
    else:
        return DENIED, (f"Target: frame {frame} is not flown (GLOBAL, GLOBAL_RELATIVE_ALT "
                        "and their _INT forms)")
    if math.isnan(height):
        height = st.height_m
    if math.isnan(lat_deg) != math.isnan(lon_deg):
        return DENIED, "Target: give latitude and longitude, or neither"
    if math.isnan(lat_deg):
        n, e = math.nan, math.nan
    elif math.isfinite(lat_deg) and math.isfinite(lon_deg) \
            and abs(lat_deg) <= 90.0 and abs(lon_deg) <= 180.0:
        n, e, _ = msn.local_target(msn.MissionItem(msn.NAV_WAYPOINT, frame, lat_deg=lat_deg,
                                                   lon_deg=lon_deg), c.site)
        if math.hypot(n, e) > MAX_RANGE_M:
            return DENIED, f"Target: {math.hypot(n, e):.0f} m from home, beyond {MAX_RANGE_M:.0f} m"
    else:
        return DENIED, "Target: latitude/longitude out of range"
    if switch and c.mode.name != "GUIDED":
        r = c.goto_check(n, e, height, st)  # a refused target leaves the mode as it was
        if r.ok:
            r = c.set_mode("GUIDED", st)
        if not r.ok:
            return _result(r)
    return _result(c.goto(n, e, height, st))


def guided_item(c: Commander, st: VehicleState | None, m) -> tuple[bool, str]:
    """A MISSION_ITEM(_INT) with current = 2: ArduPilot's GUIDED target (MAVProxy's
    `guided LAT LON ALT`); it needs GUIDED, as ArduPilot's does: (taken, reason)."""
    if st is None:
        return False, "No sensor data yet"
    if c.mode.name != "GUIDED":
        return False, "Guided target: switch to GUIDED first"
    k = 1e-7 if m.get_msgId() == mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT else 1.0
    result, why = global_target(c, st, m.frame, m.x * k, m.y * k, m.z)
    return result == ACCEPTED, why


def _whole(x: float) -> bool:
    return math.isfinite(x) and x == int(x) and 0 <= x < 2 ** 32


def set_mode(c: Commander, st: VehicleState, base_mode: int, custom_mode: int) -> tuple[int, str]:
    """The SET_MODE message (custom_mode as the identity numbers modes)."""
    if not base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return DENIED, "Mode: set MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and a custom mode"
    if c.params.identity == modes.PX4:
        return switch(c, st, custom_mode)
    return _result(c.set_mode(custom_mode, st))


def manual_control(c: Commander, st: VehicleState, m) -> None:
    """MANUAL_CONTROL: x pitch (+ forward, nose down), y roll, r yaw in -1000..1000; z throttle
    0..1000 (500 centre). INT16_MAX marks an axis as not sent: centred."""
    def k(v: int) -> float:
        return 0.0 if v == INT16_MAX else max(-1.0, min(1.0, v / 1000.0))
    z = 0.5 if m.z == INT16_MAX else max(0.0, min(1.0, m.z / 1000.0))
    c.manual(PilotInput(st.time_s, roll=k(m.y), pitch=-k(m.x), yaw=k(m.r), throttle=z))


def position_target_local(c: Commander, st: VehicleState, m) -> tuple[int, str]:
    """SET_POSITION_TARGET_LOCAL_NED: a GUIDED target. LOCAL_NED is from home on the surface;
    LOCAL_OFFSET_NED from where the vehicle is; BODY_NED and BODY_OFFSET_NED (MAVProxy's
    `position x y z`) from where it is, x forward and y right along its heading."""
    if m.type_mask & IGNORE_POS:
        return DENIED, "Position target: only positions are flown"
    x, y, z = m.x, m.y, m.z
    frame = m.coordinate_frame
    if frame == mavlink.MAV_FRAME_LOCAL_NED:
        return _result(c.goto(x, y, -z, st))
    if frame in (mavlink.MAV_FRAME_LOCAL_OFFSET_NED, mavlink.MAV_FRAME_BODY_NED,
                 mavlink.MAV_FRAME_BODY_OFFSET_NED):
        if frame != mavlink.MAV_FRAME_LOCAL_OFFSET_NED:
            cy, sy = math.cos(st.yaw_rad), math.sin(st.yaw_rad)
            x, y = cy * x - sy * y, sy * x + cy * y
        n, e = st.pos_ne_m
        return _result(c.goto(n + x, e + y, st.height_m - z, st))
    return DENIED, f"Position target: frame {frame} is not flown (LOCAL_NED, offsets, body)"


def position_target_global(c: Commander, st: VehicleState, m) -> tuple[int, str]:
    """SET_POSITION_TARGET_GLOBAL_INT: a GUIDED target (lat_int, lon_int in degE7)."""
    if m.type_mask & IGNORE_POS:
        return DENIED, "Position target: only positions are flown"
    return global_target(c, st, m.coordinate_frame, m.lat_int * 1e-7, m.lon_int * 1e-7, m.alt)
