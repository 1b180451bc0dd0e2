"""Attitude (quaternion error, P) -> body-rate demand -> body-rate PID -> torque (N m, FRD)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.control.pid import Pid
from hauv.frames import quat_from_euler


@dataclass(frozen=True, slots=True)
class AttitudeGains:
    rate_kp: float
    rate_ki: float
    rate_imax: float
    att_kp: float
    rate_max: float
    inertia_kg_m2: tuple[float, float, float]

    @classmethod
    def from_values(cls, p: Mapping[str, Any]) -> AttitudeGains:
        return cls(p["RATE_KP"], p["RATE_KI"], p["RATE_IMAX"], p["ATT_KP"], p["ATT_RATE_MAX"],
                   (p["ixx_kg_m2"], p["iyy_kg_m2"], p["izz_kg_m2"]))


def rate_demand(q: tuple[float, ...], q_sp: tuple[float, ...], kp: float, rate_max: float
                ) -> tuple[float, float, float]:
    """Body rates (rad/s) turning q towards q_sp: 2 kp times the vector part of q^-1 q_sp,
    taking the short way round, scaled down so no axis exceeds rate_max."""
    w, x, y, z = q
    a, b, c, d = q_sp
    # q^-1 (x) q_sp, q unit: conjugate of q times q_sp
    ew = w * a + x * b + y * c + z * d
    ex = w * b - x * a - y * d + z * c
    ey = w * c + x * d - y * a - z * b
    ez = w * d - x * c + y * b - z * a
    k = 2.0 * kp * (1.0 if ew >= 0.0 else -1.0)
    rx, ry, rz = k * ex, k * ey, k * ez
    big = max(abs(rx), abs(ry), abs(rz))
    if big > rate_max:  # scale the vector, keeping its direction
        f = rate_max / big
        rx, ry, rz = rx * f, ry * f, rz * f
    return rx, ry, rz


class AttitudeController:
    """Attitude P and body-rate PI per axis; torque = inertia times angular acceleration."""

    def __init__(self, gains: AttitudeGains) -> None:
        self.g = gains
        self.rate = [Pid(gains.rate_kp, gains.rate_ki, i_max=gains.rate_imax) for _ in range(3)]

    def reset(self) -> None:
        for pid in self.rate:
            pid.reset()

    def set_gains(self, gains: AttitudeGains) -> None:
        """New gains (the integrators are kept)."""
        self.g = gains
        for pid in self.rate:
            pid.kp, pid.ki, pid.i_max = gains.rate_kp, gains.rate_ki, gains.rate_imax

    def update(self, dt: float, q: tuple[float, ...], rate_frd: tuple[float, float, float],
               q_sp: tuple[float, ...], hold: tuple[bool, bool, bool] = (False, False, False)
               ) -> tuple[float, float, float]:
        """Torque demand (N m, body FRD) to bring q to q_sp; hold[i] stops axis i's
        integrator (the allocator could not give that axis what it asked)."""
        return self.rate_torque(dt, rate_frd, self.rate_setpoint(q, q_sp), hold)

    def rate_setpoint(self, q: tuple[float, ...], q_sp: tuple[float, ...]
                      ) -> tuple[float, float, float]:
        """The attitude loop: body rates (rad/s, FRD) towards q_sp."""
        return rate_demand(q, q_sp, self.g.att_kp, self.g.rate_max)

    def rate_torque(self, dt: float, rate_frd: tuple[float, float, float],
                    sp: tuple[float, float, float],
                    hold: tuple[bool, bool, bool] = (False, False, False)
                    ) -> tuple[float, float, float]:
        """The rate loop: torque (N m, FRD) to fly body rates sp."""
        ix, iy, iz = self.g.inertia_kg_m2
        px, py, pz = self.rate
        hx, hy, hz = hold
        return (ix * px.update(dt, sp[0], rate_frd[0], hx, hx),
                iy * py.update(dt, sp[1], rate_frd[1], hy, hy),
                iz * pz.update(dt, sp[2], rate_frd[2], hz, hz))


def tilt_quat(yaw_rad: float, force_ned: tuple[float, float, float], tilt_max_rad: float
              ) -> tuple[float, float, float, float]:
    """The attitude whose thrust axis (-z body) points along force_ned, the demanded thrust
    direction in NED (for an acceleration demand a: a minus gravity, e.g. (0, 0, -1) to hover),
    at heading yaw_rad, tilt limited to tilt_max_rad."""
    fx, fy, fz = force_ned
    norm = math.sqrt(fx * fx + fy * fy + fz * fz)
    if norm < 1e-9 or fz >= 0.0:
        fx, fy, fz, norm = 0.0, 0.0, -1.0, 1.0
    tilt = math.acos(max(-1.0, min(1.0, -fz / norm)))
    if tilt > tilt_max_rad:
        h = math.hypot(fx, fy)
        fx, fy = fx / h * math.tan(tilt_max_rad) * -fz, fy / h * math.tan(tilt_max_rad) * -fz
    # rotate the horizontal demand into the heading frame: pitch forward for +x, roll for +y
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    fwd = cy * fx + sy * fy
    right = -sy * fx + cy * fy
    pitch = math.atan2(-fwd, -fz)  # nose down (negative pitch) to accelerate forward
    roll = math.atan2(right * math.cos(pitch), -fz)
    return quat_from_euler(roll, pitch, yaw_rad)
