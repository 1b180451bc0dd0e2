"""A Doppler velocity log bottom-tracking the sea floor (a Water Linked A50's figures).

Sensor frame (the A50's): X forward, Z along the sensor axis, Y = Z x X. Mounting: its point
dvl_x/y/z_m in body FRD and its orientation dvl_roll/pitch/yaw_deg (3-2-1, sensor -> body);
all zero looks straight down with X forward. Four beams in a Janus X, dvl_beam_angle_deg off
the axis at azimuths 45, 135, 225 and 315 deg from X.

A ping happens at a frame (its centre: when its velocity is measured). Each beam is ray-cast to
the floor (sim.floor): it is good when it meets the floor in the water, within
dvl_max_incidence_deg of the floor's normal, with its range times cos(beam angle) (the altitude
of a level sensor over a flat floor, what the A50's 0.05-50 m counts) within
[dvl_range_min_m, dvl_range_max_m]. Bottom lock: the sensor in the water and at least three
good beams. A good beam measures (1 + dvl_scale_error) b . v + dvl_noise_m_s w, v the velocity
of the sensor point over the floor (v_CG + omega x r); the velocity is the least-squares
solution over the good beams (three or four), its covariance dvl_noise_m_s^2 (H^T H)^-1 and the
figure of merit (m/s, as the A50 reports one) the standard deviation of its worst axis. The
altitude is cos(beam angle) times the good beams' mean range (each with dvl_range_noise_m). A
locked ping is lost with probability dvl_dropout_prob (an invalid report: drivers drop it).
The report is ready dvl_latency_s after its ping; the next ping comes at the rate of the A50's
range mode for this ping's altitude (RATE_MODES), at SEARCH_HZ without lock.

The noise is the DVL's own stream of the run's seed (DVL_STREAM): enabling it changes none of
the other sensors' draws. Pure apart from that stream: time and state are arguments.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from itertools import combinations
from typing import Any

import numpy as np

from hauv.frames import quat_from_euler, rotation
from sim.floor import Floor

DVL_STREAM = 0xD71
# the A50's range modes: (altitude below which, report rate Hz); mid-points of its 5-6, 7-8
# and 2-4 Hz
RATE_MODES = ((0.6, 15.0), (3.0, 10.0), (14.0, 5.5), (36.0, 7.5), (math.inf, 3.0))
SEARCH_HZ = 3.0  # pings while there is no lock (or the sensor is out of the water)
BEAM_AZIMUTHS_DEG = (45.0, 135.0, 225.0, 315.0)
EPS_S = 1e-9

Vec3 = tuple[float, float, float]


def rate_hz(altitude_m: float) -> float:
    """The A50's report rate (Hz) at an altitude (m)."""
    for below, hz in RATE_MODES:
        if altitude_m < below:
            return hz
    return RATE_MODES[-1][1]


def beam_axes(beam_angle_deg: float) -> tuple[Vec3, ...]:
    """The four beams' unit vectors in the sensor frame."""
    a = math.radians(beam_angle_deg)
    sa, ca = math.sin(a), math.cos(a)
    return tuple((sa * math.cos(math.radians(az)), sa * math.sin(math.radians(az)), ca)
                 for az in BEAM_AZIMUTHS_DEG)


@dataclass(frozen=True, slots=True)
class DvlParams:
    """The DVL's declarations (params/vehicle.yaml, underwater_nav)."""

    pos_frd_m: Vec3
    mount_rpy_deg: Vec3
    beam_angle_deg: float
    range_min_m: float
    range_max_m: float
    max_incidence_deg: float
    noise_m_s: float
    scale_error: float
    range_noise_m: float
    dropout_prob: float
    latency_s: float

    @classmethod
    def from_values(cls, v: dict[str, Any]) -> DvlParams:
        return cls((v["dvl_x_m"], v["dvl_y_m"], v["dvl_z_m"]),
                   (v["dvl_roll_deg"], v["dvl_pitch_deg"], v["dvl_yaw_deg"]),
                   v["dvl_beam_angle_deg"], v["dvl_range_min_m"], v["dvl_range_max_m"],
                   v["dvl_max_incidence_deg"], v["dvl_noise_m_s"], v["dvl_scale_error"],
                   v["dvl_range_noise_m"], v["dvl_dropout_prob"], v["dvl_latency_s"])


@dataclass(frozen=True, slots=True)
class DvlReport:
    """One bottom-locked DVL report, as a driver forwards it (body FRD axes, the mounting
    rotation undone; the velocity is the sensor point's: the lever arm is the receiver's)."""

    time_usec: int  # the ping's centre: when the velocity was measured
    sent_usec: int  # the frame it is sent in (ready dvl_latency_s later)
    vel_frd_m_s: Vec3
    cov_frd_m2_s2: tuple[float, ...]  # 3 x 3, row-major, body FRD axes
    fom_m_s: float
    altitude_m: float  # along the sensor axis
    altitude_std_m: float  # its stated 1-sigma
    beams: int  # good beams in the solution: 3 or 4
    range_min_m: float  # the sensor's declared range
    range_max_m: float
    true_vel_frd_m_s: Vec3  # truth: the sensor point's velocity then (not sent)
    axis_frd: Vec3 = (0.0, 0.0, 1.0)  # the sensor's axis (its Z) in body FRD: the mount


@dataclass(frozen=True, slots=True)
class Ping:
    """What one ping saw (for tests and the log): per beam its range (m, inf: no return) and
    whether it was good; lock; the altitude (m, nan without lock)."""

    ranges_m: tuple[float, ...]
    good: tuple[bool, ...]
    in_water: bool
    locked: bool
    altitude_m: float


