"""Seeded sensor models: IMU, magnetometer, absolute pressure and GPS, from the true state.

Pure: each call takes the time and the state and returns a sample. Noise comes from one
numpy Generator drawn in blocks (a row per sample) so the per-step cost stays in plain floats
and a seed reproduces every sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hauv.frames import EARTH_RADIUS_M, rotation
from sim.sea import Patch

ISA_T0_K = 288.15
ISA_LAPSE_K_M = 0.0065
ISA_EXP = 5.255877  # g M / (R L)
ISA_ALT_M = ISA_T0_K / ISA_LAPSE_K_M  # isa_altitude_m's factor and exponent, as it computes them
ISA_INV_EXP = 1.0 / ISA_EXP
GPS_FIX_NONE = 1  # GPS_FIX_TYPE_NO_FIX: receiver present, no fix (HIL_GPS: 0-1 no fix)
GPS_FIX_3D = 3


class NoiseBlock:
    """Standard normal rows of fixed width, drawn from a Generator a block at a time."""

    def __init__(self, rng: np.random.Generator, width: int, rows: int = 2048) -> None:
        self._rng, self._width, self._rows = rng, width, rows
        self._block: list[list[float]] = []
        self._k = rows

    def next(self) -> list[float]:
        if self._k >= self._rows:
            self._block = self._rng.standard_normal((self._rows, self._width)).tolist()
            self._k = 0
        row = self._block[self._k]
        self._k += 1
        return row


@dataclass(slots=True)
class ImuSample:
    """One HIL_SENSOR frame: body FRD specific force, rates, field; pressure at the sensor.
    Read-only by convention: made every frame, and a frozen dataclass's __init__ costs five
    times a plain one's."""

    time_usec: int
    accel_frd_m_s2: tuple[float, float, float]
    gyro_frd_rad_s: tuple[float, float, float]
    mag_frd_gauss: tuple[float, float, float]
    abs_pressure_hpa: float
    pressure_alt_m: float
    temperature_degc: float


@dataclass(frozen=True, slots=True)
class GpsSample:
    """One HIL_GPS report. Without a fix, position and velocity fields are zero."""

    time_usec: int
    fix_type: int
    lat_e7: int
    lon_e7: int
    alt_amsl_mm: int
    vel_ned_cm_s: tuple[int, int, int]
    eph_cm: int
    epv_cm: int
    satellites: int


def isa_pressure_hpa(alt_amsl_m: float, sea_level_hpa: float) -> float:
    """ISA pressure (hPa) at an altitude above mean sea level (m)."""
    return sea_level_hpa * (1.0 - ISA_LAPSE_K_M * alt_amsl_m / ISA_T0_K) ** ISA_EXP


def isa_altitude_m(pressure_hpa: float, sea_level_hpa: float) -> float:
    """ISA altitude AMSL (m) of a pressure (hPa), as a barometer would report it."""
    ratio = max(pressure_hpa, 1e-3) / sea_level_hpa
    return ISA_T0_K / ISA_LAPSE_K_M * (1.0 - ratio ** (1.0 / ISA_EXP))


