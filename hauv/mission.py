"""The mission model: MAVLink mission items as plain data, and the rules a mission must pass.

One model for every consumer: the autopilot's AUTO mode flies it, the MAVLink mission service
fills it from MISSION_ITEM_INT, the ground-station CLI reads and writes it as files.
No pymavlink here: the MAV_CMD and MAV_FRAME numbers below are the protocol's own.

Altitudes are metres relative to home, which sits on the water surface: a negative relative
altitude is a depth. Positions are WGS84 degrees; `local_target` turns them into metres north
and east of home (flat Earth, as PX4 and ArduPilot do at these ranges).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hauv.frames import EARTH_RADIUS_M

# MAV_CMD numbers (common.xml)
NAV_WAYPOINT = 16
NAV_LOITER_TIME = 19
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
NAV_DELAY = 93
DO_JUMP = 177
DO_CHANGE_SPEED = 178

COMMAND_NAMES = {
    NAV_WAYPOINT: "NAV_WAYPOINT", NAV_LOITER_TIME: "NAV_LOITER_TIME",
    NAV_RETURN_TO_LAUNCH: "NAV_RETURN_TO_LAUNCH", NAV_LAND: "NAV_LAND",
    NAV_TAKEOFF: "NAV_TAKEOFF", NAV_DELAY: "NAV_DELAY", DO_JUMP: "DO_JUMP",
    DO_CHANGE_SPEED: "DO_CHANGE_SPEED",
}
NAV_COMMANDS = frozenset({NAV_WAYPOINT, NAV_LOITER_TIME, NAV_RETURN_TO_LAUNCH, NAV_LAND,
                          NAV_TAKEOFF, NAV_DELAY})
POSITIONAL = frozenset({NAV_WAYPOINT, NAV_LOITER_TIME, NAV_LAND, NAV_TAKEOFF})
HERE_OK = frozenset({NAV_LOITER_TIME, NAV_LAND})  # may be flown "here" (see is_here)

# MAV_FRAME numbers the model accepts for positional items, and what their altitude means
FRAME_GLOBAL = 0  # altitude AMSL
FRAME_MISSION = 2  # no position (DO_ items)
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
RELATIVE_FRAMES = frozenset({FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT})
AMSL_FRAMES = frozenset({FRAME_GLOBAL, FRAME_GLOBAL_INT})

MAX_ITEMS = 1000
ARRIVED_W_M_S = 0.1  # under water a target is reached only slower than this (m/s, each of
# horizontal and vertical): a vehicle still coasting through it has not arrived
MAX_RANGE_M = 5000.0  # a target farther from home than this is refused (a typo, or garbage)
FLOOR_MARGIN_M = 0.3  # a target keeps its CG this far off the charted floor
# the params each command needs (must be finite); any other may be NaN ("unused", as MAVSDK
# fills them); NAV_WAYPOINT's hold time (param1) NaN is no hold
USED_PARAMS = {NAV_LOITER_TIME: ("param1",), NAV_DELAY: ("param1",),
               DO_JUMP: ("param1", "param2"), DO_CHANGE_SPEED: ("param2",)}


class MissionError(ValueError):
    """A mission that cannot be flown; `seq` names the item (None: the whole mission) and
    `field` the part of it at fault: command, frame, param1..param4, x (latitude), y
    (longitude) or z (altitude); None: the item as a whole."""

    def __init__(self, seq: int | None, reason: str, field: str | None = None) -> None:
        self.seq, self.reason, self.field = seq, reason, field
        super().__init__(reason if seq is None else f"item {seq}: {reason}")


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One item, as MISSION_ITEM_INT carries it (lat/lon in degrees here, not 1e7)."""

    command: int
    frame: int = FRAME_GLOBAL_RELATIVE_ALT_INT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = float("nan")  # yaw, deg: see heading_deg (NaN or 0: keep the heading)
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0
    autocontinue: bool = True


def heading_deg(item: MissionItem) -> float | None:
    """The heading a positional item asks for (deg from north), or None to keep the
    vehicle's: param4 NaN (the protocol's "no heading") or 0, which is what ArduPilot-era
    planners (MAVProxy, Mission Planner, QGC's WPL files) write for none and ArduPilot Copter
    never reads as a heading. North is 360. The vehicle reads param4 this way whoever uploaded
    the item; files and clients send the field as written."""
    p4 = item.param4
    return None if math.isnan(p4) or p4 == 0.0 else p4


