"""The one table of mode identity and properties: name, number, media, standard mode, and
what the commander and the ground stations need to know of each mode.

Air modes reuse ArduCopter's numbers, which MAVProxy uses to decode a generic multirotor's
custom_mode (so `mode GUIDED` just works); water and transition modes take numbers above 28,
which no copter mode uses. `standard` names the MAV_STANDARD_MODE it maps to, if one fits;
the MAVLink link turns names into enum values (this package imports no pymavlink). What each
mode does is the autopilot's (autopilot.modes.behaviours); this is only what it is.
"""

from __future__ import annotations

from dataclasses import dataclass

from hauv.media import AIR, WATER

__all__ = ["AIR", "BY_NAME", "BY_NUMBER", "MODES", "WATER", "ModeInfo", "mode"]


@dataclass(frozen=True, slots=True)
class ModeInfo:
    """A mode's identity and properties."""

    name: str
    number: int  # MAVLink custom_mode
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
