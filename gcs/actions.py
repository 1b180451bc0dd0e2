"""What a ground station does with a vehicle, one function each, on a connected
`gcs.client.Vehicle`: arm, take off, go to a point, dive, upload and fly a mission, wait for
the landing, read its status. `hauv-gcs` (gcs/cli.py) prints around these; the pytest
plugin's `hauv_sitl.vehicle` (sitl/harness.py) calls them. Every wait is bounded and raises
GcsError naming what it waited for; refusals carry the vehicle's reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import development as mav

from gcs.client import INT32_MAX, GcsError, Vehicle, floor_m, fresh
from hauv import mission as msn
from hauv import missionfile as mf
from hauv import navsource
from hauv.media import MEDIUM_NAME
from hauv.modes import PX4

ARM_WAIT_S = 3.0  # the heartbeat that shows an arm or disarm comes within this
AT_HORIZONTAL_M = 0.5  # "at the target": within this horizontally ...
AT_VERTICAL_M = 0.25  # ... and this vertically
UPRIGHT_DEG = 10.0  # under water, also tilted less than this (and still: msn.ARRIVED_W_M_S)
AT_HEIGHT_M = 0.1  # a takeoff or dive is done within this of its height
HEIGHT_FRESH_S = 0.5  # a LOCAL_POSITION_NED older than this: the height is VFR_HUD's


@dataclass(frozen=True)
class Status:
    """The vehicle as its telemetry shows it. up_m: metres above the surface (negative under
    water, from LOCAL_POSITION_NED, or VFR_HUD without a valid position); north_m, east_m
    from home (NaN without a valid position); medium: "air", "crossing" or "water"
    (hauv.media, the autopilot's estimate); wet: its per-rotor wet flags, motor order, one for
    each of its rotors (Vehicle.rotor_count: wet[0] is motor 1); nav: the navigation sources
    in words (hauv.navsource.words: "gps", "dvl", ..., "?" if not heard); floor_m: the height
    above the floor while the vehicle's DVL sees it (None otherwise)."""

    mode: str
    armed: bool
    medium: str
    up_m: float
    north_m: float
    east_m: float
    wet: tuple[bool, ...]
    nav: str = "?"
    floor_m: float | None = None


def site(v: Vehicle) -> msn.Site:
    """The vehicle's local origin (the launch pad) as a Site: north and east count from it,
    and mission files in metres are written against it."""
    lat, lon, alt = v.origin()
    return msn.Site(lat, lon, alt)


def home_site(v: Vehicle) -> msn.Site:
    """The vehicle's home (where RTL lands; the pad unless DO_SET_HOME moved it) as a Site:
    what a downloaded mission's home slot holds."""
    lat, lon, alt = v.home()
    return msn.Site(lat, lon, alt)


def home_position(v: Vehicle) -> tuple[float, float, float, float]:
    """Home's north, east (m from the pad) and latitude, longitude (deg), as HOME_POSITION
    has them now."""
    h = v.request(mav.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION")
    return h.x, h.y, h.latitude * 1e-7, h.longitude * 1e-7


def set_home(v: Vehicle, lat_deg: float | None, lon_deg: float | None) -> None:
    """DO_SET_HOME at lat, lon (None: where the vehicle is). Only where RTL lands moves."""
    if lat_deg is None or lon_deg is None:
        v.command(mav.MAV_CMD_DO_SET_HOME, 1.0)
    else:
        v.command_int(mav.MAV_CMD_DO_SET_HOME, mav.MAV_FRAME_GLOBAL_INT, 0.0, 0.0, 0.0,
                      math.nan, round(lat_deg * 1e7), round(lon_deg * 1e7), math.nan)


def position(v: Vehicle):
    """The latest LOCAL_POSITION_NED if it is fresh (client.fresh), else None: the vehicle
    sends it only while its position is valid (GPS, an aid, or dead reckoning in its limit)."""
    p = v.last.get("LOCAL_POSITION_NED")
    return p if p is not None and fresh(v, p) else None


def position_known(v: Vehicle) -> bool:
    """A LOCAL_POSITION_NED has been heard, or SYS_STATUS says there is no valid position
    (its GPS bit unhealthy): what a status can be shown on."""
    s = v.last.get("SYS_STATUS")
    return "LOCAL_POSITION_NED" in v.last or (
        s is not None and not s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_GPS)


def up_m(v: Vehicle) -> float:
    """Height above the surface (m; < 0 under water) from the latest LOCAL_POSITION_NED, or
    from VFR_HUD (the same estimate's height) once that is older than HEIGHT_FRESH_S: the
    vehicle sends no position while it is not valid (a breach, until GPS is back)."""
    p = v.last.get("LOCAL_POSITION_NED")
    if "VFR_HUD" in v.last and (p is None or not fresh(v, p, HEIGHT_FRESH_S)):
        return v.last["VFR_HUD"].alt
    return -v.last["LOCAL_POSITION_NED"].z


def mode_now(v: Vehicle) -> str:
    return v.mode_name(v.last["HEARTBEAT"].custom_mode)


def wait_armable(v: Vehicle, timeout_s: float) -> None:
    """Until SYS_STATUS reports the pre-arm checks passed (MAVSDK's is_armable): the
    estimator's boot calibration is done."""
    v.wait(lambda: v.last["SYS_STATUS"].onboard_control_sensors_health
           & mav.MAV_SYS_STATUS_PREARM_CHECK, "the pre-arm checks to pass", timeout_s=timeout_s)


def arm(v: Vehicle) -> None:
    v.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    v.wait(lambda: v.armed, "the armed heartbeat", timeout_s=ARM_WAIT_S)


def disarm(v: Vehicle, force: bool = False) -> None:
    """Disarm; in flight only with force (the rotors stop)."""
    v.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196 if force else 0)
    v.wait(lambda: not v.armed, "the disarmed heartbeat", timeout_s=ARM_WAIT_S)


def still_in(v: Vehicle, mode: str) -> bool:
    """True while the vehicle is in `mode`; GcsError (exit 1) naming the mode it switched to
    and its last message (a failsafe, say): what was asked is no longer being flown."""
    now = mode_now(v)
    if now != mode:
        why = f" ({v.texts[-1]})" if v.texts else ""
        raise GcsError(f"the vehicle left {mode} for {now}{why}", 1)
    return True


def wait_height(v: Vehicle, want_m: float, timeout_s: float, tol_m: float = AT_HEIGHT_M,
                mode: str = "GUIDED") -> None:
    """Until the vehicle is within tol_m of want_m above the surface (< 0: a depth), still
    in `mode` (GcsError if it leaves it)."""
    v.wait(lambda: still_in(v, mode) and abs(up_m(v) - want_m) < tol_m,
           f"the vehicle at {want_m:g} m", timeout_s=timeout_s)


def wait_surfaced(v: Vehicle, timeout_s: float) -> float:
    """Until SURFACE has brought the vehicle to where it holds at the surface: within
    AT_HEIGHT_M of SURFACE_DEPTH_M deep (the vehicle's parameter, read here), still in
    SURFACE (GcsError if it leaves it), as wait_height judges a dive. Returns that depth."""
    depth_m = v.param_get("SURFACE_DEPTH_M")
    wait_height(v, -depth_m, timeout_s, mode="SURFACE")
    return depth_m


def takeoff(v: Vehicle, alt_m: float) -> bool:
    """GUIDED, arm if disarmed, and climb to alt_m above the surface (returns at once; see
    wait_height): True if it armed the vehicle. A refused takeoff leaves the vehicle disarmed
    if it armed it."""
    if mode_now(v) != "GUIDED":
        v.set_mode("GUIDED")
    armed_here = not v.armed
    if armed_here:
        arm(v)
    # a PX4 vehicle takes NAV_TAKEOFF's altitude AMSL, as PX4 does: the surface's plus alt_m
    alt = alt_m + site(v).surface_alt_amsl_m if v.identity == PX4 else alt_m
    try:
        v.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, alt)
    except GcsError:
        if armed_here:
            v.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
        raise
    return armed_here


