"""6-DOF rigid body across air and water: Newton-Euler (paper eqs 4-7), fixed-step RK4.

State, plain floats: [n, e, d (m, NED), vn, ve, vd (m/s, NED), qw, qx, qy, qz (body FRD -> NED,
Hamilton, scalar first), p, q, r (rad/s, body FRD)]. Home is on the water surface, so d > 0 is
under water. Per step the rotor speeds and motor torques are held (they come from the motor
model); within the step every RK4 stage recomputes each rotor's height from the full pose
(eq 18 with attitude), its density across a smooth surface band, the immersed hull volume and
its centre, drag, added mass, damping and contact. Far from the surface, deck and floor the
same physics takes a fast path with per-step sums, which is exact there.

Rotor i (hub r_i, unit thrust axis a_i, spin_z s_i, its own type's K_T, K_Q and inertia), at
speed w_i in density rho_i: force K_T rho_i w_i^2 a_i, moment r_i x that, the motor's reaction
torque s_i Q_motor a_i (its drag torque K_Q rho w^2 once steady: a CCW rotor yaws the body
clockwise) and the gyroscopic torque -w x H of the rotors' angular momentum H = sum I_i w_i
(-s_i a_i). With every axis body up (most vehicles) the sums run along body z alone.

In a sea with waves or a current (sim.sea) the surface is the local one: a patch, refreshed by
the simulator every few frames, gives the surface near the vehicle as a plane moving in time,
so a point at NED depth d and horizontal offset (dn, de) from the patch is under water by
d + eta + slope . (dn, de) + deta/dt (t - t0). Drag and added mass act on the velocity relative
to the water, and the water's acceleration adds its Froude-Krylov and added-mass forces
(rho V_sub + M_A) a_water: the linear pressure field's gradient and the added mass carried
with the flow. With no patch (the calm pool) the code is the pool's, float for float.

The hot path is plain floats with the model's constants held in tuples: the rotation of a
stage's quaternion is written out (hauv.frames.rotation's very operations, so the same floats),
each RK4 stage is one list, and the constants any stage would recompute are computed once with
the same operations in the same order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hauv.frames import quat_from_euler
from sim.contact import Floor, contact_wrench
from sim.freeflight import FreeFlight
from sim.medium import RotorMedia, band_signal
from sim.model import Model

__all__ = ["Effects", "RigidBody", "band_signal", "initial_state"]


@dataclass(frozen=True, slots=True)
class Effects:
    """Switches for the effects beyond the paper's equations (all on by default)."""

    gyroscopic: bool = True
    added_mass: bool = True
    angular_damping: bool = True
    drag: bool = True
    buoyancy_torque: bool = True  # off: buoyancy acts at the CG, the paper's g_water
    ventilation: bool = True
    contact: bool = True
    ideal_motors: bool = False  # the paper's model: rotor speed = command, no ESC or inertia


def initial_state(pos_ned_m: tuple[float, float, float], yaw_rad: float = 0.0,
                  pitch_rad: float = 0.0, roll_rad: float = 0.0) -> list[float]:
    """State at rest at pos_ned_m with the given 3-2-1 Euler attitude."""
    return [*pos_ned_m, 0.0, 0.0, 0.0, *quat_from_euler(roll_rad, pitch_rad, yaw_rad),
            0.0, 0.0, 0.0]


def _medium_k(frac: float, m: Model, added_on: bool) -> tuple:
    """What the general derivative computes from the immersed fraction alone, computed as it
    would: the drag factor -rho Cd A / 2, the angular damping's linear and quadratic factors,
    the added masses, the masses with them, the inertias with the added inertia and their
    differences in Euler's equations."""
    rho_a, rho_w, mass = m.rho_air_kg_m3, m.rho_water_kg_m3, m.mass_kg
    added_mass, added_inertia, cd_area = m.added_mass_kg, m.added_inertia, m.cd_area_m2
    damp_air, damp_water, drag_water = (m.ang_damp_air_nms, m.ang_damp_water_nms,
                                        m.ang_drag_water_m5)
    ixx, iyy, izz = m.ixx_kg_m2, m.iyy_kg_m2, m.izz_kg_m2
    rho = rho_a + frac * (rho_w - rho_a)
    max_, may, maz = frac * added_mass[0], frac * added_mass[1], frac * added_mass[2]
    scale = 1.0 + frac * added_inertia if added_on else 1.0
    ix, iy, iz = ixx * scale, iyy * scale, izz * scale
    return (-0.5 * rho * cd_area, damp_air + frac * damp_water, frac * rho_w * drag_water,
            max_, may, maz, mass + max_, mass + may, mass + maz, ix, iy, iz, iz - iy, ix - iz,
            iy - ix)


