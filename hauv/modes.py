"""The one table of mode identity and properties: name, number, media, standard mode, and
what the commander and the ground stations need to know of each mode; and how each mode is
numbered on the wire under each identity (MAV_IDENTITY, `--identity`).

generic (MAV_AUTOPILOT_GENERIC): custom_mode is `number`. Air modes reuse ArduCopter's
numbers, which MAVProxy uses to decode a generic multirotor's custom_mode (so `mode GUIDED`
just works); water and transition modes take numbers above 28, which no copter mode uses.
`standard` names the MAV_STANDARD_MODE it maps to, if one fits; the MAVLink link turns names
into enum values (this package imports no pymavlink).

px4 (MAV_AUTOPILOT_PX4): custom_mode is PX4's, main mode << 16 | sub mode << 24, and the
AVAILABLE_MODES names are PX4's (QGroundControl's PX4 plugin finds its buttons' modes by these
names: Takeoff, Hold, Mission, Return, Land). PX4_FACES says what each PX4 mode is here:

  Stabilized 7       STABILIZE
  Altitude 2         ALT_HOLD
  Position 3         POSHOLD
  Takeoff 4.2        GUIDED while it climbs to a takeoff's height (a NAV_TAKEOFF, or a switch
                     to Takeoff: then to MIS_TAKEOFF_ALT; disarmed, the takeoff waits for the
                     arming, as PX4's does); once there, it shows as Hold
  Hold 4.3           GUIDED: at a target or holding where it is (a DO_REPOSITION's "go here"
                     and pause fly in it, as in PX4's Hold). A switch to Hold is GUIDED
                     holding where it is, in the air and under water (where the position is
                     dead-reckoned), so that the mode asked for is the mode shown
  Mission 4.4        AUTO (a switch to it flies the mission from its current item, as PX4's)
  Return 4.5         RTL
  Land 4.6           LAND
  Depth Hold 20 ...  DEPTH_HOLD 20, CRUISE 21, SURFACE 22, DIVE 23, BREACH 24: main modes PX4
                     does not use (AUTO sub modes from 11 are PX4's external modes, and up to
                     5.1.2 QGroundControl hid sub 11 on multirotors)

What each mode does is the autopilot's (autopilot.modes.behaviours); this is only what it is.
"""

from __future__ import annotations

from dataclasses import dataclass

from hauv.media import AIR, WATER

__all__ = ["AIR", "BY_NAME", "BY_NUMBER", "GENERIC", "IDENTITIES", "MODES", "PX4", "PX4_FACES",
           "WATER", "Face", "ModeInfo", "custom_mode", "decode", "face", "faces", "hold_mode",
           "identity", "mode", "name_of", "px4_custom_mode", "px4_main_sub", "wire_identity"]


@dataclass(frozen=True, slots=True)
class ModeInfo:
    """A mode's identity and properties."""

    name: str
    number: int  # MAVLink custom_mode under the generic identity
    media: frozenset[str]  # where the mode may be entered
    standard: str | None  # MAV_STANDARD_MODE_<standard>, or None
    summary: str
    armable: bool = False  # the vehicle may be armed in it
    manual_throttle: bool = False  # it leaves the ground only on the pilot's throttle stick
    needs_position: bool = False  # it holds or flies to a horizontal position
    takes_off: bool = False  # armed on the ground, it flies at once (no stick, no target)
    failsafe_rank: int = 0  # a failsafe's switch to it is not undone by a weaker one's
    lands: bool = False  # it descends to touch down: chosen by the pilot too, a weaker
    # failsafe does not climb out of it


_A, _W, _AW = frozenset({AIR}), frozenset({WATER}), frozenset({AIR, WATER})

MODES: tuple[ModeInfo, ...] = (
    ModeInfo("STABILIZE", 0, _A, None, "pilot attitude and collective", armable=True,
             manual_throttle=True),
    ModeInfo("ALT_HOLD", 2, _A, "ALTITUDE_HOLD", "pilot attitude, height held", armable=True,
             manual_throttle=True),
    ModeInfo("AUTO", 3, _AW, "MISSION", "fly the uploaded mission", armable=True,
             needs_position=True, takes_off=True),
    ModeInfo("GUIDED", 4, _AW, None, "go to targets from a GCS or API", armable=True,
             needs_position=True),
    ModeInfo("RTL", 6, _AW, "SAFE_RECOVERY", "return home (surfacing first) and land on the pad",
             needs_position=True, failsafe_rank=1),
    ModeInfo("LAND", 9, _A, "LAND", "descend and land", failsafe_rank=2, lands=True),
    ModeInfo("POSHOLD", 16, _A, "POSITION_HOLD", "hold position and height", armable=True,
             manual_throttle=True, needs_position=True),
    ModeInfo("DEPTH_HOLD", 30, _W, "ALTITUDE_HOLD", "pilot attitude, depth held", armable=True,
             manual_throttle=True),
    ModeInfo("CRUISE", 31, _W, "CRUISE",
             "the paper's horizontal mode: pitched 65-75 deg, depth held, thrust along track",
             takes_off=True),
    ModeInfo("SURFACE", 32, _W, None, "rise to the surface and stay there",
             needs_position=True, takes_off=True, failsafe_rank=2),
    ModeInfo("DIVE", 33, _AW, None,
             "through the surface with the interface cut, to a target depth", takes_off=True,
             failsafe_rank=1),
    ModeInfo("BREACH", 34, _W, None,
             "up through the surface with the interface cut, to a target altitude",
             takes_off=True, failsafe_rank=1),
)

BY_NAME = {m.name: m for m in MODES}
BY_NUMBER = {m.number: m for m in MODES}
ARMABLE = tuple(m.name for m in MODES if m.armable)


