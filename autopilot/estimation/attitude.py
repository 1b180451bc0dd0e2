"""Attitude from gyro, accelerometer and magnetometer: a Mahony complementary filter.

The accelerometer pulls roll and pitch towards the measured down direction, faded out as
|f| leaves g (thrust transients at the surface, contact); the magnetometer corrects heading
only, about the world down axis, against the site's magnetic declination; an integral term
tracks the gyro bias. While GPS velocity is fresh, its innovation (GPS less the horizontal
filter's velocity) turns the attitude instead: an attitude error rotates the specific force,
the integrated acceleration walks away from GPS, and the innovation says which way (the
coupling an EKF finds through its cross-covariance). That needs no differenced GPS velocity,
so it does not lag a braking tilt, and it leaves no steady velocity error at rest; the
accelerometer's levelling is then scaled by EST_ACC_AIDED. Pure: dt is an argument.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.messages import AttitudeEstimate
from hauv.frames import quat_integrate, rotation


@dataclass(frozen=True, slots=True)
class AttitudeParams:
    kp: float
    ki: float
    acc_gate: float
    mag_kp: float
    declination_rad: float
    g_m_s2: float
    gyro_cal_s: float = 0.0  # the gyro averaged this long at rest, at boot, as its bias
    vel_tilt: float = 0.0  # 1/s^2: the tilt correction from a velocity innovation
    acc_aided: float = 1.0  # the accelerometer correction's share while velocity-aided

    @classmethod
    def from_values(cls, p: Mapping[str, Any]) -> AttitudeParams:
        return cls(p["EST_ATT_KP"], p["EST_ATT_KI"], p["EST_ACC_GATE"], p["EST_MAG_KP"],
                   math.radians(p["mag_declination_deg"]), p["g_air_m_s2"],
                   p["EST_GYRO_CAL_S"], p["EST_VEL_TILT"], p["EST_ACC_AIDED"])


GYRO_CAL_MOVING_RAD_S = 0.05  # a boot gyro sample this far from the mean: not at rest


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class AttitudeFilter:
    """q (w, x, y, z) body FRD -> NED and the gyro bias (rad/s, FRD)."""

    def __init__(self, params: AttitudeParams) -> None:
        self.p = params
        self.q = [1.0, 0.0, 0.0, 0.0]
        self.bias = [0.0, 0.0, 0.0]
        self.initialised = False  # until a sample at about 1 g levels it (see update)
        self._cal = [0.0, 0.0, 0.0, 0.0, 0.0]  # the boot gyro calibration: sums x y z, n, s
        self.calibrated = params.gyro_cal_s <= 0.0
        self._rot_of: list[float] | None = None  # the q whose rotation _rot is
        self._rot = rotation(1.0, 0.0, 0.0, 0.0)

    def rotation(self) -> tuple[float, ...]:
        """R of q (body FRD -> NED, row-major, hauv.frames.rotation), made once per q: the
        tick's other stages take it from here."""
        q = self.q
        if self._rot_of is not q:
            self._rot_of, self._rot = q, rotation(*q)
        return self._rot

    @property
    def ready(self) -> bool:
        """Levelled, and the gyro bias calibrated at boot."""
        return self.initialised and self.calibrated

    def _calibrate(self, dt: float, gyro: tuple[float, float, float]) -> None:
        """Average the gyro at rest for gyro_cal_s (as ArduPilot's gyro calibration at
        startup): the bias the integral term would take tens of seconds to learn, and meanwhile
        a tilt error of bias / kp (0.01 rad/s: 2 deg) that dead reckoning under water turns
        into drift. A rate far from the average so far is the vehicle moving: start again."""
        c = self._cal
        n = c[3]
        if n and max(abs(g - c[i] / n) for i, g in enumerate(gyro)) > GYRO_CAL_MOVING_RAD_S:
            c[:] = [0.0, 0.0, 0.0, 0.0, 0.0]
        c[0] += gyro[0]
        c[1] += gyro[1]
        c[2] += gyro[2]
        c[3] += 1.0
        c[4] += dt
        if c[4] + 1e-9 >= self.p.gyro_cal_s:
            self.bias = [c[0] / c[3], c[1] / c[3], c[2] / c[3]]
            self.calibrated = True

    def align(self, accel: tuple[float, float, float], mag: tuple[float, float, float]) -> None:
        """Level from the accelerometer and heading from the magnetometer (vehicle at rest)."""
        ax, ay, az = accel
        roll = math.atan2(-ay, -az)
        pitch = math.atan2(ax, math.hypot(ay, az))
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        mx, my, mz = mag
        # field in the levelled frame (undo roll, then pitch)
        hn = mx * cp + (my * sr + mz * cr) * sp
        he = my * cr - mz * sr
        yaw = _wrap(math.atan2(-he, hn) + self.p.declination_rad)
        cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
        cp2, sp2 = math.cos(pitch / 2), math.sin(pitch / 2)
        cr2, sr2 = math.cos(roll / 2), math.sin(roll / 2)
        self.q = [cr2 * cp2 * cy + sr2 * sp2 * sy, sr2 * cp2 * cy - cr2 * sp2 * sy,
                  cr2 * sp2 * cy + sr2 * cp2 * sy, cr2 * cp2 * sy - sr2 * sp2 * cy]
        self.initialised = True

    def update(self, dt: float, gyro: tuple[float, float, float],
               accel: tuple[float, float, float], mag: tuple[float, float, float],
               accel_ned_ref: tuple[float, float, float] = (0.0, 0.0, 0.0),
               vel_innov_ne: tuple[float, float] | None = None
               ) -> AttitudeEstimate:
        """Advance by dt (s) with one IMU sample (rad/s, m/s^2 specific force, gauss; FRD).

        accel_ned_ref is the vehicle's acceleration (m/s^2, NED) from another source (GPS
        velocity): the specific force is then expected along accel_ned_ref - g, not -g, so a
        tilted, accelerating multirotor is not pulled towards level. vel_innov_ne (m/s, north
        and east; None when GPS velocity is not fresh) is the last GPS velocity less the
        estimate's: the attitude turns about the world axis that moves the rotated specific
        force u towards u + innovation, at vel_tilt (u x innovation) / |u|^2 rad/s.
        """
        p = self.p
        if not self.initialised:
            ax, ay, az = accel
            if abs(math.sqrt(ax * ax + ay * ay + az * az) / p.g_m_s2 - 1.0) > 0.5 * p.acc_gate:
                # no gravity to level on yet (free fall, a thrust transient): wait for one
                return AttitudeEstimate(tuple(self.q), gyro, (0.0, 0.0, 0.0))
            self.align(accel, mag)
        if not self.calibrated:
            self._calibrate(dt, gyro)
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self.rotation()
        ex = ey = ez = 0.0
        ax, ay, az = accel
        na = math.sqrt(ax * ax + ay * ay + az * az)
        rn, re, rd = accel_ned_ref
        rd -= p.g_m_s2  # expected specific force, NED
        nr = math.sqrt(rn * rn + re * re + rd * rd)
        if na > 1e-6 and nr > 1e-6:
            w = 1.0 - abs(na / nr - 1.0) / p.acc_gate
            if w > 0.0:
                # measured (-f/|f|) x expected (-f_ref/|f_ref| in body axes)
                dx, dy, dz = -ax / na, -ay / na, -az / na
                vx = -(r00 * rn + r10 * re + r20 * rd) / nr
                vy = -(r01 * rn + r11 * re + r21 * rd) / nr
                vz = -(r02 * rn + r12 * re + r22 * rd) / nr
                if vel_innov_ne is not None:
                    w *= p.acc_aided
                ex = w * (dy * vz - dz * vy)
                ey = w * (dz * vx - dx * vz)
                ez = w * (dx * vy - dy * vx)
        tx = ty = tz = 0.0
        if vel_innov_ne is not None and na > 1e-6 and p.vel_tilt > 0.0:
            un = r00 * ax + r01 * ay + r02 * az
            ue = r10 * ax + r11 * ay + r12 * az
            ud = r20 * ax + r21 * ay + r22 * az
            k = p.vel_tilt / (na * na)
            vn_, ve_ = vel_innov_ne
            wxn, wye, wzd = -ud * ve_ * k, ud * vn_ * k, (un * ve_ - ue * vn_) * k
            tx = r00 * wxn + r10 * wye + r20 * wzd
            ty = r01 * wxn + r11 * wye + r21 * wzd
            tz = r02 * wxn + r12 * wye + r22 * wzd
        mx, my, mz = mag
        hn = r00 * mx + r01 * my + r02 * mz
        he = r10 * mx + r11 * my + r12 * mz
        mx_ = my_ = mz_ = 0.0
        if hn * hn + he * he > 1e-12:
            # heading error about world down, applied along down in body axes
            yaw_err = _wrap(p.declination_rad - math.atan2(he, hn))
            mx_, my_, mz_ = yaw_err * r20, yaw_err * r21, yaw_err * r22
        b = self.bias
        b[0] -= p.ki * (ex + mx_) * dt
        b[1] -= p.ki * (ey + my_) * dt
        b[2] -= p.ki * (ez + mz_) * dt
        wx = gyro[0] - b[0] + p.kp * ex + p.mag_kp * mx_ + tx
        wy = gyro[1] - b[1] + p.kp * ey + p.mag_kp * my_ + ty
        wz = gyro[2] - b[2] + p.kp * ez + p.mag_kp * mz_ + tz
        self.q = quat_integrate(self.q, (wx, wy, wz), dt)
        return AttitudeEstimate(tuple(self.q), (gyro[0] - b[0], gyro[1] - b[1], gyro[2] - b[2]),
                                (b[0], b[1], b[2]))