class RigidBody(RotorMedia, FreeFlight):
    """The vehicle's rigid-body state and its RK4 integration (see module docstring)."""

    def __init__(self, model: Model, effects: Effects, band_phases: list[float],
                 state: list[float]) -> None:
        self.m, self._floor = model, Floor.flat(model.floor_depth_m)  # the sim's own: sim.floor
        self.fx = effects
        self.phases = band_phases
        self.state = list(state)
        self._init_media(model, effects.ventilation)
        self.spin = [r.spin_z for r in model.rotors]
        # per-rotor constants as tuples; K_T and the inertia relative to the first rotor's
        # (1.0 when they are all the same: the sums then are those of one common K_T)
        rho_a, rho_w = model.rho_air_kg_m3, model.rho_water_kg_m3
        kts, inertias = model.rotor_k_t_m4, model.rotor_inertias_kg_m2
        self._upright = model.upright
        # upright with one K_T and one inertia (most vehicles): the sums of one common K_T
        self._uniform = model.upright and len(set(kts)) == 1 and len(set(inertias)) == 1
        self._kt_rel = tuple(k / kts[0] for k in kts)
        self._gyro_spin = tuple(r.spin_z * (i / inertias[0])
                                for r, i in zip(model.rotors, inertias, strict=True))
        self._i0 = inertias[0]
        self._ka, self._kw = kts[0] * rho_a, kts[0] * rho_w
        # in the surface band: hub, band half-width and width, K_T rho_air, K_T (rho_w - rho_a)
        self._band_rows = tuple((x, y, z, b, 2.0 * b, k * rho_a, k * (rho_w - rho_a))
                                for (x, y, z), b, k in zip(self._rotor_xyz, self._bands, kts,
                                                           strict=True))
        self._spin_rows = tuple(zip(self.rx, self.ry, self.spin))
        # a thrust axis off body up: each rotor's axis and r x a
        self._axes = model.rotor_axis_frd
        self._arms = tuple((y * az - z * ay, z * ax - x * az, x * ay - y * ax)
                           for (x, y, z), (ax, ay, az) in zip(self._rotor_xyz, self._axes,
                                                              strict=True))
        self._air_lat = self._water_lat = (0.0, 0.0, 0.0)  # force x, y and thrust moment z
        self._lat = (0.0, 0.0, 0.0, 0.0)  # reaction torque x, y; rotor momentum x, y
        # the free-flight derivative: along body z alone, or with thrust off it
        self._free = self._deriv_air if model.upright else self._deriv_air_tilted
        self._free_fused = model.upright  # its RK4 step written out: FreeFlight._step_air
        # hull elements: position, volume, half-extent and its double
        self._elems = tuple((x, y, z, v, hf, 2.0 * hf) for x, y, z, v, hf in zip(
            model.elem_x_m, model.elem_y_m, model.elem_z_m, model.elem_vol_m3,
            model.elem_half_m, strict=True))
        self._zeros = [0.0] * len(model.rotors)  # shared, never mutated
        self._w2 = self._zeros
        self._stopped = True  # every rotor stopped, no motor torque (set_rotors)
        self._air = (0.0, 0.0, 0.0)
        self._water = (0.0, 0.0, 0.0)
        self._tz = 0.0
        self._h = 0.0
        self.immersion = 0.0  # immersed hull volume fraction at the last derivative evaluation
        self.crest_m = 0.0  # the highest crest the sea can raise (m): widens the air fast path
        # constants of the free-flight derivative
        ix, iy, iz = model.ixx_kg_m2, model.iyy_kg_m2, model.izz_kg_m2
        self._air_k = (1.0 / model.mass_kg, model.g_m_s2,
                       -0.5 * model.rho_air_kg_m3 * model.cd_area_m2 if effects.drag else 0.0,
                       model.ang_damp_air_nms if effects.angular_damping else 0.0,
                       ix, iy, iz, iz - iy, ix - iz, iy - ix)
        # constants of the general derivative, each as the formula it stands for computes it
        m, g = model, model.g_m_s2
        self._gen_k = (g, m.reach_m, m.mass_kg, m.mass_kg * g, m.displaced_volume_m3,
                       rho_w * g * m.displaced_volume_m3, rho_w * g, m.cb_frd_m, m.pad_half_m,
                       m.pad_thickness_m + m.reach_m, m.pad_half_m + m.reach_m, m.wet_r_m,
                       m.wet_margin_m, m.wet_zmin_m, m.wet_zmax_m)
        self._fx_k = (effects.drag, effects.buoyancy_torque, effects.angular_damping,
                      effects.contact, effects.added_mass)
        self._near_d = self._floor.depth_ref_m - m.reach_m  # a flat floor's near_d_m
        # what the general derivative computes from the immersion, clear of the band
        self._air_mk = _medium_k(0.0, model, effects.added_mass)
        self._water_mk = _medium_k(1.0, model, effects.added_mass)

    @property
    def floor(self) -> Floor:
        """The sea floor the contact meets (sim.floor), set by the simulator."""
        return self._floor

    @floor.setter
    def floor(self, floor: Floor) -> None:
        self._floor = floor
        self._near_d = (floor.depth_ref_m - self.m.reach_m if floor.is_flat else None)

    # --- integration ----------------------------------------------------------------------
    def set_rotors(self, omega_rad_s: list[float], motor_torque_nm: list[float]) -> None:
        """Hold rotor speeds and motor torques for the next step; precompute the fast sums."""
        # every rotor stopped without torque (on the pad before arming): every term of the
        # sums below is a zero, every sum +0.0, as the loops would make them
        stopped = self._stopped = not any(omega_rad_s) and not any(motor_torque_nm)
        w2 = self._zeros if stopped else [w * w for w in omega_rad_s]
        self._w2 = w2
        ka, kw = self._ka, self._kw
        if self._uniform:
            s0 = sx = sy = tz = h = 0.0
            for x, y, sp, v, w, tq in () if stopped else zip(
                    self.rx, self.ry, self.spin, w2, omega_rad_s, motor_torque_nm):
                s0 += v
                sx += x * v
                sy += y * v
                tz -= sp * tq
                h += sp * w
            # thrust along -z body: force z, roll torque -y T, pitch torque +x T
            self._air = (-ka * s0, -ka * sy, ka * sx)
            self._water = (-kw * s0, -kw * sy, kw * sx)
            self._tz = tz
            self._h = self._i0 * h if self.fx.gyroscopic else 0.0
            return
        # per unit of K_T0 rho: sum c a and sum c (r x a); the reaction s Q a; momentum / I0
        fx = fy = fz = mx = my = mz = qx = qy = qz = hx = hy = hz = 0.0
        for (ax, ay, az), (cx, cy, cz), sp, kr, g, v, w, tq in () if stopped else zip(
                self._axes, self._arms, self.spin, self._kt_rel, self._gyro_spin, w2,
                omega_rad_s, motor_torque_nm):
            c = kr * v
            fx += c * ax
            fy += c * ay
            fz += c * az
            mx += c * cx
            my += c * cy
            mz += c * cz
            st = sp * tq
            qx += st * ax
            qy += st * ay
            qz += st * az
            gw = -g * w
            hx += gw * ax
            hy += gw * ay
            hz += gw * az
        self._air, self._air_lat = (ka * fz, ka * mx, ka * my), (ka * fx, ka * fy, ka * mz)
        self._water, self._water_lat = (kw * fz, kw * mx, kw * my), (kw * fx, kw * fy, kw * mz)
        self._tz = qz
        i0 = self._i0 if self.fx.gyroscopic else 0.0
        self._h = i0 * hz
        self._lat = (qx, qy, i0 * hx, i0 * hy)

    def step(self, t: float, dt: float) -> None:
        """Advance the state from t to t + dt (s) with classical RK4."""
        s = self.state
        h2 = 0.5 * dt
        # clear of water, deck and floor for the whole step: the free-flight derivative
        speed = abs(s[5]) + 50.0 * dt  # bound on the vertical speed within the step (50 m/s^2)
        free = s[2] < -self.m.reach_m - self.crest_m - speed * dt
        if free and self._free_fused:
            self.state = self._step_air(s, t, dt)
            return
        f = self._free if free else self.deriv
        s0, s1, s2, s3, s4, s5, s6, s7, s8, s9, s10, s11, s12 = s
        a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12 = f(s, t, self.rotation_of(s))
        # the free-flight derivative reads no position: its stages' positions are left as s's
        n, e, d = (s0, s1, s2) if free else (s0 + h2 * a0, s1 + h2 * a1, s2 + h2 * a2)
        b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11, b12 = f(
            [n, e, d, s3 + h2 * a3, s4 + h2 * a4, s5 + h2 * a5, s6 + h2 * a6, s7 + h2 * a7,
             s8 + h2 * a8, s9 + h2 * a9, s10 + h2 * a10, s11 + h2 * a11, s12 + h2 * a12], t + h2)
        n, e, d = (s0, s1, s2) if free else (s0 + h2 * b0, s1 + h2 * b1, s2 + h2 * b2)
        c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12 = f(
            [n, e, d, s3 + h2 * b3, s4 + h2 * b4, s5 + h2 * b5, s6 + h2 * b6, s7 + h2 * b7,
             s8 + h2 * b8, s9 + h2 * b9, s10 + h2 * b10, s11 + h2 * b11, s12 + h2 * b12], t + h2)
        n, e, d = (s0, s1, s2) if free else (s0 + dt * c0, s1 + dt * c1, s2 + dt * c2)
        d0, d1, d2, d3, d4, d5, d6, d7, d8, d9, d10, d11, d12 = f(
            [n, e, d, s3 + dt * c3, s4 + dt * c4, s5 + dt * c5, s6 + dt * c6, s7 + dt * c7,
             s8 + dt * c8, s9 + dt * c9, s10 + dt * c10, s11 + dt * c11, s12 + dt * c12], t + dt)
        h6 = dt / 6.0
        qw = s6 + h6 * (a6 + 2.0 * (b6 + c6) + d6)
        qx = s7 + h6 * (a7 + 2.0 * (b7 + c7) + d7)
        qy = s8 + h6 * (a8 + 2.0 * (b8 + c8) + d8)
        qz = s9 + h6 * (a9 + 2.0 * (b9 + c9) + d9)
        qn = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        self.state = [s0 + h6 * (a0 + 2.0 * (b0 + c0) + d0), s1 + h6 * (a1 + 2.0 * (b1 + c1) + d1),
                      s2 + h6 * (a2 + 2.0 * (b2 + c2) + d2), s3 + h6 * (a3 + 2.0 * (b3 + c3) + d3),
                      s4 + h6 * (a4 + 2.0 * (b4 + c4) + d4), s5 + h6 * (a5 + 2.0 * (b5 + c5) + d5),
                      qw * qn, qx * qn, qy * qn, qz * qn,
                      s10 + h6 * (a10 + 2.0 * (b10 + c10) + d10),
                      s11 + h6 * (a11 + 2.0 * (b11 + c11) + d11),
                      s12 + h6 * (a12 + 2.0 * (b12 + c12) + d12)]

    def deriv(self, s: list[float], t: float, rot: tuple[float, ...] | None = None
              ) -> list[float]:
        """Time derivative of the state (see module docstring for the layout). rot:
        hauv.frames.rotation of s's quaternion, if known."""
        (g, reach, mass, mass_g, vol, buoy_full, rho_w_g, cb, pad_half, pad_deep, pad_wide,
         wet_r, wet_margin, zmin, zmax) = self._gen_k
        drag_on, buoy_torque_on, damping_on, contact_on, added_on = self._fx_k
        n, e, d, vn, ve, vd, qw, qx, qy, qz, p, q, r = s
        if rot is None:  # hauv.frames.rotation, its operations
            xx, yy, zz = qx * qx, qy * qy, qz * qz
            xy, xz, yz = qx * qy, qx * qz, qy * qz
            wx, wy, wz = qw * qx, qw * qy, qw * qz
            rot = (1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
                   2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
                   2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy))
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
        sea = self._sea
        if sea is None:  # the calm pool: the water at rest, its surface at d = 0
            dl, l20, l21, l22 = d, r20, r21, r22
        else:
            a0, gn, ge, et, un, ue, ud, an_w, ae_w, ad_w = sea
            dl = d + a0 + gn * n + ge * e + et * t
            l20, l21, l22 = (r20 + gn * r00 + ge * r10, r21 + gn * r01 + ge * r11,
                             r22 + gn * r02 + ge * r12)
            un, ue, ud = un + an_w * t, ue + ae_w * t, ud + ad_w * t

        # rotors, hull buoyancy: fast paths when everything is clear of the surface band
        # (RotorMedia._medium_bound, written out)
        tx = ty = 0.0
        upright = self._upright
        side = math.sqrt(l20 * l20 + l21 * l21) * wet_r + wet_margin
        lo, hi = (l22 * zmin, l22 * zmax) if l22 >= 0.0 else (l22 * zmax, l22 * zmin)
        if dl + hi + side < 0.0:
            fz, tx, ty = self._air
            if not upright:
                fbx, fby, tzb = self._air_lat
            frac = 0.0
            buoy = 0.0
            cbx = cby = cbz = 0.0
            mk = self._air_mk
        elif dl + lo - side > 0.0:
            fz, tx, ty = self._water
            if not upright:
                fbx, fby, tzb = self._water_lat
            frac = 1.0
            buoy = buoy_full
            cbx, cby, cbz = cb
            mk = self._water_mk
        else:
            fz = 0.0
            w2 = self._w2
            if self._stopped:  # every thrust a zero: the sums' +0.0 (set_rotors)
                if not upright:
                    fbx = fby = tzb = 0.0
            elif upright:
                for i, (x, y, z, band, band2, kta, ktw) in enumerate(self._band_rows):
                    u = (dl + l20 * x + l21 * y + l22 * z + band) / band2
                    if u <= 0.0:
                        thrust = kta * w2[i]
                    elif u >= 1.0:
                        thrust = (kta + ktw) * w2[i]
                    else:  # in the band: smoothstep density and the ventilation factor
                        wet = u * u * (3.0 - 2.0 * u)
                        thrust = (kta + wet * ktw) * w2[i] * self._band_factor(wet, t, i)
                    fz -= thrust
                    tx -= y * thrust
                    ty += x * thrust
            else:
                fbx = fby = tzb = 0.0
                for i, ((x, y, z, band, band2, kta, ktw), (ax, ay, az), (cx, cy, cz)) in \
                        enumerate(zip(self._band_rows, self._axes, self._arms)):
                    u = (dl + l20 * x + l21 * y + l22 * z + band) / band2
                    if u <= 0.0:
                        thrust = kta * w2[i]
                    elif u >= 1.0:
                        thrust = (kta + ktw) * w2[i]
                    else:
                        wet = u * u * (3.0 - 2.0 * u)
                        thrust = (kta + wet * ktw) * w2[i] * self._band_factor(wet, t, i)
                    fbx += ax * thrust
                    fby += ay * thrust
                    fz += az * thrust
                    tx += cx * thrust
                    ty += cy * thrust
                    tzb += cz * thrust
            vsub = sx = sy = sz = 0.0
            for x, y, z, vol_e, half, half2 in self._elems:
                u = (dl + l20 * x + l21 * y + l22 * z + half) / half2
                if u <= 0.0:
                    continue
                v = vol_e if u >= 1.0 else vol_e * u * u * (3.0 - 2.0 * u)  # smoothstep
                vsub += v
                sx += v * x
                sy += v * y
                sz += v * z
            frac = vsub / vol
            buoy = rho_w_g * vsub
            if vsub > 0.0:
                cbx, cby, cbz = sx / vsub, sy / vsub, sz / vsub
            else:
                cbx = cby = cbz = 0.0
            mk = _medium_k(frac, self.m, added_on)
        self.immersion = frac
        (drag_k, c_lin, c_quad, max_, may, maz, mx, my, mz, ix, iy, iz, izy, ixz,
         iyx) = mk

        # forces in NED: gravity, thrust, buoyancy, drag (on the velocity through the medium)
        f_n = r02 * fz
        f_e = r12 * fz
        f_d = r22 * fz + mass_g - buoy
        if sea is not None:  # through the water: its velocity; its acceleration's pressure
            wn, we, wd = vn - frac * un, ve - frac * ue, vd - frac * ud
            rho_v = buoy / g
            f_n += rho_v * an_w
            f_e += rho_v * ae_w
            f_d += rho_v * ad_w
        else:
            wn, we, wd = vn, ve, vd
        if drag_on:
            k = drag_k * math.sqrt(wn * wn + we * we + wd * wd)
            f_n += k * wn
            f_e += k * we
            f_d += k * wd

        # torques in body FRD: rotors, motor reaction, gyroscopic, buoyancy, damping
        h = self._h
        t_x = tx - q * h
        t_y = ty + p * h
        t_z = self._tz
        if not upright:  # thrust off body z: its force and moment about z, the reaction and
            # gyroscopic torques of axes off body z
            f_n += r00 * fbx + r01 * fby
            f_e += r10 * fbx + r11 * fby
            f_d += r20 * fbx + r21 * fby
            lx, ly, hx, hy = self._lat
            t_x += lx + r * hy
            t_y += ly - r * hx
            t_z += tzb + q * hx - p * hy
        if buoy > 0.0 and buoy_torque_on:
            # buoyancy in body axes is -buoy * (r20, r21, r22); torque = r_cb x F
            bx, by, bz = -buoy * r20, -buoy * r21, -buoy * r22
            t_x += cby * bz - cbz * by
            t_y += cbz * bx - cbx * bz
            t_z += cbx * by - cby * bx
        if damping_on:
            t_x -= (c_lin + c_quad * abs(p)) * p
            t_y -= (c_lin + c_quad * abs(q)) * q
            t_z -= (c_lin + c_quad * abs(r)) * r

        if contact_on:
            near = self._near_d
            if near is None:
                near = self._floor.near_d_m(n, e, reach)
            if d > near or (pad_half > 0.0 and -reach < d < pad_deep and abs(n) < pad_wide
                            and abs(e) < pad_wide):
                cn, ce, cd, cx, cy, cz = contact_wrench(self.m, s, rot, self._floor)
                f_n += cn
                f_e += ce
                f_d += cd
                t_x += cx
                t_y += cy
                t_z += cz

        # translational acceleration; in water Kirchhoff's equations with added mass along the
        # body axes: d(M v_b)/dt + w x M v_b = F_b, and the Munk moment -v_b x M_A v_b, with v_b
        # the velocity relative to the water (in a flow the added mass also takes M_A a_water)
        if frac > 0.0 and added_on:
            f_bx = r00 * f_n + r10 * f_e + r20 * f_d
            f_by = r01 * f_n + r11 * f_e + r21 * f_d
            f_bz = r02 * f_n + r12 * f_e + r22 * f_d
            if sea is not None:
                rn, re, rd = vn - un, ve - ue, vd - ud
                f_bx += max_ * (r00 * an_w + r10 * ae_w + r20 * ad_w)
                f_by += may * (r01 * an_w + r11 * ae_w + r21 * ad_w)
                f_bz += maz * (r02 * an_w + r12 * ae_w + r22 * ad_w)
            else:
                rn, re, rd = vn, ve, vd
            ub = r00 * rn + r10 * re + r20 * rd
            vb = r01 * rn + r11 * re + r21 * rd
            wb = r02 * rn + r12 * re + r22 * rd
            px, py, pz = mx * ub, my * vb, mz * wb
            bx = (f_bx - (q * pz - r * py)) / mx + (q * wb - r * vb)
            by = (f_by - (r * px - p * pz)) / my + (r * ub - p * wb)
            bz = (f_bz - (p * py - q * px)) / mz + (p * vb - q * ub)
            a_n = r00 * bx + r01 * by + r02 * bz
            a_e = r10 * bx + r11 * by + r12 * bz
            a_d = r20 * bx + r21 * by + r22 * bz
            t_x -= vb * maz * wb - wb * may * vb
            t_y -= wb * max_ * ub - ub * maz * wb
            t_z -= ub * may * vb - vb * max_ * ub
        else:
            a_n, a_e, a_d = f_n / mass, f_e / mass, f_d / mass

        # Euler's equations (eq 7), with added inertia in water
        dp = (t_x - izy * q * r) / ix
        dq = (t_y - ixz * r * p) / iy
        dr = (t_z - iyx * p * q) / iz

        return [vn, ve, vd, a_n, a_e, a_d,
                -0.5 * (qx * p + qy * q + qz * r),
                0.5 * (qw * p + qy * r - qz * q),
                0.5 * (qw * q - qx * r + qz * p),
                0.5 * (qw * r + qx * q - qy * p),
                dp, dq, dr]
