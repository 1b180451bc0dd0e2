"""Free flight: the rigid body's derivative and its RK4 step where nothing touches water, deck
or floor (sim.dynamics chooses it; the same physics as its general derivative, fewer branches).

With every thrust axis body up (most vehicles) the rotors' wrench is along body z and the RK4
step is one function of plain floats: each stage's derivative written out, the third column of
the rotation (hauv.frames.rotation's operations) at each stage, no position read (free flight
has no force that depends on where the vehicle is), so the same floats as four calls of
_deriv_air. A tilted rotor table steps through _deriv_air_tilted.
"""

from __future__ import annotations

import math
from collections.abc import Callable


class FreeFlight:
    """The free-flight derivatives and step of sim.dynamics.RigidBody (its constants)."""

    _air: tuple[float, float, float]
    _air_lat: tuple[float, float, float]
    _lat: tuple[float, float, float, float]
    _air_k: tuple[float, ...]
    _h: float
    _tz: float
    immersion: float

    rotation_of: Callable[[list[float]], tuple[float, ...]]  # sim.medium.RotorMedia's

    def _deriv_air(self, s: list[float], t: float, rot: tuple[float, ...] | None = None
                   ) -> list[float]:
        """deriv() where nothing touches water, deck or floor: the same physics, fewer branches
        (every thrust axis body up). rot: hauv.frames.rotation of s's quaternion, if known."""
        n, e, d, vn, ve, vd, qw, qx, qy, qz, p, q, r = s
        if rot is None:  # the third column of hauv.frames.rotation, its operations
            r02 = 2 * (qx * qz + qw * qy)
            r12 = 2 * (qy * qz - qw * qx)
            r22 = 1 - 2 * (qx * qx + qy * qy)
        else:
            r02, r12, r22 = rot[2], rot[5], rot[8]
        fz, tx, ty = self._air
        inv_m, g, drag, c, ix, iy, iz, izy, ixz, iyx = self._air_k
        k = drag * math.sqrt(vn * vn + ve * ve + vd * vd)
        h = self._h
        self.immersion = 0.0
        return [vn, ve, vd,
                (r02 * fz + k * vn) * inv_m,
                (r12 * fz + k * ve) * inv_m,
                (r22 * fz + k * vd) * inv_m + g,
                -0.5 * (qx * p + qy * q + qz * r),
                0.5 * (qw * p + qy * r - qz * q),
                0.5 * (qw * q - qx * r + qz * p),
                0.5 * (qw * r + qx * q - qy * p),
                (tx - q * h - c * p - izy * q * r) / ix,
                (ty + p * h - c * q - ixz * r * p) / iy,
                (self._tz - c * r - iyx * p * q) / iz]

    def _deriv_air_tilted(self, s: list[float], t: float, rot: tuple[float, ...] | None = None
                          ) -> list[float]:
        """_deriv_air with thrust off body z: its lateral force and moment about z, and the
        reaction and gyroscopic torques of axes off body z."""
        n, e, d, vn, ve, vd, qw, qx, qy, qz, p, q, r = s
        if rot is None:  # hauv.frames.rotation, its operations
            xx, yy, zz = qx * qx, qy * qy, qz * qz
            xy, xz, yz = qx * qy, qx * qz, qy * qz
            wx, wy, wz = qw * qx, qw * qy, qw * qz
            r00, r01, r02 = 1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)
            r10, r11, r12 = 2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)
            r20, r21, r22 = 2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)
        else:
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
        fz, tx, ty = self._air
        fbx, fby, tzb = self._air_lat
        lx, ly, hx, hy = self._lat
        inv_m, g, drag, c, ix, iy, iz, izy, ixz, iyx = self._air_k
        k = drag * math.sqrt(vn * vn + ve * ve + vd * vd)
        h = self._h
        self.immersion = 0.0
        tx += lx + r * hy
        ty += ly - r * hx
        tz = self._tz + tzb + q * hx - p * hy
        return [vn, ve, vd,
                (r00 * fbx + r01 * fby + r02 * fz + k * vn) * inv_m,
                (r10 * fbx + r11 * fby + r12 * fz + k * ve) * inv_m,
                (r20 * fbx + r21 * fby + r22 * fz + k * vd) * inv_m + g,
                -0.5 * (qx * p + qy * q + qz * r),
                0.5 * (qw * p + qy * r - qz * q),
                0.5 * (qw * q - qx * r + qz * p),
                0.5 * (qw * r + qx * q - qy * p),
                (tx - q * h - c * p - izy * q * r) / ix,
                (ty + p * h - c * q - ixz * r * p) / iy,
                (tz - c * r - iyx * p * q) / iz]

    def _step_air(self, s: list[float], t: float, dt: float) -> list[float]:
        """The state after an RK4 step of _deriv_air from s over dt (s), written out."""
        fz, tx, ty = self._air
        inv_m, g, drag, c, ix, iy, iz, izy, ixz, iyx = self._air_k
        h, tz = self._h, self._tz
        sqrt = math.sqrt
        h2 = 0.5 * dt
        n0, e0, d0, vn0, ve0, vd0, qw0, qx0, qy0, qz0, p0, q0, r0 = s
        rot = self.rotation_of(s)
        # stage 1, at s
        r02, r12, r22 = rot[2], rot[5], rot[8]
        k = drag * sqrt(vn0 * vn0 + ve0 * ve0 + vd0 * vd0)
        a3 = (r02 * fz + k * vn0) * inv_m
        a4 = (r12 * fz + k * ve0) * inv_m
        a5 = (r22 * fz + k * vd0) * inv_m + g
        a6 = -0.5 * (qx0 * p0 + qy0 * q0 + qz0 * r0)
        a7 = 0.5 * (qw0 * p0 + qy0 * r0 - qz0 * q0)
        a8 = 0.5 * (qw0 * q0 - qx0 * r0 + qz0 * p0)
        a9 = 0.5 * (qw0 * r0 + qx0 * q0 - qy0 * p0)
        a10 = (tx - q0 * h - c * p0 - izy * q0 * r0) / ix
        a11 = (ty + p0 * h - c * q0 - ixz * r0 * p0) / iy
        a12 = (tz - c * r0 - iyx * p0 * q0) / iz
        # stage 2, half a step on stage 1's derivative
        b0, b1, b2 = vn, ve, vd = vn0 + h2 * a3, ve0 + h2 * a4, vd0 + h2 * a5
        qw, qx, qy, qz = qw0 + h2 * a6, qx0 + h2 * a7, qy0 + h2 * a8, qz0 + h2 * a9
        p, q, r = p0 + h2 * a10, q0 + h2 * a11, r0 + h2 * a12
        r02 = 2 * (qx * qz + qw * qy)
        r12 = 2 * (qy * qz - qw * qx)
        r22 = 1 - 2 * (qx * qx + qy * qy)
        k = drag * sqrt(vn * vn + ve * ve + vd * vd)
        b3 = (r02 * fz + k * vn) * inv_m
        b4 = (r12 * fz + k * ve) * inv_m
        b5 = (r22 * fz + k * vd) * inv_m + g
        b6 = -0.5 * (qx * p + qy * q + qz * r)
        b7 = 0.5 * (qw * p + qy * r - qz * q)
        b8 = 0.5 * (qw * q - qx * r + qz * p)
        b9 = 0.5 * (qw * r + qx * q - qy * p)
        b10 = (tx - q * h - c * p - izy * q * r) / ix
        b11 = (ty + p * h - c * q - ixz * r * p) / iy
        b12 = (tz - c * r - iyx * p * q) / iz
        # stage 3, half a step on stage 2's
        c0, c1, c2 = vn, ve, vd = vn0 + h2 * b3, ve0 + h2 * b4, vd0 + h2 * b5
        qw, qx, qy, qz = qw0 + h2 * b6, qx0 + h2 * b7, qy0 + h2 * b8, qz0 + h2 * b9
        p, q, r = p0 + h2 * b10, q0 + h2 * b11, r0 + h2 * b12
        r02 = 2 * (qx * qz + qw * qy)
        r12 = 2 * (qy * qz - qw * qx)
        r22 = 1 - 2 * (qx * qx + qy * qy)
        k = drag * sqrt(vn * vn + ve * ve + vd * vd)
        c3 = (r02 * fz + k * vn) * inv_m
        c4 = (r12 * fz + k * ve) * inv_m
        c5 = (r22 * fz + k * vd) * inv_m + g
        c6 = -0.5 * (qx * p + qy * q + qz * r)
        c7 = 0.5 * (qw * p + qy * r - qz * q)
        c8 = 0.5 * (qw * q - qx * r + qz * p)
        c9 = 0.5 * (qw * r + qx * q - qy * p)
        c10 = (tx - q * h - c * p - izy * q * r) / ix
        c11 = (ty + p * h - c * q - ixz * r * p) / iy
        c12 = (tz - c * r - iyx * p * q) / iz
        # stage 4, a whole step on stage 3's
        vn, ve, vd = vn0 + dt * c3, ve0 + dt * c4, vd0 + dt * c5
        qw, qx, qy, qz = qw0 + dt * c6, qx0 + dt * c7, qy0 + dt * c8, qz0 + dt * c9
        p, q, r = p0 + dt * c10, q0 + dt * c11, r0 + dt * c12
        r02 = 2 * (qx * qz + qw * qy)
        r12 = 2 * (qy * qz - qw * qx)
        r22 = 1 - 2 * (qx * qx + qy * qy)
        k = drag * sqrt(vn * vn + ve * ve + vd * vd)
        d3 = (r02 * fz + k * vn) * inv_m
        d4 = (r12 * fz + k * ve) * inv_m
        d5 = (r22 * fz + k * vd) * inv_m + g
        d6 = -0.5 * (qx * p + qy * q + qz * r)
        d7 = 0.5 * (qw * p + qy * r - qz * q)
        d8 = 0.5 * (qw * q - qx * r + qz * p)
        d9 = 0.5 * (qw * r + qx * q - qy * p)
        d10 = (tx - q * h - c * p - izy * q * r) / ix
        d11 = (ty + p * h - c * q - ixz * r * p) / iy
        d12 = (tz - c * r - iyx * p * q) / iz
        self.immersion = 0.0
        # the weighted sum, positions by the stages' velocities; the quaternion renormalised
        h6 = dt / 6.0
        qw = qw0 + h6 * (a6 + 2.0 * (b6 + c6) + d6)
        qx = qx0 + h6 * (a7 + 2.0 * (b7 + c7) + d7)
        qy = qy0 + h6 * (a8 + 2.0 * (b8 + c8) + d8)
        qz = qz0 + h6 * (a9 + 2.0 * (b9 + c9) + d9)
        qn = 1.0 / sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        return [n0 + h6 * (vn0 + 2.0 * (b0 + c0) + vn), e0 + h6 * (ve0 + 2.0 * (b1 + c1) + ve),
                d0 + h6 * (vd0 + 2.0 * (b2 + c2) + vd),
                vn0 + h6 * (a3 + 2.0 * (b3 + c3) + d3), ve0 + h6 * (a4 + 2.0 * (b4 + c4) + d4),
                vd0 + h6 * (a5 + 2.0 * (b5 + c5) + d5),
                qw * qn, qx * qn, qy * qn, qz * qn,
                p0 + h6 * (a10 + 2.0 * (b10 + c10) + d10),
                q0 + h6 * (a11 + 2.0 * (b11 + c11) + d11),
                r0 + h6 * (a12 + 2.0 * (b12 + c12) + d12)]
