"""A leg: fly from wherever the vehicle is to a target above or below the surface. Pure.

The surface is crossed vertically, where GPS still holds the position: a leg from the air to a
depth flies to above the target first and then dives (DIVE); a leg from the water to the air
breaches where the vehicle is (BREACH) and then flies. Under water, a leg longer than
CRUISE_MIN_M is flown in the paper's horizontal mode (CRUISE): first the depth, then rotate to
CRUISE_PITCH_DEG and go, then rotate back upright short of the target. Under water the position
is dead-reckoned.

While the DVL says how far the floor is (autopilot.modes.floor), a depth below FLOOR_CLEAR_M
over it is flown at that clearance: the leg decides on the limited depth (it is at depth, it
has dived, it has arrived) and, once limited, is flown upright rather than in CRUISE, where the
DVL, looking down the body, loses the floor. The Nav keeps the leg's own target: the
commander limits every mode's demand.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.modes.floor import FloorParams, limit_of, limited_height_m
from autopilot.modes.nav import Nav, VehicleState, wrap_pi
from hauv import mission as m

AIR, DIVE, WATER, CRUISE, BREACH = "air", "dive", "water", "cruise", "breach"
DIVE_SETTLE_M_S = 0.2  # a dive starts over its point once slower than this: a vehicle still
# braking meets the water tilted, and the cut layer's lost torque tips it further
GPS_SETTLE_S = 2.0  # a position taken on GPS after surfacing waits this long (EST_POS_TAU_S)


@dataclass(frozen=True, slots=True)
class LegParams:
    radius_m: float
    radius_water_m: float
    height_tol_m: float
    cruise_pitch_rad: float
    cruise_min_m: float
    cruise_stop_m: float
    dive_speed_m_s: float
    cruise_rot_rad_s: float = math.radians(10.0)
    floor: FloorParams = FloorParams()

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> LegParams:
        return cls(v["WP_RADIUS_M"], v["WP_RADIUS_W_M"], v["WP_HGT_TOL_M"],
                   math.radians(v["CRUISE_PITCH_DEG"]), v["CRUISE_MIN_M"], v["CRUISE_STOP_M"],
                   v["DIVE_SPEED_M_S"], math.radians(v["CRUISE_ROT_DEG_S"]),
                   FloorParams.from_values(v))


class Leg:
    """To (north_m, east_m, height_m); NaN north/east (height): where the vehicle is (the
    height it is at) when the leg starts. params gives the parameters in force, each tick."""

    def __init__(self, params: Callable[[], LegParams], north_m: float, east_m: float,
                 height_m: float, speed_max_m_s: float | None = None) -> None:
        self.params = params
        self.target = (north_m, east_m, height_m)
        self.speed_max_m_s = speed_max_m_s
        self.phase: str | None = None
        self.arrived = False
        self._air_h = 0.0
        self._dived = False  # it came down through the surface, on GPS, above the target
        self._here = False  # the target is where the leg started
        self._recapture = False  # ... and that must be taken again once GPS has settled
        self.floored = False  # the floor has limited its depth (it is then flown upright)
        self.height_sp_m: float | None = None  # the height it flew to last (floor-limited)

    def _start(self, st: VehicleState) -> None:
        n, e, h = self.target
        self._here = math.isnan(n) or math.isnan(e)
        if self._here:
            n, e = st.pos_ne_m
        if math.isnan(h):
            h = st.height_m
        self.target = (n, e, h)
        self._air_h = max(st.height_m, 0.5)
        self.phase = WATER if st.in_water else AIR

    def distance_m(self, st: VehicleState) -> float:
        """Horizontal distance to the target (m)."""
        return math.hypot(self.target[0] - st.pos_ne_m[0], self.target[1] - st.pos_ne_m[1])

    def update(self, st: VehicleState) -> Nav:
        """This tick's demand; sets `arrived` once within the radius and height tolerance."""
        if self.phase is None:
            self._start(st)
        p = self.params()
        n, e, h = self.target
        h_fly = limited_height_m(h, limit_of(st, p.floor))  # h without a floor range
        if h_fly > h:
            self.floored = True
        self.height_sp_m = h_fly
        dist = self.distance_m(st)
        bearing = math.atan2(e - st.pos_ne_m[1], n - st.pos_ne_m[0])
        if self.phase == AIR and self._recapture:
            if st.gps_s < GPS_SETTLE_S:  # brake and wait for the estimate to settle on GPS
                self.arrived = abs(st.height_m - h) <= p.height_tol_m
                return Nav(vel_ne_m_s=(0.0, 0.0), height_m=h)
            self._recapture = False
            self.target = (*st.pos_ne_m, h)
            n, e = st.pos_ne_m
            dist = 0.0
        if self.phase == AIR:
            settled = math.hypot(*st.vel_ne_m_s) <= DIVE_SETTLE_M_S
            if h < 0.0 and dist <= p.radius_m and settled:
                self.phase = DIVE
            elif h < 0.0:  # to above the dive point first, at the height it is flying at
                return Nav(pos_ne_m=(n, e), height_m=self._air_h,
                           speed_max_m_s=self.speed_max_m_s)
            else:
                self.arrived = dist <= p.radius_m and abs(st.height_m - h) <= p.height_tol_m
                return Nav(pos_ne_m=(n, e), height_m=h, speed_max_m_s=self.speed_max_m_s)
        if self.phase == DIVE:
            if st.in_water and st.height_m < h_fly + p.height_tol_m:
                self.phase, self._dived = WATER, True
            else:  # on GPS above the surface; below it, level (no chasing dead reckoning)
                return Nav(pos_ne_m=None if st.in_water else (n, e), height_m=h,
                           sink_max_m_s=p.dive_speed_m_s)
        if self.phase == BREACH:
            if st.height_m >= min(h - p.height_tol_m, 0.5):
                self.phase = AIR
                if self._here:  # 'here' was dead-reckoned: take it again on GPS
                    self._recapture = True
                return self.update(st)
            return Nav(height_m=h)  # straight up, level: no chasing a dead-reckoned position
        if self.phase == WATER:
            if h >= 0.0:
                self.phase = BREACH
                return Nav(height_m=h)
            depth_ok = abs(st.height_m - h_fly) <= p.height_tol_m
            if dist > p.cruise_min_m and depth_ok and not self.floored:
                self.phase = CRUISE
            else:
                # reached: upright and still (m.ARRIVED_W_M_S), not coasting through it
                ready = (depth_ok and abs(st.climb_m_s) < m.ARRIVED_W_M_S
                         and abs(st.pitch_rad) < math.radians(10.0))
                if self._dived:  # straight down from a GPS fix: the depth is what is left
                    self.arrived = ready
                    return Nav(height_m=h)
                self.arrived = (ready and dist <= p.radius_water_m
                                and math.hypot(*st.vel_ne_m_s) < m.ARRIVED_W_M_S)
                return Nav(pos_ne_m=(n, e), height_m=h)
        # CRUISE: along the track to the target, then back upright short of it: by
        # CRUISE_STOP_M, or by what it coasts while it rotates upright (pitch / rate s, the
        # speed falling to about nothing meanwhile) if that is more
        coast = 0.5 * math.hypot(*st.vel_ne_m_s) * p.cruise_pitch_rad / p.cruise_rot_rad_s
        stop = max(p.cruise_stop_m, coast)
        behind = abs(wrap_pi(bearing - st.yaw_rad)) > math.radians(100.0)
        if dist <= stop or (behind and dist < 2.0 * stop) or self.floored:
            self.phase = WATER
            return Nav(pos_ne_m=(n, e), height_m=h)
        return Nav(height_m=h, yaw_rad=bearing, cruise_pitch_rad=p.cruise_pitch_rad)