def split_home_slot(items: list[MissionItem], seq0_current: bool
                    ) -> tuple[list[MissionItem], bool]:
    """The items to fly from a list as the wire numbers it, and whether seq 0 was ArduPilot's
    home slot (a NAV_WAYPOINT in the GLOBAL frame, flagged current, as ArduPilot writes WPL
    files): then it is dropped and DO_JUMP targets, which count it, are renumbered.
    MissionError (with the wire's seq) for a DO_JUMP to the slot."""
    if not (seq0_current and items and items[0].command == NAV_WAYPOINT
            and items[0].frame == FRAME_GLOBAL):
        return list(items), False
    out = []
    for seq, it in enumerate(items[1:], start=1):
        if it.command == DO_JUMP:
            if it.param1 < 1.0:
                raise MissionError(seq, "DO_JUMP to the home slot (seq 0), which is not flown",
                                   "param1")
            it = MissionItem(it.command, it.frame, it.param1 - 1.0, it.param2, it.param3,
                             it.param4, it.lat_deg, it.lon_deg, it.alt_m, it.autocontinue)
        out.append(it)
    return out, True


@dataclass(frozen=True, slots=True)
class Mission:
    """A validated list of items; item 0 is flown first (home is the pad, known to the
    autopilot). home_slot: it came in ArduPilot's layout, where the wire's seq 0 is home and
    item k is seq k + 1 (DO_JUMP targets too); the mission service answers in that layout."""

    items: tuple[MissionItem, ...] = field(default_factory=tuple)
    home_slot: bool = False

    def __len__(self) -> int:
        return len(self.items)

    @property
    def wire_offset(self) -> int:
        """Seq on the wire minus index in `items`."""
        return int(self.home_slot)


@dataclass(frozen=True, slots=True)
class Site:
    """Where the mission is flown: home (WGS84 deg) on the water surface (m AMSL), how deep a
    target may be (m), and the launch pad's half-width around home (m; 0: none). Home here is
    the launch pad: the origin of north and east (GPS_GLOBAL_ORIGIN on the wire); a
    DO_SET_HOME moves only where RTL lands (HOME_POSITION), never this.

    The chart of the floor (the world's declaration, prior knowledge, not the truth): flat at
    max_depth_m + FLOOR_MARGIN_M, or through (floor_ref_n_m, floor_ref_e_m) at that depth and
    deeper by floor_grad_n (floor_grad_e) per metre north (east), never above the surface."""

    home_lat_deg: float
    home_lon_deg: float
    surface_alt_amsl_m: float
    max_depth_m: float = 100.0
    pad_half_m: float = 0.0
    floor_ref_n_m: float = 0.0
    floor_ref_e_m: float = 0.0
    floor_grad_n: float = 0.0
    floor_grad_e: float = 0.0

    def over_pad(self, north_m: float, east_m: float, margin_m: float = 0.5) -> bool:
        """(north, east) over the pad or within margin_m of its edge."""
        h = self.pad_half_m + margin_m
        return self.pad_half_m > 0.0 and abs(north_m) < h and abs(east_m) < h

    @property
    def sloped(self) -> bool:
        """The chart's floor slopes (else it is flat at max_depth_m + FLOOR_MARGIN_M)."""
        return self.floor_grad_n != 0.0 or self.floor_grad_e != 0.0

    def floor_depth_m(self, north_m: float, east_m: float) -> float:
        """The charted floor's depth (m, >= 0) at (north_m, east_m) from home."""
        d = (self.max_depth_m + FLOOR_MARGIN_M + self.floor_grad_n * (north_m - self.floor_ref_n_m)
             + self.floor_grad_e * (east_m - self.floor_ref_e_m))
        return d if d > 0.0 else 0.0

    def depth_allowed_m(self, north_m: float, east_m: float) -> float:
        """How deep a target at (north_m, east_m) may be (m): FLOOR_MARGIN_M off the charted
        floor there, and never deeper than max_depth_m."""
        return min(self.max_depth_m, self.floor_depth_m(north_m, east_m) - FLOOR_MARGIN_M)


def _finite(seq: int, name: str, value: float, field: str) -> None:
    if not math.isfinite(value):
        raise MissionError(seq, f"{name} is not a finite number", field)