class Sensors:
    """IMU, magnetometer, pressure and GPS models for one vehicle (state layout: dynamics)."""

    def __init__(self, values: dict[str, Any], rho_water: float, g: float,
                 rng: np.random.Generator, gps_has_fix: bool) -> None:
        p = values
        self.p = p
        self.rho_water, self.g = rho_water, g
        self.noise = NoiseBlock(rng, 16)
        self._rng = rng
        gb, ab = p["imu_gyro_bias_init_rad_s"], p["imu_accel_bias_init_m_s2"]
        init = rng.standard_normal(6).tolist()
        self.gyro_bias = [gb * v for v in init[:3]]
        self.accel_bias = [ab * v for v in init[3:]]
        incl, decl = math.radians(p["mag_inclination_deg"]), math.radians(p["mag_declination_deg"])
        h = p["mag_intensity_gauss"] * math.cos(incl)
        self.mag_ned = (h * math.cos(decl), h * math.sin(decl),
                        p["mag_intensity_gauss"] * math.sin(incl))
        self.baro_frd = (p["baro_x_m"], p["baro_y_m"], p["baro_z_m"])
        self._sigma_dt = -1.0  # dt the noise scales below were computed for
        self._sg = self._sa = self._bg = self._ba = 0.0
        self.p_surface_hpa = isa_pressure_hpa(p["surface_alt_amsl_m"], p["sea_level_pressure_hpa"])
        self._rho_g = rho_water * g  # pressure_hpa's rho g, as it computes it
        # the per-frame values: mag and baro noise, sea-level pressure, the media's temperatures,
        # the surface's altitude
        self._imu_k = (p["mag_noise_gauss"], p["baro_noise_hpa"], p["sea_level_pressure_hpa"],
                       p["water_temperature_degc"], p["air_temperature_degc"],
                       p["surface_alt_amsl_m"])
        # GPS
        self.gps_period_s = 1.0 / p["gps_rate_hz"]
        self.next_gps_s = 0.0
        self.gps_fix = gps_has_fix
        self._surfaced_at: float | None = None  # when the antenna last left the water
        sh, sv = p["gps_pos_noise_m"], p["gps_alt_noise_m"]
        e = rng.standard_normal(3).tolist()
        self.gps_err = [sh * e[0], sh * e[1], sv * e[2]]
        self.lat0 = math.radians(p["home_lat_deg"])
        self.lon0 = math.radians(p["home_lon_deg"])

    def pressure_hpa(self, depth_m: float, eta_m: float = 0.0, head_m: float = 0.0
                     ) -> tuple[float, float]:
        """True (pressure hPa, temperature degC) at a point depth_m below the mean surface,
        with the local surface eta_m above the mean and the waves' dynamic pressure head_m (m
        of water, linear theory) there: in the water, rho g (depth + head) over the surface's."""
        p = self.p
        if depth_m + eta_m > 0.0:
            head = depth_m + head_m
            return (self.p_surface_hpa + self.rho_water * self.g * (head if head > 0.0 else 0.0)
                    / 100.0, p["water_temperature_degc"])
        return (isa_pressure_hpa(p["surface_alt_amsl_m"] - depth_m, p["sea_level_pressure_hpa"]),
                p["air_temperature_degc"])

    def imu(self, time_usec: int, s: list[float], accel_ned_m_s2: tuple[float, float, float],
            dt: float, eta_m: float = 0.0, head_m: float = 0.0,
            rot: tuple[float, ...] | None = None) -> ImuSample:
        """HIL_SENSOR sample at the state s, given the true acceleration over the last step (and
        in waves the local surface's elevation and the dynamic pressure head, m). rot:
        hauv.frames.rotation of s's quaternion, if known."""
        _, _, d, _, _, _, qw, qx, qy, qz, wp, wq, wr = s
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = (rotation(qw, qx, qy, qz) if rot is None
                                                       else rot)
        w = self.noise.next()
        if dt != self._sigma_dt:
            p = self.p
            rate = 1.0 / dt
            self._sg = p["imu_gyro_noise_rad_s_rthz"] * math.sqrt(rate)
            self._sa = p["imu_accel_noise_m_s2_rthz"] * math.sqrt(rate)
            self._bg = p["imu_gyro_bias_walk_rad_s2_rthz"] * math.sqrt(dt)
            self._ba = p["imu_accel_bias_walk_m_s3_rthz"] * math.sqrt(dt)
            self._sigma_dt = dt
        sg, sa, bg, ba = self._sg, self._sa, self._bg, self._ba
        gb, ab = self.gyro_bias, self.accel_bias
        gb[0] += bg * w[6]
        gb[1] += bg * w[7]
        gb[2] += bg * w[8]
        ab[0] += ba * w[9]
        ab[1] += ba * w[10]
        ab[2] += ba * w[11]
        fn, fe, fd = accel_ned_m_s2[0], accel_ned_m_s2[1], accel_ned_m_s2[2] - self.g
        acc = (r00 * fn + r10 * fe + r20 * fd + ab[0] + sa * w[0],
               r01 * fn + r11 * fe + r21 * fd + ab[1] + sa * w[1],
               r02 * fn + r12 * fe + r22 * fd + ab[2] + sa * w[2])
        gyro = (wp + gb[0] + sg * w[3], wq + gb[1] + sg * w[4], wr + gb[2] + sg * w[5])
        mn, me, md = self.mag_ned
        sm, sb, slp, water_t, air_t, surf_alt = self._imu_k
        mag = (r00 * mn + r10 * me + r20 * md + sm * w[12],
               r01 * mn + r11 * me + r21 * md + sm * w[13],
               r02 * mn + r12 * me + r22 * md + sm * w[14])
        bx, by, bz = self.baro_frd
        depth = d + r20 * bx + r21 * by + r22 * bz
        # pressure_hpa, written out
        if depth + eta_m > 0.0:
            head = depth + head_m
            pres = self.p_surface_hpa + self._rho_g * (head if head > 0.0 else 0.0) / 100.0
            temp = water_t
        else:
            pres = isa_pressure_hpa(surf_alt - depth, slp)
            temp = air_t
        pres += sb * w[15]
        ratio = (1e-3 if pres < 1e-3 else pres) / slp  # isa_altitude_m, written out
        return ImuSample(time_usec, acc, gyro, mag, pres,
                         ISA_ALT_M * (1.0 - ratio ** ISA_INV_EXP), temp)

    def gps(self, t_s: float, time_usec: int, s: list[float], sea: Patch | None = None,
            rot: tuple[float, ...] | None = None) -> GpsSample | None:
        """HIL_GPS sample when one is due at t_s (s), else None. No fix while the antenna is
        under the (local, with `sea`) surface. rot: hauv.frames.rotation of s's quaternion, if
        known."""
        if t_s + 1e-9 < self.next_gps_s:
            return None
        self.next_gps_s += self.gps_period_s
        p = self.p
        n, e, d, vn, ve, vd, qw, qx, qy, qz = s[:10]
        _, _, r02, _, _, r12, _, _, r22 = rotation(qw, qx, qy, qz) if rot is None else rot
        ant_z = p["gps_antenna_z_m"]
        ant_n, ant_e, ant_d = n + r02 * ant_z, e + r12 * ant_z, d + r22 * ant_z
        wet = ant_d > 0.0 if sea is None else ant_d + sea.eta_at(ant_n, ant_e, t_s) > 0.0
        if wet:
            self.gps_fix, self._surfaced_at = False, None
        elif not self.gps_fix:
            if self._surfaced_at is None:
                self._surfaced_at = t_s
            if t_s - self._surfaced_at >= p["gps_reacquire_s"]:
                self.gps_fix = True
        # Gauss-Markov position error runs whether or not there is a fix
        a = math.exp(-self.gps_period_s / p["gps_noise_tau_s"])
        b = math.sqrt(1.0 - a * a)
        w = self._rng.standard_normal(6).tolist()
        sh, sv = p["gps_pos_noise_m"], p["gps_alt_noise_m"]
        err = self.gps_err
        err[0] = a * err[0] + b * sh * w[0]
        err[1] = a * err[1] + b * sh * w[1]
        err[2] = a * err[2] + b * sv * w[2]
        if not self.gps_fix:
            return GpsSample(time_usec, GPS_FIX_NONE, 0, 0, 0, (0, 0, 0), 65535, 65535, 0)
        if 0.0 <= p["gps_glitch_s"] <= t_s:  # fault injection
            ant_n += p["gps_glitch_n_m"]
            ant_e += p["gps_glitch_e_m"]
        lat = self.lat0 + (ant_n + err[0]) / EARTH_RADIUS_M
        lon = self.lon0 + (ant_e + err[1]) / (EARTH_RADIUS_M * math.cos(self.lat0))
        alt = p["surface_alt_amsl_m"] - ant_d + err[2]
        sv_ = p["gps_vel_noise_m_s"]
        vel = (round(100 * (vn + sv_ * w[3])), round(100 * (ve + sv_ * w[4])),
               round(100 * (vd + sv_ * w[5])))
        return GpsSample(time_usec, GPS_FIX_3D, round(math.degrees(lat) * 1e7),
                         round(math.degrees(lon) * 1e7), round(alt * 1000.0), vel,
                         max(1, round(100 * sh)), max(1, round(100 * sv)),
                         int(p["gps_satellites"]))
