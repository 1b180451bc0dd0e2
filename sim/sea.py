"""Sea state: irregular linear (Airy) waves from a JONSWAP spectrum, and a uniform current.

World NED, origin at home on the mean water surface; the elevation eta is up-positive, so a
point at NED depth d is under the local surface when d + eta > 0. The waves are a seeded sum
of components a cos(k_n n + k_e e - omega t + phase), each with finite-depth dispersion
omega^2 = g k tanh(k h) for the pool depth h. Frequencies are spread over equal bins of
[0.6, 3] omega_p, one drawn in each bin (so the record does not repeat), directions about
wave_dir_deg (the direction the waves travel towards) with a normal spread; the amplitudes
follow the spectrum and are scaled so that the sum's variance is exactly (Hs / 4)^2.

The physics does not sum the components at every RK4 stage: `patch()` evaluates, at one point
and time, the elevation, its gradient and rate (a tangent plane moving in time) and the water's
velocity and acceleration there, and the rigid body uses that for the frames until the next
patch (PATCH_S). The vehicle is small against the waves it meets (a 0.5 m frame, 3-14 m
wavelengths): the plane's curvature error is k^2 a L^2 / 2, about 1 mm, and the water's
velocity is carried forward in time by its acceleration. Pure: time is an argument; the draw
is fixed by the seed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

PATCH_S = 0.05  # how long a patch serves (s): the time extrapolation errs by omega^2 a dt^2 / 2
BAND_LO, BAND_HI = 0.6, 3.0  # component frequencies, in multiples of the peak's
SEA_STREAM = 0x5EA  # the sea's draw is its own stream of the seed: the sensor noise is unchanged


@dataclass(frozen=True, slots=True)
class SeaParams:
    """The sea state of params/world.yaml (SI; directions in degrees from north)."""

    hs_m: float
    tp_s: float
    dir_deg: float
    spread_deg: float
    gamma: float
    components: int
    current_n_m_s: float
    current_e_m_s: float
    depth_m: float
    g_m_s2: float

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> SeaParams:
        return cls(v["wave_hs_m"], v["wave_tp_s"], v["wave_dir_deg"], v["wave_spread_deg"],
                   v["wave_gamma"], int(v["wave_components"]), v["current_n_m_s"],
                   v["current_e_m_s"], v["water_depth_m"], v["g_air_m_s2"])


@dataclass(frozen=True, slots=True)
class Patch:
    """The sea at (n0_m, e0_m, d0_m) at t0_s: the local surface as a plane moving in time, and
    the water's motion there. Elevation up-positive; velocities and accelerations NED."""

    t0_s: float
    n0_m: float
    e0_m: float
    d0_m: float
    eta_m: float
    deta_dn: float  # slope (m/m) along north
    deta_de: float
    deta_dt_m_s: float
    flow_ned_m_s: tuple[float, float, float]  # orbital velocity plus the current
    flow_acc_ned_m_s2: tuple[float, float, float]
    head_m: float  # the waves' dynamic pressure at the point, in metres of water
    dhead_dt_m_s: float

    def eta_at(self, n_m: float, e_m: float, t_s: float) -> float:
        """The local surface's elevation (m, up) at (n_m, e_m) and time t_s, from the plane."""
        return (self.eta_m + self.deta_dn * (n_m - self.n0_m) + self.deta_de * (e_m - self.e0_m)
                + self.deta_dt_m_s * (t_s - self.t0_s))

    def flow_at(self, t_s: float) -> tuple[float, float, float]:
        """The water's velocity (m/s, NED) at the patch's point at time t_s."""
        dt = t_s - self.t0_s
        (un, ue, ud), (an, ae, ad) = self.flow_ned_m_s, self.flow_acc_ned_m_s2
        return (un + an * dt, ue + ae * dt, ud + ad * dt)

    def plane(self) -> tuple[float, ...]:
        """The patch as plain coefficients for a hot path: (a0, gn, ge, et, u0n, u0e, u0d, an,
        ae, ad) with eta = a0 + gn n + ge e + et t and the flow (u0 + a t) NED."""
        gn, ge, et = self.deta_dn, self.deta_de, self.deta_dt_m_s
        (un, ue, ud), (an, ae, ad) = self.flow_ned_m_s, self.flow_acc_ned_m_s2
        t0 = self.t0_s
        return (self.eta_m - gn * self.n0_m - ge * self.e0_m - et * t0, gn, ge, et,
                un - an * t0, ue - ae * t0, ud - ad * t0, an, ae, ad)

    def head_at(self, t_s: float) -> float:
        """The dynamic pressure head (m of water) at the patch's point at time t_s."""
        return self.head_m + self.dhead_dt_m_s * (t_s - self.t0_s)


def jonswap(omega_rad_s: np.ndarray, hs_m: float, tp_s: float, gamma: float) -> np.ndarray:
    """JONSWAP spectral density S(omega) (m^2 s/rad), DNV-RP-C205's form (gamma 1: Pierson-
    Moskowitz); its integral is Hs^2 / 16 to within a few per cent for gamma <= 7."""
    wp = 2.0 * math.pi / tp_s
    w = np.asarray(omega_rad_s, dtype=float)
    sigma = np.where(w <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma**2 * wp**2))
    pm = 5.0 / 16.0 * hs_m**2 * wp**4 * w**-5.0 * np.exp(-1.25 * (w / wp) ** -4.0)
    return (1.0 - 0.287 * math.log(gamma)) * pm * peak


