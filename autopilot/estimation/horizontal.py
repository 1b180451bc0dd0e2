"""Horizontal position and velocity (m, m/s; north and east from home) from GPS and the IMU.

A second-order complementary filter per axis: the acceleration (specific force rotated to NED)
is integrated every tick, and each GPS fix pulls position and velocity towards it. Without a
fix (under water) it dead-reckons: the IMU's acceleration, pulled towards the velocity the
vehicle model gives for the thrust it is making (quadratic drag on the whole speed through the
water, climb included, on added mass, Table I's C_d and A), which bounds the velocity error an
accelerometer bias would grow; the position still drifts, as it honestly must. North and east
are measured from `origin` (the site's home, the pad's surveyed centre, so that mission targets
and the pad share the frame wherever the vehicle boots); without one, from the first 3D fix.
While GPS is continuous, a fix more than gate_m from the estimate is refused (a glitch, or a
diverged estimate: the failsafes decide); so is, at any time, a velocity more than vgate_m_s
from the estimate's. After reset_s of refusals the estimate is reset to GPS. After a gap
(surfacing) the position is taken as it comes. A fix not newer than the last is ignored. Pure:
times are arguments.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.messages import GpsFix
from hauv.frames import EARTH_RADIUS_M, rotation

VEL_AIDED_S = 0.3  # a fix this recent aids the attitude (three 10 Hz fixes)


@dataclass(frozen=True, slots=True)
class HorizontalParams:
    """The filter's tuning (EST_* of params/autopilot.yaml) and the vehicle model it leans on."""

    tau_s: float  # the pull towards GPS
    model_tau_s: float = 1.0  # the pull towards the model's velocity under water (0: none)
    drag_n_s2_m2: float = 0.0  # F = drag |v| v under water
    mass_water_kg: float = 1.0  # with added mass
    gate_m: float = 0.0  # a fix this far off while GPS is continuous is refused (0: never)
    reset_s: float = 5.0  # refusals this long in a row: reset to GPS
    vgate_m_s: float = 0.0  # a velocity this far off is refused (0: never)

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> HorizontalParams:
        displaced = v["mass_kg"] * (1.0 - v["g_water_m_s2"] / v["g_air_m_s2"])  # kg of water
        return cls(v["EST_POS_TAU_S"], v["EST_DR_TAU_S"],
                   0.5 * v["rho_water_kg_m3"] * v["drag_coefficient"] * v["area_m2"],
                   v["mass_kg"] + v["added_mass_x"] * displaced, v["EST_GPS_GATE_M"],
                   v["EST_GPS_RESET_S"], v["EST_VEL_GATE_M_S"])