def land(v: Vehicle) -> None:
    v.command(mav.MAV_CMD_NAV_LAND)


def rtl(v: Vehicle) -> None:
    v.command(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)


def wait_disarmed(v: Vehicle, timeout_s: float, what: str = "the landing (disarmed)") -> None:
    v.wait(lambda: not v.armed, what, timeout_s=timeout_s)


def reposition(v: Vehicle, lat_deg: float | None, lon_deg: float | None, up_m: float) -> None:
    """DO_REPOSITION (GUIDED) to lat, lon (None: where it is) at up_m above the surface
    (< 0: a depth; GUIDED dives or breaches on the way)."""
    x = INT32_MAX if lat_deg is None else round(lat_deg * 1e7)
    y = INT32_MAX if lon_deg is None else round(lon_deg * 1e7)
    v.command_int(mav.MAV_CMD_DO_REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -1,
                  mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan, x, y, up_m)


def local_target(v: Vehicle, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """A latitude and longitude as metres north and east of the vehicle's home."""
    n, e, _ = msn.local_target(msn.MissionItem(msn.NAV_WAYPOINT, lat_deg=lat_deg,
                                               lon_deg=lon_deg), site(v))
    return n, e


def wait_at(v: Vehicle, north_m: float, east_m: float, up_m_: float, timeout_s: float) -> None:
    """Until the vehicle is at (north_m, east_m) from home and up_m_ above the surface, in
    GUIDED (GcsError if it leaves it); under water also still (slower than ARRIVED_W_M_S each
    way) and upright (UPRIGHT_DEG), as the vehicle counts it: not coasting through."""
    def there() -> bool:
        still_in(v, "GUIDED")
        p = position(v)
        if p is None:
            return False
        at = (math.hypot(p.x - north_m, p.y - east_m) < AT_HORIZONTAL_M
              and abs(-p.z - up_m_) < AT_VERTICAL_M)
        if not at or up_m_ >= 0.0:
            return at
        a = v.last.get("ATTITUDE")
        return (math.hypot(p.vx, p.vy) < msn.ARRIVED_W_M_S and abs(p.vz) < msn.ARRIVED_W_M_S
                and a is not None and max(abs(a.roll), abs(a.pitch)) < math.radians(UPRIGHT_DEG))
    v.wait(there, f"the vehicle at N {north_m:g} E {east_m:g} U {up_m_:g} m",
           timeout_s=timeout_s)


def read_mission(path: str, home: msn.Site) -> mf.WireMission:
    """A mission file as it goes on the wire (a WPL file as written), validated against the
    vehicle's home as the vehicle will validate it, before anything is sent (GcsError exit 2
    naming the file's line and its own item number)."""
    try:
        wire = mf.read_wire(path, home)
        mf.check(wire, home, path)
    except mf.MissionFileError as exc:
        raise GcsError(str(exc), 2) from None
    return wire


def upload(v: Vehicle, path: str,
           progress: Callable[[int, int], None] | None = None) -> int:
    """Upload a mission file (YAML, QGC WPL 110, .plan) in its own layout: the number of
    items to be flown (a WPL file's home line is sent too, as seq 0, and not counted)."""
    wire = read_mission(path, site(v))
    v.mission_upload(wire.items, progress, seq0_current=wire.seq0_current)
    return len(wire.flown()[0])


def reboot(v: Vehicle) -> None:
    """PREFLIGHT_REBOOT_SHUTDOWN (autopilot): it boots again, disarmed, keeping its parameters
    and mission; refused while armed."""
    v.command(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)


def item_text(seq: int) -> str:
    """A mission item as a ground station names it: numbered from 1 (QGroundControl's, and
    ArduPilot's motor numbers), with the wire's 0-based seq beside it."""
    return f"{seq + 1} (seq {seq})"


MISSION_STATES = {mav.MISSION_STATE_NOT_STARTED: "not started",
                  mav.MISSION_STATE_ACTIVE: "active", mav.MISSION_STATE_PAUSED: "paused",
                  mav.MISSION_STATE_COMPLETE: "complete"}


def mission_text(seq: int, total: int, state: int | None = None) -> str:
    """MISSION_CURRENT in words: "item 7 of 7 (seq 6), complete", or "none loaded"."""
    if total == 0 or state == mav.MISSION_STATE_NO_MISSION:
        return "none loaded"
    return f"item {seq + 1} of {total} (seq {seq})" + (
        f", {MISSION_STATES[state]}" if state in MISSION_STATES else "")


def set_current(v: Vehicle, seq: int) -> None:
    """DO_SET_MISSION_CURRENT: the item to fly next, by its wire seq (item_text)."""
    v.command(mav.MAV_CMD_DO_SET_MISSION_CURRENT, seq)


def start_mission(v: Vehicle) -> None:
    v.command(mav.MAV_CMD_MISSION_START)


def wait_mission_end(v: Vehicle, timeout_s: float) -> None:
    """Until the mission is complete and the vehicle landed and disarmed."""
    v.wait(lambda: v.armed, "the armed heartbeat", timeout_s=5.0)  # not a stale one
    v.wait(lambda: not v.armed and v.last["MISSION_CURRENT"].mission_state
           == mav.MISSION_STATE_COMPLETE, "the mission's end (landed)", timeout_s=timeout_s)


def status(v: Vehicle) -> Status:
    """The latest telemetry as a Status (waits for the position and the medium if unseen;
    the rotor count is read once per connection)."""
    n = v.rotor_count()
    v.wait(lambda: ("LOCAL_POSITION_NED" in v.last or "VFR_HUD" in v.last)
           and "MEDIUM" in v.named, "the vehicle's position and medium", timeout_s=5.0)
    p = position(v)
    wet = v.named.get("WET", 0)
    north, east = (math.nan, math.nan) if p is None else (p.x, p.y)
    return Status(mode_now(v), v.armed, MEDIUM_NAME.get(v.named["MEDIUM"], "?"), up_m(v),
                  north, east, tuple(bool(wet >> i & 1) for i in range(n)),
                  navsource.words(v.named.get(navsource.NAME)), floor_m(v))