def _mat(rows) -> tuple[float, ...]:
    return tuple(float(x) for x in np.asarray(rows).ravel())


class Dvl:
    """The DVL of one vehicle over one floor (state layout: sim.dynamics)."""

    def __init__(self, p: DvlParams, floor: Floor, seed: int) -> None:
        self.p, self.floor = p, floor
        self._rng = np.random.default_rng((seed, DVL_STREAM))
        r, pi, y = (math.radians(a) for a in p.mount_rpy_deg)
        rbs = np.array(rotation(*quat_from_euler(r, pi, y))).reshape(3, 3)  # sensor -> body
        beams_s = np.array(beam_axes(p.beam_angle_deg))
        self.beams_frd = tuple(tuple(float(x) for x in rbs @ b) for b in beams_s)
        self.axis_frd: Vec3 = tuple(float(x) for x in rbs[:, 2])  # type: ignore[assignment]
        self._cos_beam = math.cos(math.radians(p.beam_angle_deg))
        self._cos_inc = math.cos(math.radians(p.max_incidence_deg))
        # per set of good beams: the least-squares map (3 x k, beam velocities -> body FRD
        # velocity), the covariance in body axes and the figure of merit (sensor axes)
        self._solve: dict[tuple[int, ...], tuple[tuple[float, ...], tuple[float, ...], float]] = {}
        var = p.noise_m_s ** 2
        for k in (4, 3):
            for idx in combinations(range(4), k):
                h = beams_s[list(idx)]
                inv = np.linalg.inv(h.T @ h)
                cov_s = var * inv
                cov_b = rbs @ cov_s @ rbs.T
                cov_b[abs(cov_b) < 1e-12 * var] = 0.0  # rounding, not correlation
                self._solve[idx] = (_mat(rbs @ inv @ h.T), _mat(cov_b),
                                    float(math.sqrt(max(np.diag(cov_s)))))
        self.next_ping_s = 0.0
        self._pending: deque[tuple[float, DvlReport]] = deque()
        self.last_ping: Ping | None = None

    def step(self, t_s: float, s: list[float], eta_m: float = 0.0) -> DvlReport | None:
        """The report sent in the frame at t_s (s; state s, the local surface eta_m above the
        mean), if one is ready: pings when one is due, then sends the oldest ready report."""
        if t_s + EPS_S >= self.next_ping_s:
            ping, rep = self.ping(t_s, s, eta_m)
            self.last_ping = ping
            self.next_ping_s = t_s + 1.0 / (rate_hz(ping.altitude_m) if ping.locked
                                            else SEARCH_HZ)
            if rep is not None:
                self._pending.append((t_s + self.p.latency_s, rep))
        pend = self._pending
        if pend and t_s + EPS_S >= pend[0][0]:
            return replace(pend.popleft()[1], sent_usec=round(t_s * 1e6))
        return None

    def ping(self, t_s: float, s: list[float], eta_m: float = 0.0
             ) -> tuple[Ping, DvlReport | None]:
        """One ping at t_s: what the beams saw, and the report if locked and not dropped."""
        p = self.p
        n, e, d, vn, ve, vd, qw, qx, qy, qz, wp, wq, wr = s[:13]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(qw, qx, qy, qz)
        x, y, z = p.pos_frd_m
        sn = n + r00 * x + r01 * y + r02 * z
        se = e + r10 * x + r11 * y + r12 * z
        sd = d + r20 * x + r21 * y + r22 * z
        if sd + eta_m <= 0.0:  # out of the water: no ping, nothing drawn
            return Ping((math.inf,) * 4, (False,) * 4, False, False, math.nan), None
        w = self._rng.standard_normal(8).tolist()
        drop = self._rng.random() < p.dropout_prob
        ranges, good = [], []
        lo, hi, cos_b = p.range_min_m, p.range_max_m, self._cos_beam
        for bx, by, bz in self.beams_frd:
            un = r00 * bx + r01 * by + r02 * bz
            ue = r10 * bx + r11 * by + r12 * bz
            ud = r20 * bx + r21 * by + r22 * bz
            dist, cos_inc = self.floor.ray_m(sn, se, sd, un, ue, ud)
            ranges.append(dist)
            good.append(cos_inc >= self._cos_inc and lo <= dist * cos_b <= hi)
        idx = tuple(i for i in range(4) if good[i])
        if len(idx) < 3:
            return Ping(tuple(ranges), tuple(good), True, False, math.nan), None
        alt = cos_b * sum(ranges[i] + p.range_noise_m * w[4 + i] for i in idx) / len(idx)
        ping = Ping(tuple(ranges), tuple(good), True, True, alt)
        if drop:
            return ping, None
        # the sensor point's velocity in body axes: R^T v + omega x r
        vx = r00 * vn + r10 * ve + r20 * vd + wq * z - wr * y
        vy = r01 * vn + r11 * ve + r21 * vd + wr * x - wp * z
        vz = r02 * vn + r12 * ve + r22 * vd + wp * y - wq * x
        gain = 1.0 + p.scale_error
        meas = [gain * (bx * vx + by * vy + bz * vz) + p.noise_m_s * w[i]
                for i, (bx, by, bz) in enumerate(self.beams_frd) if i in idx]
        lsq, cov, fom = self._solve[idx]
        k = len(idx)
        vel = tuple(sum(lsq[row * k + j] * meas[j] for j in range(k)) for row in range(3))
        usec = round(t_s * 1e6)
        return ping, DvlReport(usec, usec, vel, cov, fom, alt,  # type: ignore[arg-type]
                               cos_b * p.range_noise_m / math.sqrt(k), k, lo, hi, (vx, vy, vz),
                               self.axis_frd)
