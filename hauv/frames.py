"""Frames and the one quaternion convention of the project (simulator and autopilot).

World NED (north, east, down; origin at home on the water surface), body FRD (forward, right,
down; origin at the CG). Quaternions are (w, x, y, z), scalar first, Hamilton, rotating body
FRD vectors into NED: v_ned = R(q) v_frd. This is HIL_STATE_QUATERNION's attitude_quaternion.
"""

from __future__ import annotations

import math

EARTH_RADIUS_M = 6378137.0  # WGS-84 equatorial radius: local NED <-> lat/lon near home


def rotation(qw: float, qx: float, qy: float, qz: float
             ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """Row-major R (body FRD -> NED) of a unit quaternion: (r00, r01, r02, r10, ..., r22)."""
    xx, yy, zz = qx * qx, qy * qy, qz * qz
    xy, xz, yz = qx * qy, qx * qz, qy * qz
    wx, wy, wz = qw * qx, qw * qy, qw * qz
    return (1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
            2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
            2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy))


def quat_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float
                    ) -> tuple[float, float, float, float]:
    """Quaternion of a 3-2-1 (yaw, pitch, roll) Euler sequence."""
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def euler_321(qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in rad of a quaternion."""
    roll = math.atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx))))
    yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return roll, pitch, yaw


def quat_integrate(q: list[float] | tuple[float, ...], rate_frd_rad_s: tuple[float, float, float],
                   dt: float) -> list[float]:
    """q advanced by a constant body rate over dt (exact rotation of angle |w| dt), unit norm."""
    wx, wy, wz = rate_frd_rad_s
    angle = math.sqrt(wx * wx + wy * wy + wz * wz) * dt
    if angle < 1e-12:
        return list(q)
    half = 0.5 * angle
    s = math.sin(half) / (angle / dt)
    dw, dx, dy, dz = math.cos(half), wx * s, wy * s, wz * s
    qw, qx, qy, qz = q
    out = [qw * dw - qx * dx - qy * dy - qz * dz,
           qw * dx + qx * dw + qy * dz - qz * dy,
           qw * dy - qx * dz + qy * dw + qz * dx,
           qw * dz + qx * dy - qy * dx + qz * dw]
    n = 1.0 / math.sqrt(sum(v * v for v in out))
    return [v * n for v in out]