def wavenumber(omega_rad_s: np.ndarray, depth_m: float, g_m_s2: float) -> np.ndarray:
    """k (rad/m) with omega^2 = g k tanh(k h): Newton's method from the deep-water k."""
    w2 = np.asarray(omega_rad_s, dtype=float) ** 2
    k = w2 / g_m_s2
    for _ in range(50):
        th = np.tanh(k * depth_m)
        f = g_m_s2 * k * th - w2
        df = g_m_s2 * (th + k * depth_m * (1.0 - th * th))
        step = f / df
        k = k - step
        if np.all(np.abs(step) <= 1e-12 * k):
            break
    return k


class Sea:
    """One run's sea: the drawn components and the current (calm: none, and patch() is None
    unless there is a current)."""

    def __init__(self, p: SeaParams, seed: int) -> None:
        self.p = p
        self.calm = p.hs_m <= 0.0 and p.current_n_m_s == 0.0 and p.current_e_m_s == 0.0
        self.waves = p.hs_m > 0.0
        n = p.components if self.waves else 0
        rng = np.random.default_rng((seed, SEA_STREAM))
        wp = 2.0 * math.pi / p.tp_s
        edges = np.linspace(BAND_LO * wp, BAND_HI * wp, n + 1)
        width = np.diff(edges)
        omega = edges[:-1] + width * rng.uniform(0.0, 1.0, n)
        amp = np.sqrt(2.0 * jonswap(omega, max(p.hs_m, 1e-9), p.tp_s, p.gamma) * width)
        if n:
            amp *= (p.hs_m / 4.0) / math.sqrt(float(np.sum(amp**2)) / 2.0)
        theta = np.radians(p.dir_deg + p.spread_deg * rng.standard_normal(n))
        phase = rng.uniform(0.0, 2.0 * math.pi, n)
        k = wavenumber(omega, p.depth_m, p.g_m_s2)
        self.amp_m, self.omega_rad_s, self.k_rad_m, self.phase_rad = amp, omega, k, phase
        self.crest_bound_m = float(np.sum(amp))  # no crest or trough goes beyond it
        self.kn, self.ke = k * np.cos(theta), k * np.sin(theta)
        self._deep = np.exp(-2.0 * k * p.depth_m)
        # (e^{-kd} +- e^{-k(2h-d)}) / (1 -+ e^{-2kh}): the cosh and sinh ratios of the depth
        # decay, in a form that neither overflows nor loses a deep pool
        self._inv_sinh = 1.0 / (1.0 - self._deep)
        self._inv_cosh = 1.0 / (1.0 + self._deep)
        ct = np.cos(theta)
        st = np.sin(theta)
        aw, aw2, z = amp * omega, amp * omega * omega, np.zeros(n)
        # rows: eta, deta/dn, deta/de, deta/dt, u_n, u_e, u_up, a_n, a_e, a_up, head, dhead/dt;
        # columns: the blocks patch() stacks (cos, sin, ch cos, ch sin, sh sin, sh cos, kp cos,
        # kp sin), so one patch is one product
        rows = [
            (amp, z, z, z, z, z, z, z), (z, -amp * self.kn, z, z, z, z, z, z),
            (z, -amp * self.ke, z, z, z, z, z, z), (z, aw, z, z, z, z, z, z),
            (z, z, aw * ct, z, z, z, z, z), (z, z, aw * st, z, z, z, z, z),
            (z, z, z, z, aw, z, z, z), (z, z, z, aw2 * ct, z, z, z, z),
            (z, z, z, aw2 * st, z, z, z, z), (z, z, z, z, z, -aw2, z, z),
            (z, z, z, z, z, z, amp, z), (z, z, z, z, z, z, z, aw)]
        self._coef = np.array([np.concatenate(r) for r in rows])

    def elevation_m(self, n_m: float, e_m: float, t_s: float) -> float:
        """The surface's elevation (m, up) at (n_m, e_m) at time t_s: the whole sum."""
        if not self.waves:
            return 0.0
        th = self.kn * n_m + self.ke * e_m - self.omega_rad_s * t_s + self.phase_rad
        return float(np.dot(self.amp_m, np.cos(th)))

    def elevation_series_m(self, n_m: float, e_m: float, t_s: np.ndarray) -> np.ndarray:
        """The elevation at one point over an array of times (for records and figures)."""
        if not self.waves:
            return np.zeros_like(np.asarray(t_s, dtype=float))
        th = (self.kn * n_m + self.ke * e_m + self.phase_rad)[None, :] - np.outer(
            t_s, self.omega_rad_s)
        return np.cos(th) @ self.amp_m

    def patch(self, n_m: float, e_m: float, d_m: float, t_s: float) -> Patch | None:
        """The sea at a point (NED, m) and time (s); None in a calm sea without current."""
        p = self.p
        if self.calm:
            return None
        cn, ce = p.current_n_m_s, p.current_e_m_s
        if not self.waves:
            return Patch(t_s, n_m, e_m, d_m, 0.0, 0.0, 0.0, 0.0, (cn, ce, 0.0), (0.0, 0.0, 0.0),
                         0.0, 0.0)
        th = self.kn * n_m + self.ke * e_m - self.omega_rad_s * t_s + self.phase_rad
        c, s = np.cos(th), np.sin(th)
        near = np.exp(-self.k_rad_m * d_m) if d_m > 0.0 else 1.0  # above the mean: its values
        far = self._deep / near
        ch, sh, kp = (near + far) * self._inv_sinh, (near - far) * self._inv_sinh, (
            near + far) * self._inv_cosh
        v = (self._coef @ np.concatenate((c, s, ch * c, ch * s, sh * s, sh * c, kp * c, kp * s))
             ).tolist()
        return Patch(t_s, n_m, e_m, d_m, v[0], v[1], v[2], v[3], (v[4] + cn, v[5] + ce, -v[6]),
                     (v[7], v[8], -v[9]), v[10], v[11])