def check_item(seq: int, item: MissionItem, count: int, site: Site, max_range_m: float,
               max_depth_m: float) -> None:  # noqa: C901 - one rule after another
    """Raise MissionError unless the item can be flown at `site`."""
    cmd = item.command
    name = COMMAND_NAMES.get(cmd)
    if name is None:
        raise MissionError(seq, f"command {cmd} is not supported (supported: "
                                f"{', '.join(sorted(COMMAND_NAMES.values()))})", "command")
    for pname in ("param1", "param2", "param3"):  # NaN: unused (MAVSDK sends it so)
        value = getattr(item, pname)
        if math.isinf(value) or (math.isnan(value) and pname in USED_PARAMS.get(cmd, ())):
            _finite(seq, f"{name} {pname}", value, pname)
    if cmd == NAV_WAYPOINT and item.param1 < 0.0:
        raise MissionError(seq, "NAV_WAYPOINT: negative hold time", "param1")
    if math.isinf(item.param4):
        raise MissionError(seq, f"{name} param4 (yaw) is infinite (NaN: keep the heading)",
                           "param4")
    if cmd in POSITIONAL and not is_here(item):
        if item.frame not in RELATIVE_FRAMES | AMSL_FRAMES:
            raise MissionError(seq, f"{name}: frame {item.frame} is not supported (use "
                                    "GLOBAL_RELATIVE_ALT_INT, 6)", "frame")
        for pname, part in (("lat_deg", "x"), ("lon_deg", "y"), ("alt_m", "z")):
            _finite(seq, f"{name} {pname}", getattr(item, pname), part)
        if not -90.0 <= item.lat_deg <= 90.0:
            raise MissionError(seq, f"{name}: latitude out of range", "x")
        if not -180.0 <= item.lon_deg <= 180.0:
            raise MissionError(seq, f"{name}: longitude out of range", "y")
        n, e, h = local_target(item, site)
        if (item.lat_deg or item.lon_deg) and math.hypot(n, e) > max_range_m:
            raise MissionError(seq, f"{name}: {math.hypot(n, e):.0f} m from home, beyond "
                                    f"{max_range_m:.0f} m")
        if h < -max_depth_m:
            raise MissionError(seq, f"{name}: depth {-h:.2f} m is below the {max_depth_m:.2f} m "
                                    "allowed", "z")
        if h < 0.0 and (item.lat_deg or item.lon_deg) and site.over_pad(n, e):
            raise MissionError(seq, f"{name}: a depth over the launch pad (dive beside it)")
    if cmd == NAV_TAKEOFF and not local_target(item, site)[2] > 0.0:
        raise MissionError(seq, "NAV_TAKEOFF needs an altitude above the surface", "z")
    if cmd in (NAV_LOITER_TIME, NAV_DELAY) and item.param1 < 0.0:
        raise MissionError(seq, f"{name}: negative time", "param1")
    if cmd == DO_JUMP:
        target = int(item.param1)
        if target != item.param1 or not 0 <= target < count or target == seq:
            raise MissionError(seq, f"DO_JUMP to item {item.param1:g}, which is not another "
                                    f"item of this mission (0..{count - 1})", "param1")
        if item.param2 < -1 or item.param2 != int(item.param2):
            raise MissionError(seq, "DO_JUMP repeat count must be a whole number (-1: forever)",
                               "param2")
    if cmd == DO_CHANGE_SPEED and not 0.0 <= item.param2 <= 50.0 and item.param2 != -1.0:
        raise MissionError(seq, f"DO_CHANGE_SPEED speed {item.param2:g} m/s out of range",
                           "param2")


def validate(items: list[MissionItem] | tuple[MissionItem, ...], site: Site,
             max_range_m: float = MAX_RANGE_M) -> Mission:
    """The mission if every item can be flown; else MissionError naming the first bad one."""
    if len(items) > MAX_ITEMS:
        raise MissionError(None, f"{len(items)} items: at most {MAX_ITEMS}")
    for seq, item in enumerate(items):
        check_item(seq, item, len(items), site, max_range_m, site.max_depth_m)
    for seq, item in enumerate(items):  # a loop must fly somewhere, or it spins forever
        target = int(item.param1) if item.command == DO_JUMP else seq
        if target < seq and not any(it.command in NAV_COMMANDS for it in items[target:seq]):
            raise MissionError(seq, f"DO_JUMP back to {target} loops over no navigation item",
                               "param1")
    if site.sloped:
        check_chart(items, site)
    return Mission(tuple(items))


