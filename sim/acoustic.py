"""An acoustic position fix (USBL or short baseline, a Water Linked Underwater GPS's kind):
a topside base at a declared point under the surface ranges the vehicle's transponder.

A fix is measured every 1/usbl_rate_hz while the transponder (usbl_x/y/z_m, body FRD) is
under the local surface; none while it is in the air. Its horizontal error is white: a
Gaussian of usbl_noise_min_m or usbl_noise_range_frac of the slant range, whichever is larger,
on each axis, and a bearing error (the transponder's horizontal offset from the base turned by
a Gaussian angle of usbl_bearing_noise_deg); with probability usbl_outlier_prob it is off by
a further usbl_outlier_m in a uniform direction. It reports its standard deviation: that of
its worse axis, sqrt(sigma^2 + (horizontal range x bearing sigma)^2), outliers unsaid. The
fix is of the position at its measurement and is sent usbl_latency_s later.

The noise is the fix's own stream of the run's seed (USBL_STREAM). Pure apart from it.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hauv.frames import EARTH_RADIUS_M, rotation

USBL_STREAM = 0xAC0
EPS_S = 1e-9


@dataclass(frozen=True, slots=True)
class AcousticParams:
    """The fix's declarations (params/vehicle.yaml underwater_nav; the base in world.yaml)."""

    pos_frd_m: tuple[float, float, float]
    rate_hz: float
    latency_s: float
    noise_min_m: float
    noise_range_frac: float
    bearing_noise_deg: float
    outlier_prob: float
    outlier_m: float
    base_ned_m: tuple[float, float, float]
    home_lat_deg: float
    home_lon_deg: float
    satellites: int  # the topside GPS's, as the fix reports them

    @classmethod
    def from_values(cls, v: dict[str, Any]) -> AcousticParams:
        return cls((v["usbl_x_m"], v["usbl_y_m"], v["usbl_z_m"]), v["usbl_rate_hz"],
                   v["usbl_latency_s"], v["usbl_noise_min_m"], v["usbl_noise_range_frac"],
                   v["usbl_bearing_noise_deg"], v["usbl_outlier_prob"], v["usbl_outlier_m"],
                   (v["usbl_base_n_m"], v["usbl_base_e_m"], v["usbl_base_depth_m"]),
                   v["home_lat_deg"], v["home_lon_deg"], int(v["gps_satellites"]))


@dataclass(frozen=True, slots=True)
class AcousticFix:
    """One fix of the transponder's horizontal position, as GPS_INPUT carries it."""

    time_usec: int  # when the position was measured
    sent_usec: int  # the frame it is sent in (ready usbl_latency_s later)
    pos_ne_m: tuple[float, float]  # reported, m from home
    lat_e7: int
    lon_e7: int
    horiz_accuracy_m: float  # the error's standard deviation as the system states it
    slant_range_m: float
    satellites: int
    outlier: bool  # truth (not sent)
    true_ne_m: tuple[float, float]  # truth: the transponder then (not sent)


def sigma_m(p: AcousticParams, slant_m: float) -> float:
    """The per-axis position noise (m) at a slant range (m)."""
    return max(p.noise_min_m, p.noise_range_frac * slant_m)


class AcousticPositioner:
    """The topside base and the vehicle's transponder (state layout: sim.dynamics)."""

    def __init__(self, p: AcousticParams, seed: int) -> None:
        self.p = p
        self._rng = np.random.default_rng((seed, USBL_STREAM))
        self._lat0 = math.radians(p.home_lat_deg)
        self._lon0 = math.radians(p.home_lon_deg)
        self._sb = math.radians(p.bearing_noise_deg)
        self.period_s = 1.0 / p.rate_hz
        self.next_fix_s = 0.0
        self._pending: deque[tuple[float, AcousticFix]] = deque()

    def step(self, t_s: float, s: list[float], eta_m: float = 0.0) -> AcousticFix | None:
        """The fix sent in the frame at t_s (s; state s, the local surface eta_m above the
        mean), if one is ready: measures when one is due, then sends the oldest ready one."""
        if t_s + EPS_S >= self.next_fix_s:
            self.next_fix_s += self.period_s
            fix = self.measure(t_s, s, eta_m)
            if fix is not None:
                self._pending.append((t_s + self.p.latency_s, fix))
        pend = self._pending
        if pend and t_s + EPS_S >= pend[0][0]:
            return replace(pend.popleft()[1], sent_usec=round(t_s * 1e6))
        return None

    def measure(self, t_s: float, s: list[float], eta_m: float = 0.0) -> AcousticFix | None:
        """A fix of the state s at t_s, or None with the transponder in the air."""
        p = self.p
        n, e, d, _, _, _, qw, qx, qy, qz = s[:10]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(qw, qx, qy, qz)
        x, y, z = p.pos_frd_m
        tn = n + r00 * x + r01 * y + r02 * z
        te = e + r10 * x + r11 * y + r12 * z
        td = d + r20 * x + r21 * y + r22 * z
        if td + eta_m <= 0.0:
            return None
        w = self._rng.standard_normal(3).tolist()
        u = self._rng.random(2).tolist()
        bn, be, bd = p.base_ned_m
        rn, re = tn - bn, te - be
        horiz = math.hypot(rn, re)
        slant = math.sqrt(rn * rn + re * re + (td - bd) ** 2)
        sig = sigma_m(p, slant)
        a = self._sb * w[2]
        ca, sa = math.cos(a), math.sin(a)
        fn = bn + ca * rn - sa * re + sig * w[0]
        fe = be + sa * rn + ca * re + sig * w[1]
        outlier = u[0] < p.outlier_prob
        if outlier:
            th = 2.0 * math.pi * u[1]
            fn += p.outlier_m * math.cos(th)
            fe += p.outlier_m * math.sin(th)
        lat = self._lat0 + fn / EARTH_RADIUS_M
        lon = self._lon0 + fe / (EARTH_RADIUS_M * math.cos(self._lat0))
        usec = round(t_s * 1e6)
        return AcousticFix(usec, usec, (fn, fe), round(math.degrees(lat) * 1e7),
                           round(math.degrees(lon) * 1e7),
                           math.sqrt(sig * sig + (horiz * self._sb) ** 2), slant,
                           p.satellites, outlier, (tn, te))
