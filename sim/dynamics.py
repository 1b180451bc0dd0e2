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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hauv.frames import quat_from_euler, rotation
from sim.contact import Floor, contact_wrench
from sim.model import Model, smoothstep
from sim.sea import Patch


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


def band_signal(t: float, phase: float, hz: float) -> float:
    """Deterministic unsteady signal in [-1, 1] for the surface band (two incommensurate tones)."""
    w = 2.0 * math.pi * hz * t
    return 0.6 * math.sin(w + phase) + 0.4 * math.sin(2.37 * w + 1.7 * phase)


class RigidBody:
    """The vehicle's rigid-body state and its RK4 integration (see module docstring)."""

    def __init__(self, model: Model, effects: Effects, band_phases: list[float],
                 state: list[float]) -> None:
        self.m, self.floor = model, Floor.flat(model.floor_depth_m)  # the sim's own: sim.floor
        self.fx = effects
        self.phases = band_phases
        self.state = list(state)
        self.rx = [r.pos_frd_m[0] for r in model.rotors]
        self.ry = [r.pos_frd_m[1] for r in model.rotors]
        self.rz = [r.pos_frd_m[2] for r in model.rotors]
        self.spin = [r.spin_z for r in model.rotors]
        self._rotor_xyz = [r.pos_frd_m for r in model.rotors]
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
        self._kq = model.rotor_k_q_m5
        self._bands = model.rotor_band_m
        # in the surface band: hub, band half-width and width, K_T rho_air, K_T (rho_w - rho_a)
        self._band_rows = tuple((x, y, z, b, 2.0 * b, k * rho_a, k * (rho_w - rho_a))
                                for (x, y, z), b, k in zip(self._rotor_xyz, self._bands, kts,
                                                           strict=True))
        # a thrust axis off body up: each rotor's axis and r x a
        self._axes = model.rotor_axis_frd
        self._arms = tuple((y * az - z * ay, z * ax - x * az, x * ay - y * ax)
                           for (x, y, z), (ax, ay, az) in zip(self._rotor_xyz, self._axes,
                                                              strict=True))
        self._air_lat = self._water_lat = (0.0, 0.0, 0.0)  # force x, y and thrust moment z
        self._lat = (0.0, 0.0, 0.0, 0.0)  # reaction torque x, y; rotor momentum x, y
        # the free-flight derivative: along body z alone, or with thrust off it
        self._free = self._deriv_air if model.upright else self._deriv_air_tilted
        self._elems = list(zip(model.elem_x_m, model.elem_y_m, model.elem_z_m, model.elem_vol_m3,
                               model.elem_half_m, strict=True))
        self._w2 = [0.0] * len(model.rotors)
        self._dry = [0.0] * len(model.rotors)  # shared, never mutated
        self._ones = [1.0] * len(model.rotors)
        self._load_air = [k * model.rho_air_kg_m3 for k in self._kq]
        self._load_water = [k * model.rho_water_kg_m3 for k in self._kq]
        self._air = (0.0, 0.0, 0.0)
        self._water = (0.0, 0.0, 0.0)
        self._tz = 0.0
        self._h = 0.0
        self.immersion = 0.0  # immersed hull volume fraction at the last derivative evaluation
        self._patch: Patch | None = None  # the sea near the vehicle (None: the calm pool)
        self._sea: tuple[float, ...] | None = None  # the patch as plain coefficients
        self.crest_m = 0.0  # the highest crest the sea can raise (m): widens the air fast path
        # constants of the free-flight derivative
        self._inv_mass = 1.0 / model.mass_kg
        self._g = model.g_m_s2
        self._drag_air = -0.5 * model.rho_air_kg_m3 * model.cd_area_m2 if effects.drag else 0.0
        self._damp_air = model.ang_damp_air_nms if effects.angular_damping else 0.0
        self._inertia = (model.ixx_kg_m2, model.iyy_kg_m2, model.izz_kg_m2)

    @property
    def patch(self) -> Patch | None:
        """The sea near the vehicle (sim.sea; None: the calm pool), set by the simulator."""
        return self._patch

    @patch.setter
    def patch(self, pt: Patch | None) -> None:
        self._patch = pt
        self._sea = None if pt is None else pt.plane()  # the hot path reads floats

    # --- per-rotor medium -----------------------------------------------------------------
    def local_frame(self, s: list[float], rot: tuple[float, ...], t: float
                    ) -> tuple[float, float, float, float]:
        """(depth of the CG under the local surface, and the body-axis gradient of a body
        point's depth under it): a point at body FRD (x, y, z) is under it by d + c20 x + c21 y
        + c22 z. In the calm pool: (d, r20, r21, r22)."""
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
        sea = self._sea
        if sea is None:
            return s[2], r20, r21, r22
        a0, gn, ge, et = sea[:4]
        return (s[2] + a0 + gn * s[0] + ge * s[1] + et * t, r20 + gn * r00 + ge * r10,
                r21 + gn * r01 + ge * r11, r22 + gn * r02 + ge * r12)

    def rotor_depths_m(self, s: list[float] | None = None, t: float | None = None
                       ) -> list[float]:
        """Each rotor hub's depth below the local surface (m; negative above), from the full
        pose, at time t (s; None: the patch's time)."""
        s = s or self.state
        pt = self.patch
        tt = t if t is not None else (pt.t0_s if pt is not None else 0.0)
        d, c20, c21, c22 = self.local_frame(s, rotation(*s[6:10]), tt)
        return [d + c20 * x + c21 * y + c22 * z for x, y, z in zip(self.rx, self.ry, self.rz,
                                                                   strict=True)]

    def rotor_media(self, t: float, s: list[float] | None = None
                    ) -> tuple[list[float], list[float]]:
        """(wet fraction 0..1, thrust/torque factor) per rotor at time t (s)."""
        medium = self._clear_of_surface(s or self.state, t)
        if medium < 0:
            return self._dry, self._ones
        if medium > 0:
            return self._ones, self._ones
        wet, factor = [], []
        for i, (depth, band) in enumerate(zip(self.rotor_depths_m(s, t), self._bands,
                                              strict=True)):
            w = smoothstep((depth + band) / (2.0 * band))
            wet.append(w)
            factor.append(self._band_factor(w, t, i))
        return wet, factor

    def rotor_loads(self, t: float) -> tuple[list[float], list[float]]:
        """(wet fraction, load coefficient k in Q = k omega^2 (N m s^2)) per rotor at time t."""
        m = self.m
        medium = self._clear_of_surface(self.state, t)
        if medium < 0:
            return self._dry, self._load_air
        if medium > 0:
            return self._ones, self._load_water
        wet, factor = self.rotor_media(t)
        rho_a, drho = m.rho_air_kg_m3, m.rho_water_kg_m3 - m.rho_air_kg_m3
        return wet, [kq * (rho_a + w * drho) * f for kq, w, f in zip(self._kq, wet, factor)]

    def _clear_of_surface(self, s: list[float], t: float) -> int:
        """-1 if every rotor and hull element is above the surface band, 1 if all are below it,
        0 if any may be in it (a cheap bound from the attitude)."""
        return self._medium_bound(*self.local_frame(s, rotation(*s[6:10]), t))

    def _medium_bound(self, d: float, r20: float, r21: float, r22: float) -> int:
        m = self.m
        side = math.sqrt(r20 * r20 + r21 * r21) * m.wet_r_m + m.wet_margin_m
        lo, hi = (r22 * m.wet_zmin_m, r22 * m.wet_zmax_m) if r22 >= 0.0 else (
            r22 * m.wet_zmax_m, r22 * m.wet_zmin_m)
        if d + hi + side < 0.0:
            return -1
        return 1 if d + lo - side > 0.0 else 0

    def _band_factor(self, wet: float, t: float, i: int) -> float:
        if not self.fx.ventilation or wet <= 0.0 or wet >= 1.0:
            return 1.0
        m = self.m
        bump = 4.0 * wet * (1.0 - wet)
        unsteady = m.ventilation_unsteady * band_signal(t, self.phases[i], m.ventilation_hz)
        f = 1.0 - bump * (m.ventilation_loss + unsteady * (1.0 - m.ventilation_loss))
        return f if f > 0.0 else 0.0

    # --- integration ----------------------------------------------------------------------
    def set_rotors(self, omega_rad_s: list[float], motor_torque_nm: list[float]) -> None:
        """Hold rotor speeds and motor torques for the next step; precompute the fast sums."""
        w2 = [w * w for w in omega_rad_s]
        self._w2 = w2
        ka, kw = self._ka, self._kw
        if self._uniform:
            s0 = sx = sy = tz = h = 0.0
            for x, y, sp, v, w, tq in zip(self.rx, self.ry, self.spin, w2, omega_rad_s,
                                          motor_torque_nm):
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
        for (ax, ay, az), (cx, cy, cz), sp, kr, g, v, w, tq in zip(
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
        f = (self._free if s[2] < -self.m.reach_m - self.crest_m - speed * dt
             else self.deriv)
        k1 = f(s, t)
        k2 = f([a + h2 * b for a, b in zip(s, k1)], t + h2)
        k3 = f([a + h2 * b for a, b in zip(s, k2)], t + h2)
        k4 = f([a + dt * b for a, b in zip(s, k3)], t + dt)
        h6 = dt / 6.0
        s = [a + h6 * (b + 2.0 * (c + d) + e)
             for a, b, c, d, e in zip(s, k1, k2, k3, k4)]
        qn = 1.0 / math.sqrt(s[6] * s[6] + s[7] * s[7] + s[8] * s[8] + s[9] * s[9])
        s[6] *= qn
        s[7] *= qn
        s[8] *= qn
        s[9] *= qn
        self.state = s

    def _deriv_air(self, s: list[float], t: float) -> list[float]:
        """deriv() where nothing touches water, deck or floor: the same physics, fewer branches
        (every thrust axis body up)."""
        n, e, d, vn, ve, vd, qw, qx, qy, qz, p, q, r = s
        _, _, r02, _, _, r12, _, _, r22 = rotation(qw, qx, qy, qz)
        fz, tx, ty = self._air
        inv_m = self._inv_mass
        k = self._drag_air * math.sqrt(vn * vn + ve * ve + vd * vd)
        h = self._h
        c = self._damp_air
        ix, iy, iz = self._inertia
        self.immersion = 0.0
        return [vn, ve, vd,
                (r02 * fz + k * vn) * inv_m,
                (r12 * fz + k * ve) * inv_m,
                (r22 * fz + k * vd) * inv_m + self._g,
                -0.5 * (qx * p + qy * q + qz * r),
                0.5 * (qw * p + qy * r - qz * q),
                0.5 * (qw * q - qx * r + qz * p),
                0.5 * (qw * r + qx * q - qy * p),
                (tx - q * h - c * p - (iz - iy) * q * r) / ix,
                (ty + p * h - c * q - (ix - iz) * r * p) / iy,
                (self._tz - c * r - (iy - ix) * p * q) / iz]

    def _deriv_air_tilted(self, s: list[float], t: float) -> list[float]:
        """_deriv_air with thrust off body z: its lateral force and moment about z, and the
        reaction and gyroscopic torques of axes off body z."""
        n, e, d, vn, ve, vd, qw, qx, qy, qz, p, q, r = s
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(qw, qx, qy, qz)
        fz, tx, ty = self._air
        fbx, fby, tzb = self._air_lat
        lx, ly, hx, hy = self._lat
        inv_m = self._inv_mass
        k = self._drag_air * math.sqrt(vn * vn + ve * ve + vd * vd)
        h = self._h
        c = self._damp_air
        ix, iy, iz = self._inertia
        self.immersion = 0.0
        tx += lx + r * hy
        ty += ly - r * hx
        tz = self._tz + tzb + q * hx - p * hy
        return [vn, ve, vd,
                (r00 * fbx + r01 * fby + r02 * fz + k * vn) * inv_m,
                (r10 * fbx + r11 * fby + r12 * fz + k * ve) * inv_m,
                (r20 * fbx + r21 * fby + r22 * fz + k * vd) * inv_m + self._g,
                -0.5 * (qx * p + qy * q + qz * r),
                0.5 * (qw * p + qy * r - qz * q),
                0.5 * (qw * q - qx * r + qz * p),
                0.5 * (qw * r + qx * q - qy * p),
                (tx - q * h - c * p - (iz - iy) * q * r) / ix,
                (ty + p * h - c * q - (ix - iz) * r * p) / iy,
                (tz - c * r - (iy - ix) * p * q) / iz]

    def deriv(self, s: list[float], t: float) -> list[float]:
        """Time derivative of the state (see module docstring for the layout)."""
        m = self.m
        fx = self.fx
        n, e, d, vn, ve, vd, qw, qx, qy, qz, p, q, r = s
        rot = rotation(qw, qx, qy, qz)
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
        g = m.g_m_s2
        rho_a, rho_w = m.rho_air_kg_m3, m.rho_water_kg_m3
        reach = m.reach_m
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
        tx = ty = 0.0
        upright = self._upright
        medium = self._medium_bound(dl, l20, l21, l22)
        if medium < 0:
            fz, tx, ty = self._air
            if not upright:
                fbx, fby, tzb = self._air_lat
            frac = 0.0
            buoy = 0.0
            cbx = cby = cbz = 0.0
        elif medium > 0:
            fz, tx, ty = self._water
            if not upright:
                fbx, fby, tzb = self._water_lat
            frac = 1.0
            buoy = rho_w * g * m.displaced_volume_m3
            cbx, cby, cbz = m.cb_frd_m
        else:
            fz = 0.0
            w2 = self._w2
            if upright:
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
            for x, y, z, vol, half in self._elems:
                u = (dl + l20 * x + l21 * y + l22 * z + half) / (2.0 * half)
                if u <= 0.0:
                    continue
                v = vol if u >= 1.0 else vol * u * u * (3.0 - 2.0 * u)  # smoothstep
                vsub += v
                sx += v * x
                sy += v * y
                sz += v * z
            frac = vsub / m.displaced_volume_m3
            buoy = rho_w * g * vsub
            if vsub > 0.0:
                cbx, cby, cbz = sx / vsub, sy / vsub, sz / vsub
            else:
                cbx = cby = cbz = 0.0
        self.immersion = frac

        # forces in NED: gravity, thrust, buoyancy, drag (on the velocity through the medium)
        f_n = r02 * fz
        f_e = r12 * fz
        f_d = r22 * fz + m.mass_kg * g - buoy
        if sea is not None:  # through the water: its velocity; its acceleration's pressure
            wn, we, wd = vn - frac * un, ve - frac * ue, vd - frac * ud
            rho_v = buoy / g
            f_n += rho_v * an_w
            f_e += rho_v * ae_w
            f_d += rho_v * ad_w
        else:
            wn, we, wd = vn, ve, vd
        if fx.drag:
            rho = rho_a + frac * (rho_w - rho_a)
            k = -0.5 * rho * m.cd_area_m2 * math.sqrt(wn * wn + we * we + wd * wd)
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
        if buoy > 0.0 and fx.buoyancy_torque:
            # buoyancy in body axes is -buoy * (r20, r21, r22); torque = r_cb x F
            bx, by, bz = -buoy * r20, -buoy * r21, -buoy * r22
            t_x += cby * bz - cbz * by
            t_y += cbz * bx - cbx * bz
            t_z += cbx * by - cby * bx
        if fx.angular_damping:
            c_lin = m.ang_damp_air_nms + frac * m.ang_damp_water_nms
            c_quad = frac * rho_w * m.ang_drag_water_m5
            t_x -= (c_lin + c_quad * abs(p)) * p
            t_y -= (c_lin + c_quad * abs(q)) * q
            t_z -= (c_lin + c_quad * abs(r)) * r

        if fx.contact and (d > self.floor.near_d_m(n, e, reach) or (
                m.pad_half_m > 0.0 and -reach < d < m.pad_thickness_m + reach
                and abs(n) < m.pad_half_m + reach and abs(e) < m.pad_half_m + reach)):
            cn, ce, cd, cx, cy, cz = contact_wrench(m, s, rot, self.floor)
            f_n += cn
            f_e += ce
            f_d += cd
            t_x += cx
            t_y += cy
            t_z += cz

        # translational acceleration; in water Kirchhoff's equations with added mass along the
        # body axes: d(M v_b)/dt + w x M v_b = F_b, and the Munk moment -v_b x M_A v_b, with v_b
        # the velocity relative to the water (in a flow the added mass also takes M_A a_water)
        mass = m.mass_kg
        if frac > 0.0 and fx.added_mass:
            ma = m.added_mass_kg
            max_, may, maz = frac * ma[0], frac * ma[1], frac * ma[2]
            mx, my, mz = mass + max_, mass + may, mass + maz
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
        scale = 1.0 + frac * m.added_inertia if fx.added_mass else 1.0
        ix, iy, iz = m.ixx_kg_m2 * scale, m.iyy_kg_m2 * scale, m.izz_kg_m2 * scale
        dp = (t_x - (iz - iy) * q * r) / ix
        dq = (t_y - (ix - iz) * r * p) / iy
        dr = (t_z - (iy - ix) * p * q) / iz

        return [vn, ve, vd, a_n, a_e, a_d,
                -0.5 * (qx * p + qy * q + qz * r),
                0.5 * (qw * p + qy * r - qz * q),
                0.5 * (qw * q - qx * r + qz * p),
                0.5 * (qw * r + qx * q - qy * p),
                dp, dq, dr]
