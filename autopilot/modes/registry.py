"""The one table of mode identity: name, number, media, standard mode (issue 3 and 4 read it).

Air modes reuse ArduCopter's numbers, which MAVProxy uses to decode a generic multirotor's
custom_mode (so `mode GUIDED` just works); water and transition modes take numbers above 28,
which no copter mode uses. `standard` names the MAV_STANDARD_MODE it maps to, if one fits;
the MAVLink link turns names into enum values (this package imports no pymavlink).
The behaviours themselves are built in issue 3; this is only their identity.
"""

from __future__ import annotations

from dataclasses import dataclass

AIR, WATER = "air", "water"


@dataclass(frozen=True, slots=True)
class ModeInfo:
    name: str
    number: int  # MAVLink custom_mode
    media: frozenset[str]  # where the mode may be entered
    standard: str | None  # MAV_STANDARD_MODE_<standard>, or None
    summary: str


MODES: tuple[ModeInfo, ...] = (
    ModeInfo("STABILIZE", 0, frozenset({AIR}), None, "pilot attitude and collective"),
    ModeInfo("ALT_HOLD", 2, frozenset({AIR}), "ALTITUDE_HOLD", "pilot attitude, height held"),
    ModeInfo("AUTO", 3, frozenset({AIR, WATER}), "MISSION", "fly the uploaded mission"),
    ModeInfo("GUIDED", 4, frozenset({AIR, WATER}), None, "go to targets from a GCS or API"),
    ModeInfo("RTL", 6, frozenset({AIR, WATER}), "SAFE_RECOVERY",
             "return home (surfacing first) and land on the pad"),
    ModeInfo("LAND", 9, frozenset({AIR}), "LAND", "descend and land"),
    ModeInfo("POSHOLD", 16, frozenset({AIR}), "POSITION_HOLD", "hold position and height"),
    ModeInfo("DEPTH_HOLD", 30, frozenset({WATER}), "ALTITUDE_HOLD",
             "pilot attitude, depth held"),
    ModeInfo("CRUISE", 31, frozenset({WATER}), "CRUISE",
             "the paper's horizontal mode: pitched 65-75 deg, depth held, thrust along track"),
    ModeInfo("SURFACE", 32, frozenset({WATER}), None, "rise to the surface and stay there"),
    ModeInfo("DIVE", 33, frozenset({AIR, WATER}), None,
             "through the surface with the interface cut, to a target depth"),
    ModeInfo("BREACH", 34, frozenset({WATER}), None,
             "up through the surface with the interface cut, to a target altitude"),
)

BY_NAME = {m.name: m for m in MODES}
BY_NUMBER = {m.number: m for m in MODES}


def mode(name_or_number: str | int) -> ModeInfo:
    """The mode by name (any case) or custom_mode number; KeyError naming the choices."""
    found = (BY_NUMBER.get(name_or_number) if isinstance(name_or_number, int)
             else BY_NAME.get(name_or_number.upper()))
    if found is None:
        raise KeyError(f"no mode {name_or_number!r}; modes: {', '.join(BY_NAME)}")
    return found
