"""What the modes see (VehicleState) and what they ask of the controllers (Nav), each tick.

Frames: north and east in metres from home; heights in metres above the water surface
(negative: depth); angles in radians, heading from north, pitch nose-up positive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(slots=True)
class VehicleState:
    """The estimate, reduced to what a mode decides on. Read-only by convention (one a frame:
    not frozen, whose __init__ costs four times a plain one's)."""

    time_s: float
    pos_ne_m: tuple[float, float]
    vel_ne_m_s: tuple[float, float]
    height_m: float
    climb_m_s: float
    yaw_rad: float
    pitch_rad: float
    pos_valid: bool  # GPS fresh, or dead reckoning under water not yet too old
    gps_s: float = 0.0  # how long GPS has been fresh without a break (0: not fresh)
    floor_m: float | None = None  # the DVL's height over the floor (m, vertical; None: no
    # fresh range)

    @property
    def in_water(self) -> bool:
        """The hull (the CG) is below the surface."""
        return self.height_m < 0.0


@dataclass(frozen=True, slots=True)
class PilotInput:
    """MANUAL_CONTROL scaled: roll, pitch and yaw sticks in -1..1, throttle 0..1 (0.5 centre)."""

    time_s: float
    roll: float = 0.0
    pitch: float = 0.0  # + nose up (stick back)
    yaw: float = 0.0
    throttle: float = 0.5


@dataclass(frozen=True, slots=True)
class Nav:
    """One tick's demand. Horizontal: tilt_rp_rad, else vel_ne_m_s, else pos_ne_m, else level.
    Vertical: thrust_frac, else climb_m_s, else height_m. Heading: yaw_rad, else the current
    heading turned at yaw_rate_rad_s. cruise_pitch_rad: the paper's horizontal mode, pitched
    nose-down by this much with the thrust along the track and the height still held."""

    pos_ne_m: tuple[float, float] | None = None
    vel_ne_m_s: tuple[float, float] | None = None
    tilt_rp_rad: tuple[float, float] | None = None
    height_m: float | None = None
    climb_m_s: float | None = None
    thrust_frac: float | None = None  # of the hover thrust times 2 (0.5: hover)
    yaw_rad: float | None = None
    yaw_rate_rad_s: float = 0.0
    cruise_pitch_rad: float | None = None
    speed_max_m_s: float | None = None
    sink_max_m_s: float | None = None
    land: bool = False  # descending to touch down: disarm when it does
    acc_max_m_s2: float | None = None  # the position loop's horizontal acceleration, and so
    # its tilt, at most this (None: the tilt limit's)


def wrap_pi(a: float) -> float:
    """Angle in (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))