def mode(name_or_number: str | int) -> ModeInfo:
    """The mode by name (any case) or custom_mode number; KeyError naming the choices."""
    found = (BY_NUMBER.get(name_or_number) if isinstance(name_or_number, int)
             else BY_NAME.get(name_or_number.upper()))
    if found is None:
        raise KeyError(f"no mode {name_or_number!r}; modes: {', '.join(BY_NAME)}")
    return found


# identities: MAV_IDENTITY's value is the index
GENERIC, PX4 = "generic", "px4"
IDENTITIES = (GENERIC, PX4)
MAV_AUTOPILOT_GENERIC, MAV_AUTOPILOT_PX4 = 0, 12  # HEARTBEAT.autopilot of each identity


def identity(value: float | str) -> str:
    """The identity of a MAV_IDENTITY value (0, 1) or name; ValueError otherwise."""
    if isinstance(value, str):
        if value.lower() in IDENTITIES:
            return value.lower()
    elif value in (0, 1):
        return IDENTITIES[int(value)]
    raise ValueError(f"no identity {value!r}; identities: {', '.join(IDENTITIES)} (0, 1)")


def wire_identity(mav_autopilot: int) -> str:
    """The identity a ground station reads off a HEARTBEAT's autopilot field."""
    return PX4 if mav_autopilot == MAV_AUTOPILOT_PX4 else GENERIC


@dataclass(frozen=True, slots=True)
class Face:
    """A mode as a ground station sees it under an identity: an AVAILABLE_MODES row."""

    name: str  # AVAILABLE_MODES mode_name
    custom_mode: int
    standard: str | None  # MAV_STANDARD_MODE_<standard>, or None
    mode: str  # the registry mode it shows
    takeoff: bool = False  # GUIDED climbing to a takeoff's height; a switch to it takes off
    hold: bool = False  # a switch to it holds where the vehicle is


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4's custom_mode of a main and sub mode."""
    return (main & 0xFF) << 16 | (sub & 0xFF) << 24


def px4_main_sub(custom_mode: int) -> tuple[int, int]:
    """PX4's (main, sub) of a custom_mode."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def _px4(name: str, main: int, sub: int, standard: str | None, of: str, **kw: bool) -> Face:
    return Face(name, px4_custom_mode(main, sub), standard, of, **kw)


# PX4's names and numbers; the standard modes QGroundControl keeps the names of (it renames a
# mode by its standard mode, and only PX4's own names find its buttons' modes)
PX4_FACES: tuple[Face, ...] = (
    _px4("Stabilized", 7, 0, None, "STABILIZE"),
    _px4("Altitude", 2, 0, "ALTITUDE_HOLD", "ALT_HOLD"),
    _px4("Position", 3, 0, "POSITION_HOLD", "POSHOLD"),
    _px4("Takeoff", 4, 2, "TAKEOFF", "GUIDED", takeoff=True),
    _px4("Hold", 4, 3, None, "GUIDED", hold=True),
    _px4("Mission", 4, 4, "MISSION", "AUTO"),
    _px4("Return", 4, 5, None, "RTL"),  # QGC would rename SAFE_RECOVERY "Safe Recovery"
    _px4("Land", 4, 6, "LAND", "LAND"),
    _px4("Depth Hold", 20, 0, None, "DEPTH_HOLD"),
    _px4("Cruise", 21, 0, "CRUISE", "CRUISE"),
    _px4("Surface", 22, 0, None, "SURFACE"),
    _px4("Dive", 23, 0, None, "DIVE"),
    _px4("Breach", 24, 0, None, "BREACH"),
)
GENERIC_FACES: tuple[Face, ...] = tuple(Face(m.name, m.number, m.standard, m.name)
                                        for m in MODES)
_FACES = {GENERIC: GENERIC_FACES, PX4: PX4_FACES}
_BY_CUSTOM = {k: {f.custom_mode: f for f in v} for k, v in _FACES.items()}
_SHOWN = {k: {f.mode: f for f in v if not f.takeoff} for k, v in _FACES.items()}
_TAKEOFF = {k: next((f for f in v if f.takeoff), None) for k, v in _FACES.items()}


def faces(ident: str) -> tuple[Face, ...]:
    """Every mode of an identity, in AVAILABLE_MODES' order (index 1 first)."""
    return _FACES[ident]


def face(info: ModeInfo, ident: str, taking_off: bool = False) -> Face:
    """How the vehicle in mode `info` shows (taking_off: GUIDED climbing to a takeoff's
    height, which PX4 calls Takeoff)."""
    if taking_off and (f := _TAKEOFF[ident]) is not None and f.mode == info.name:
        return f
    return _SHOWN[ident][info.name]


def custom_mode(info: ModeInfo, ident: str, taking_off: bool = False) -> int:
    """HEARTBEAT.custom_mode of the vehicle in mode `info` (as face())."""
    if ident == GENERIC:
        return info.number
    return face(info, ident, taking_off).custom_mode


def decode(number: int, ident: str) -> Face | None:
    """The mode of a custom_mode under an identity (None: not one of ours)."""
    return _BY_CUSTOM[ident].get(number)


def name_of(number: int, mav_autopilot: int) -> str | None:
    """Our name of a HEARTBEAT's custom_mode, decoded as its autopilot field says (what a
    ground station or a log reader shows), or None."""
    f = decode(number, wire_identity(mav_autopilot))
    return None if f is None else f.mode


def hold_mode(in_water: bool) -> str:
    """The mode a PX4-style hold asks for under the generic identity (MAVSDK's hold() for a
    generic autopilot: DO_SET_MODE AUTO.LOITER): GUIDED; under water DEPTH_HOLD, which needs no
    horizontal position."""
    return "DEPTH_HOLD" if in_water else "GUIDED"
