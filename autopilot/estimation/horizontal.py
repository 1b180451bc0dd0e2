"""Horizontal position and velocity (m, m/s; north and east from home) from GPS and the IMU.

A second-order complementary filter per axis: the acceleration (specific force rotated to NED)
is integrated every tick, and each GPS fix pulls position and velocity towards it. Without a
fix (under water) it dead-reckons: the IMU's acceleration, pulled towards the velocity the
vehicle model gives for the thrust it is making (quadratic drag on added mass, Table I's C_d and
A), which bounds the velocity error an accelerometer bias would grow; the position still drifts,
as it honestly must. North and east are measured from `origin` (the site's home, the pad's
surveyed centre, so that mission targets and the pad share the frame wherever the vehicle
boots); without one, from the first 3D fix. Pure: times are arguments.
"""

from __future__ import annotations

import math

from autopilot.messages import GpsFix
from hauv.frames import EARTH_RADIUS_M, rotation


class HorizontalFilter:
    def __init__(self, tau_s: float, model_tau_s: float = 1.0, drag_n_s2_m2: float = 0.0,
                 mass_water_kg: float = 1.0,
                 origin_deg: tuple[float, float] | None = None) -> None:
        self.tau_s = tau_s
        self.model_tau_s = model_tau_s
        self.drag = drag_n_s2_m2  # F = drag |v| v under water
        self.mass_water_kg = mass_water_kg  # with added mass
        self.pos_ne_m = [0.0, 0.0]
        self.vel_ne_m_s = [0.0, 0.0]
        self.vel_model_ne_m_s: list[float] | None = None  # under water only
        self.home: tuple[float, float] | None = origin_deg  # lat, lon (deg) of north, east = 0
        self._fixed = False  # the first fix has set the position
        self.last_fix_s: float | None = None

    def predict(self, dt: float, quat: tuple[float, ...],
                accel_frd_m_s2: tuple[float, float, float]) -> None:
        r00, r01, r02, r10, r11, r12, _, _, _ = rotation(*quat)
        ax, ay, az = accel_frd_m_s2
        acc = (r00 * ax + r01 * ay + r02 * az, r10 * ax + r11 * ay + r12 * az)
        for i in range(2):
            self.pos_ne_m[i] += self.vel_ne_m_s[i] * dt + 0.5 * acc[i] * dt * dt
            self.vel_ne_m_s[i] += acc[i] * dt

    def model(self, dt: float, force_ne_n: tuple[float, float], in_water: bool) -> None:
        """Under water, pull the velocity towards the vehicle model's for the horizontal
        thrust force_ne_n (N); in air, do nothing (GPS aids there)."""
        if not in_water or self.model_tau_s <= 0.0:
            self.vel_model_ne_m_s = None
            return
        vm = self.vel_model_ne_m_s
        if vm is None:
            vm = self.vel_model_ne_m_s = list(self.vel_ne_m_s)
        k = min(1.0, dt / self.model_tau_s)
        speed = math.hypot(vm[0], vm[1])
        for i in range(2):
            vm[i] += dt * (force_ne_n[i] - self.drag * speed * vm[i]) / self.mass_water_kg
            self.vel_ne_m_s[i] += k * (vm[i] - self.vel_ne_m_s[i])

    def gps(self, fix: GpsFix) -> None:
        if not fix.fix_3d:
            return
        if self.home is None:
            self.home = (fix.lat_deg, fix.lon_deg)
        lat0, lon0 = self.home
        meas = (math.radians(fix.lat_deg - lat0) * EARTH_RADIUS_M,
                math.radians(fix.lon_deg - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0)))
        if not self._fixed:
            self._fixed = True
            self.pos_ne_m = list(meas)
            self.vel_ne_m_s = [fix.vel_ned_m_s[0], fix.vel_ned_m_s[1]]
            self.last_fix_s = fix.time_s
            return
        dt = fix.time_s - (self.last_fix_s or fix.time_s)
        self.last_fix_s = fix.time_s
        k1 = min(1.0, 2.0 * dt / self.tau_s)
        k2 = min(1.0, dt / self.tau_s)
        for i in range(2):
            self.pos_ne_m[i] += k1 * (meas[i] - self.pos_ne_m[i])
            self.vel_ne_m_s[i] += k2 * (fix.vel_ned_m_s[i] - self.vel_ne_m_s[i])
