"""Height of the CG above the water surface, signed through zero (negative = depth).

One pressure sensor serves both media: above the surface pressure falls with height through
air, below it rises with depth through water, and the surface pressure (p_s) is fixed at boot
from the known boot height (booted under water, through the water over the sensor). So
h_sensor = 100 (p_s - p) / (rho g) with rho = rho_air where p < p_s and rho_water where
p > p_s: continuous and monotonic through the surface, with 816 times the resolution under
water. A second-order complementary filter fuses it with the vertical acceleration (specific
force rotated to NED, plus g). Pure: dt is an argument.

Near the surface the reading's noise must not be folded: a sample of a sensor just above the
surface that the noise pushes past p_s would be read with the water's density (816 times
shorter), so the noise above would count in full and the noise below hardly at all, and the
estimate would sit about 0.4 sigma (in air metres) high: 0.12 m at 0.035 hPa, enough to hold
a diving vehicle at the surface believing it is still in the air. So a reading on the other
side of the surface from the estimate is read in the estimate's medium for the first
`fold_hpa` of pressure past p_s (the declared noise times EST_BARO_FOLD) and in its own
medium beyond: symmetric where it is noise, the exact inversion where it is a crossing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.messages import HeightEstimate
from hauv.frames import rotation


@dataclass(frozen=True, slots=True)
class HeightParams:
    tau_s: float
    cal_s: float
    boot_height_m: float  # CG above the surface at boot
    rho_air_kg_m3: float
    rho_water_kg_m3: float
    g_m_s2: float
    baro_frd_m: tuple[float, float, float]
    fold_hpa: float = 0.0  # past the surface, read this much in the estimate's medium
    plausible_hpa: tuple[float, float] = (300.0, 2000.0)  # outside: a broken reading

    @classmethod
    def from_values(cls, p: Mapping[str, Any]) -> HeightParams:
        # a high mountain, to the pool floor (and 5 m more) at the highest sea-level pressure
        floor_hpa = 1085.0 + p["rho_water_kg_m3"] * p["g_air_m_s2"] * (
            p["water_depth_m"] + 5.0) / 100.0
        return cls(p["EST_HGT_TAU_S"], p["EST_BARO_CAL_S"],
                   p["leg_foot_z_m"] + p["EST_BOOT_DH_M"],
                   p["rho_air_kg_m3"], p["rho_water_kg_m3"], p["g_air_m_s2"],
                   (p["baro_x_m"], p["baro_y_m"], p["baro_z_m"]),
                   p["EST_BARO_FOLD"] * p["baro_noise_hpa"], (300.0, floor_hpa))


class HeightFilter:
    """State: height (m, up) and climb rate (m/s) of the CG."""

    def __init__(self, params: HeightParams) -> None:
        self.p = params
        self.p_surface_hpa: float | None = None
        self.height_m = params.boot_height_m
        self.climb_m_s = 0.0
        self._cal_sum = 0.0
        self._cal_n = 0
        self._cal_t = 0.0
        self.unfused_s = 0.0  # how long the pressure has been implausible (not fused)

    @property
    def ready(self) -> bool:
        """True once the boot calibration of the surface pressure is done."""
        return self.p_surface_hpa is not None

    def sensor_height_m(self, pressure_hpa: float) -> float:
        """Height of the pressure sensor above the surface from one reading (m)."""
        p = self.p
        assert self.p_surface_hpa is not None
        dp = 100.0 * (self.p_surface_hpa - pressure_hpa)  # Pa, + above the surface
        return dp / ((p.rho_air_kg_m3 if dp > 0.0 else p.rho_water_kg_m3) * p.g_m_s2)

    def sensor_height_near_m(self, pressure_hpa: float, near_m: float) -> float:
        """Height of the sensor from one reading, read as seen from an estimate of it at
        near_m: past the surface from there, the first fold_hpa in near_m's medium."""
        p = self.p
        assert self.p_surface_hpa is not None
        dp = 100.0 * (self.p_surface_hpa - pressure_hpa)  # Pa, + above the surface
        fold = 100.0 * p.fold_hpa
        ga, gw = p.rho_air_kg_m3 * p.g_m_s2, p.rho_water_kg_m3 * p.g_m_s2
        if near_m > 0.0 and dp < 0.0:  # the estimate in the air, the reading in the water
            return max(dp, -fold) / ga + min(dp + fold, 0.0) / gw
        if near_m < 0.0 and dp > 0.0:  # the estimate in the water, the reading in the air
            return min(dp, fold) / gw + max(dp - fold, 0.0) / ga
        return dp / (ga if dp > 0.0 else gw)

    def update(self, dt: float, quat: tuple[float, float, float, float],
               accel_frd_m_s2: tuple[float, float, float], pressure_hpa: float,
               rot: tuple[float, ...] | None = None) -> HeightEstimate:
        """Advance by dt (s) with one sample; rot: quat's rotation if already made."""
        p = self.p
        _, _, _, _, _, _, r20, r21, r22 = rotation(*quat) if rot is None else rot
        bx, by, bz = p.baro_frd_m
        sensor_below_cg = r20 * bx + r21 * by + r22 * bz  # m, + when the sensor is lower
        low, high = p.plausible_hpa  # outside: not fused, the accelerometer carries it
        plausible = low < pressure_hpa < high
        self.unfused_s = 0.0 if plausible else self.unfused_s + dt
        if self.p_surface_hpa is None and not plausible:
            return HeightEstimate(self.height_m, 0.0, False)
        if self.p_surface_hpa is None:  # boot: average the pressure at the known boot height
            self._cal_sum += pressure_hpa
            self._cal_n += 1
            self._cal_t += dt
            if self._cal_t + 1e-9 < p.cal_s:
                return HeightEstimate(self.height_m, 0.0, False)
            h_sensor = p.boot_height_m - sensor_below_cg  # booted under water: water over it
            rho = p.rho_air_kg_m3 if h_sensor >= 0.0 else p.rho_water_kg_m3
            self.p_surface_hpa = (self._cal_sum / self._cal_n
                                  + rho * p.g_m_s2 * h_sensor / 100.0)
        ax, ay, az = accel_frd_m_s2
        a_up = -(r20 * ax + r21 * ay + r22 * az + p.g_m_s2)
        k1, k2 = 2.0 / p.tau_s, 1.0 / (p.tau_s * p.tau_s)
        err = (self.sensor_height_near_m(pressure_hpa, self.height_m - sensor_below_cg)
               + sensor_below_cg - self.height_m if plausible else 0.0)
        self.height_m += (self.climb_m_s + k1 * err) * dt
        self.climb_m_s += (a_up + k2 * err) * dt
        return HeightEstimate(self.height_m, self.climb_m_s, self.height_m < 0.0
                              if not plausible else pressure_hpa > self.p_surface_hpa)