class HorizontalFilter:
    def __init__(self, p: HorizontalParams,
                 origin_deg: tuple[float, float] | None = None) -> None:
        self.p = p
        self.refused_since: float | None = None  # sim s of the first refused fix in a row
        self.resets = 0
        self._seen_s: float | None = None  # the last 3D fix, fused or refused
        self._vel_s: float | None = None  # the last fix whose velocity was taken
        self.pos_ne_m = [0.0, 0.0]
        self.vel_ne_m_s = [0.0, 0.0]
        self.vel_model_ne_m_s: list[float] | None = None  # under water only
        self.home: tuple[float, float] | None = origin_deg  # lat, lon (deg) of north, east = 0
        self._fixed = False  # the first fix has set the position
        self.last_fix_s: float | None = None
        self.vel_innov_ne: tuple[float, float] = (0.0, 0.0)  # GPS less estimate at last_fix_s

    def predict(self, dt: float, quat: tuple[float, ...],
                accel_frd_m_s2: tuple[float, float, float],
                rot: tuple[float, ...] | None = None) -> None:
        """Integrate one IMU sample's acceleration over dt (s); rot: quat's rotation if
        already made."""
        r00, r01, r02, r10, r11, r12, _, _, _ = rotation(*quat) if rot is None else rot
        ax, ay, az = accel_frd_m_s2
        an = r00 * ax + r01 * ay + r02 * az
        ae = r10 * ax + r11 * ay + r12 * az
        p, v = self.pos_ne_m, self.vel_ne_m_s
        p[0] += v[0] * dt + 0.5 * an * dt * dt
        v[0] += an * dt
        p[1] += v[1] * dt + 0.5 * ae * dt * dt
        v[1] += ae * dt

    def model(self, dt: float, force_ne_n: tuple[float, float], in_water: bool,
              climb_m_s: float = 0.0) -> None:
        """Under water, pull the velocity towards the vehicle model's for the horizontal
        thrust force_ne_n (N); in air, do nothing (GPS aids there). The drag acts on the
        speed through the water, the climb rate's (m/s) part of it too: a vehicle rising or
        sinking through the water has its horizontal motion damped by its whole speed."""
        p = self.p
        if not in_water or p.model_tau_s <= 0.0:
            self.vel_model_ne_m_s = None
            return
        vm = self.vel_model_ne_m_s
        if vm is None:
            vm = self.vel_model_ne_m_s = list(self.vel_ne_m_s)
        k = min(1.0, dt / p.model_tau_s)
        speed = math.sqrt(vm[0] * vm[0] + vm[1] * vm[1] + climb_m_s * climb_m_s)
        for i in range(2):
            vm[i] += dt * (force_ne_n[i] - p.drag_n_s2_m2 * speed * vm[i]) / p.mass_water_kg
            self.vel_ne_m_s[i] += k * (vm[i] - self.vel_ne_m_s[i])

    def gps(self, fix: GpsFix) -> None:
        if not fix.fix_3d:
            return
        if self.home is None:
            self.home = (fix.lat_deg, fix.lon_deg)
        lat0, lon0 = self.home
        meas = (math.radians(fix.lat_deg - lat0) * EARTH_RADIUS_M,
                math.radians(fix.lon_deg - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0)))
        seen = self._seen_s
        if seen is not None and fix.time_s <= seen:
            return  # not newer than the last: a repeat, or out of order
        self._seen_s = fix.time_s
        if self._fixed:
            continuous = seen is not None and fix.time_s - seen < 1.0
            off = math.hypot(meas[0] - self.pos_ne_m[0], meas[1] - self.pos_ne_m[1])
            voff = math.hypot(fix.vel_ned_m_s[0] - self.vel_ne_m_s[0],
                              fix.vel_ned_m_s[1] - self.vel_ne_m_s[1])
            pos_bad = continuous and 0.0 < self.p.gate_m < off
            vel_bad = 0.0 < self.p.vgate_m_s < voff
            if pos_bad or vel_bad:
                if self.refused_since is None:
                    self.refused_since = fix.time_s
                if fix.time_s - self.refused_since < self.p.reset_s:
                    if not vel_bad and continuous:  # a position glitch: velocity still taken
                        k2 = min(1.0, (fix.time_s - seen) / self.p.tau_s)
                        for i in range(2):
                            self.vel_ne_m_s[i] += k2 * (fix.vel_ned_m_s[i] - self.vel_ne_m_s[i])
                        self._vel_s = fix.time_s
                    return
                self._fixed, self.resets = False, self.resets + 1  # give in: reset to GPS
        self.refused_since = None
        self._vel_s = fix.time_s
        if not self._fixed:
            self._fixed = True
            self.vel_innov_ne = (0.0, 0.0)
            self.pos_ne_m = list(meas)
            self.vel_ne_m_s = [fix.vel_ned_m_s[0], fix.vel_ned_m_s[1]]
            self.last_fix_s = fix.time_s
            return
        dt = fix.time_s - (self.last_fix_s or fix.time_s)
        self.last_fix_s = fix.time_s
        k1 = min(1.0, 2.0 * dt / self.p.tau_s)
        k2 = min(1.0, dt / self.p.tau_s)
        self.vel_innov_ne = (fix.vel_ned_m_s[0] - self.vel_ne_m_s[0],
                             fix.vel_ned_m_s[1] - self.vel_ne_m_s[1])
        for i in range(2):
            self.pos_ne_m[i] += k1 * (meas[i] - self.pos_ne_m[i])
            self.vel_ne_m_s[i] += k2 * (fix.vel_ned_m_s[i] - self.vel_ne_m_s[i])

    def velocity_innovation(self, now_s: float) -> tuple[float, float] | None:
        """The last fused fix's velocity less the estimate's then (m/s, north, east), while it
        is under VEL_AIDED_S old; None otherwise (under water, before the first fix)."""
        last = self.last_fix_s
        if last is None or not 0.0 <= now_s - last < VEL_AIDED_S:
            return None
        return self.vel_innov_ne

    def velocity_fresh(self, now_s: float) -> bool:
        """GPS velocity has been taken within the last second (the position may not)."""
        return self._vel_s is not None and now_s - self._vel_s < 1.0

    def refused_s(self, now_s: float) -> float:
        """How long GPS fixes have been refused in a row (0: the last one was taken, or GPS
        has been gone over a second, as under water)."""
        if self.refused_since is None or self._seen_s is None or now_s - self._seen_s > 1.0:
            return 0.0
        return now_s - self.refused_since