def check_chart(items: list[MissionItem] | tuple[MissionItem, ...], site: Site) -> None:
    """MissionError naming the first leg under water deeper than the charted floor allows
    (Site.depth_allowed_m) at its point, or where it starts: at the point before it, when that
    is under water too (an underwater leg takes its depth there first, and the floor between
    two points is no shallower than at one of them). A point at latitude and longitude 0 is
    the one before it; after a takeoff, landing or return the next dive starts from the air.
    Items are taken in their order (a DO_JUMP's target is not followed)."""
    prev: tuple[float, float, float] | None = None  # the point before: north, east, height
    for seq, item in enumerate(items):
        if item.command in (NAV_TAKEOFF, NAV_LAND, NAV_RETURN_TO_LAUNCH):
            prev = None
            continue
        if item.command not in POSITIONAL or is_here(item):
            continue
        n, e, h = local_target(item, site)
        if math.isnan(n):
            if prev is None:
                continue
            n, e = prev[0], prev[1]
        name = COMMAND_NAMES[item.command]
        if h < 0.0:
            ends = [("there", n, e)]
            if prev is not None and prev[2] < 0.0:
                ends.append(("where its leg starts (the point before it)", prev[0], prev[1]))
            for where, pn, pe in ends:
                if -h > site.depth_allowed_m(pn, pe):
                    raise MissionError(seq, f"{name}: depth {-h:.2f} m is below the charted "
                                            f"floor {where}: {site.floor_depth_m(pn, pe):.2f} m "
                                            f"deep, less {FLOOR_MARGIN_M:g} m", "z")
        prev = (n, e, h)


def is_here(item: MissionItem) -> bool:
    """A loiter or land where the vehicle is, at its height: in FRAME_MISSION, or at latitude,
    longitude and altitude 0 in any frame (ArduPilot's convention; MAVProxy, Mission Planner
    and our WPL writer write it so)."""
    return item.command in HERE_OK and (
        item.frame == FRAME_MISSION
        or (item.lat_deg == 0.0 and item.lon_deg == 0.0 and item.alt_m == 0.0))


def local_target(item: MissionItem, site: Site) -> tuple[float, float, float]:
    """North, east (m from home) and height above the surface (m; negative: depth). An item
    at latitude and longitude 0 means 'here' (MAVLink's convention): north and east are NaN;
    a loiter or land `is_here` is 'here' at the current height too: all NaN."""
    if is_here(item):
        return float("nan"), float("nan"), float("nan")
    if item.frame in AMSL_FRAMES:
        h = item.alt_m - site.surface_alt_amsl_m
    else:
        h = item.alt_m
    if item.lat_deg == 0.0 and item.lon_deg == 0.0:
        return float("nan"), float("nan"), h
    return (*to_local(item.lat_deg, item.lon_deg, site), h)


def to_local(lat_deg: float, lon_deg: float, site: Site) -> tuple[float, float]:
    """North, east (m) of a latitude and longitude from home (from_local's inverse)."""
    n = math.radians(lat_deg - site.home_lat_deg) * EARTH_RADIUS_M
    e = (math.radians(lon_deg - site.home_lon_deg) * EARTH_RADIUS_M
         * math.cos(math.radians(site.home_lat_deg)))
    return n, e


def from_local(n_m: float, e_m: float, site: Site) -> tuple[float, float]:
    """Latitude and longitude (deg) of a point n_m north and e_m east of home."""
    lat = site.home_lat_deg + math.degrees(n_m / EARTH_RADIUS_M)
    lon = site.home_lon_deg + math.degrees(
        e_m / (EARTH_RADIUS_M * math.cos(math.radians(site.home_lat_deg))))
    return lat, lon


def site_from_values(v: dict) -> Site:
    """The Site of params/world.yaml's values (a target keeps FLOOR_MARGIN_M off the pool
    floor), its chart the declared floor (flat, or floor_slope_deg toward floor_downhill_deg
    through floor_ref_n_m, floor_ref_e_m, where it is water_depth_m deep)."""
    tan = math.tan(math.radians(v.get("floor_slope_deg", 0.0)))
    down = math.radians(v.get("floor_downhill_deg", 0.0))
    return Site(v["home_lat_deg"], v["home_lon_deg"], v["surface_alt_amsl_m"],
                v["water_depth_m"] - FLOOR_MARGIN_M, 0.5 * v["pad_size_m"],
                v.get("floor_ref_n_m", 0.0), v.get("floor_ref_e_m", 0.0),
                tan * math.cos(down) if tan else 0.0, tan * math.sin(down) if tan else 0.0)
