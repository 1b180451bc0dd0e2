"""Where each rotor and the hull are against the (local) surface, and what each rotor turns in.

A body point at FRD (x, y, z) is under the local surface by d + c20 x + c21 y + c22 z (the
local frame: the CG's depth under it and the body-axis gradient; in the calm pool the third row
of R). Each rotor's wet fraction is a smoothstep across its surface band, its thrust and torque
factor the ventilation loss in the band (unsteady, a deterministic signal per rotor). Far from
the surface every rotor is dry or wet: a cheap bound from the attitude says so first.
RigidBody (sim.dynamics) is one of these; the rotation of the state is kept while the state's
quaternion is the same four float objects (the sensors and the next frame read it again).
"""

from __future__ import annotations

import math

from hauv.frames import rotation
from sim.model import Model, smoothstep
from sim.sea import Patch


def band_signal(t: float, phase: float, hz: float) -> float:
    """Deterministic unsteady signal in [-1, 1] for the surface band (two incommensurate tones)."""
    w = 2.0 * math.pi * hz * t
    return 0.6 * math.sin(w + phase) + 0.4 * math.sin(2.37 * w + 1.7 * phase)


class RotorMedia:
    """Each rotor's depth, wet fraction and load against the surface (module docstring)."""

    m: Model
    state: list[float]
    phases: list[float]

    def _init_media(self, model: Model, ventilation: bool) -> None:
        n = len(model.rotors)
        self.rx = [r.pos_frd_m[0] for r in model.rotors]
        self.ry = [r.pos_frd_m[1] for r in model.rotors]
        self.rz = [r.pos_frd_m[2] for r in model.rotors]
        self._rotor_xyz = [r.pos_frd_m for r in model.rotors]
        self._kq = model.rotor_k_q_m5
        self._bands = model.rotor_band_m
        self._ventilation = ventilation
        self._dry = [0.0] * n  # shared, never mutated
        self._ones = [1.0] * n
        self._load_air = [k * model.rho_air_kg_m3 for k in self._kq]
        self._load_water = [k * model.rho_water_kg_m3 for k in self._kq]
        self._patch: Patch | None = None  # the sea near the vehicle (None: the calm pool)
        self._sea: tuple[float, ...] | None = None  # the patch as plain coefficients
        # the bound's constants: wet_r_m, wet_margin_m, wet_zmin_m, wet_zmax_m
        self._wet_box = (model.wet_r_m, model.wet_margin_m, model.wet_zmin_m, model.wet_zmax_m)
        self._rot_key: tuple = (None, None, None, None, None)
        # ventilation: the unsteady part's amplitude, the loss, 1 - the loss, the frequency
        self._vent_k = (model.ventilation_unsteady, model.ventilation_loss,
                        1.0 - model.ventilation_loss, model.ventilation_hz)

    @property
    def patch(self) -> Patch | None:
        """The sea near the vehicle (sim.sea; None: the calm pool), set by the simulator."""
        return self._patch

    @patch.setter
    def patch(self, pt: Patch | None) -> None:
        self._patch = pt
        self._sea = None if pt is None else pt.plane()  # the hot path reads floats

    def rotation_of(self, s: list[float]) -> tuple[float, ...]:
        """hauv.frames.rotation of the state's quaternion, kept while it is the same floats."""
        qw, qx, qy, qz = s[6], s[7], s[8], s[9]
        k = self._rot_key
        if qw is k[0] and qx is k[1] and qy is k[2] and qz is k[3]:
            return k[4]
        rot = rotation(qw, qx, qy, qz)
        self._rot_key = (qw, qx, qy, qz, rot)
        return rot

    def local_frame(self, s: list[float], rot: tuple[float, ...], t: float
                    ) -> tuple[float, float, float, float]:
        """(depth of the CG under the local surface, and the body-axis gradient of a body
        point's depth under it): a point at body FRD (x, y, z) is under it by d + c20 x + c21 y
        + c22 z. In the calm pool: (d, r20, r21, r22)."""
        sea = self._sea
        if sea is None:
            return s[2], rot[6], rot[7], rot[8]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
        a0, gn, ge, et = sea[:4]
        return (s[2] + a0 + gn * s[0] + ge * s[1] + et * t, r20 + gn * r00 + ge * r10,
                r21 + gn * r01 + ge * r11, r22 + gn * r02 + ge * r12)

    def rotor_depths_m(self, s: list[float] | None = None, t: float | None = None
                       ) -> list[float]:
        """Each rotor hub's depth below the local surface (m; negative above), from the full
        pose, at time t (s; None: the patch's time)."""
        s = s or self.state
        pt = self._patch
        tt = t if t is not None else (pt.t0_s if pt is not None else 0.0)
        d, c20, c21, c22 = self.local_frame(s, self.rotation_of(s), tt)
        return [d + c20 * x + c21 * y + c22 * z for x, y, z in self._rotor_xyz]

    def rotor_media(self, t: float, s: list[float] | None = None
                    ) -> tuple[list[float], list[float]]:
        """(wet fraction 0..1, thrust/torque factor) per rotor at time t (s)."""
        s = s or self.state
        medium = self._clear_of_surface(s, t)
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
        medium = self._clear_of_surface(self.state, t)
        if medium < 0:
            return self._dry, self._load_air
        if medium > 0:
            return self._ones, self._load_water
        m = self.m
        wet, factor = self.rotor_media(t)
        rho_a, drho = m.rho_air_kg_m3, m.rho_water_kg_m3 - m.rho_air_kg_m3
        return wet, [kq * (rho_a + w * drho) * f for kq, w, f in zip(self._kq, wet, factor)]

    def _clear_of_surface(self, s: list[float], t: float) -> int:
        """-1 if every rotor and hull element is above the surface band, 1 if all are below it,
        0 if any may be in it (a cheap bound from the attitude)."""
        rot = self.rotation_of(s)
        if self._sea is None:  # local_frame and _medium_bound, written out
            d, r20, r21, r22 = s[2], rot[6], rot[7], rot[8]
        else:
            d, r20, r21, r22 = self.local_frame(s, rot, t)
        wet_r, margin, zmin, zmax = self._wet_box
        side = math.sqrt(r20 * r20 + r21 * r21) * wet_r + margin
        lo, hi = (r22 * zmin, r22 * zmax) if r22 >= 0.0 else (r22 * zmax, r22 * zmin)
        if d + hi + side < 0.0:
            return -1
        return 1 if d + lo - side > 0.0 else 0

    def _band_factor(self, wet: float, t: float, i: int) -> float:
        if not self._ventilation or wet <= 0.0 or wet >= 1.0:
            return 1.0
        vu, loss, keep, hz = self._vent_k
        bump = 4.0 * wet * (1.0 - wet)
        unsteady = vu * band_signal(t, self.phases[i], hz)
        f = 1.0 - bump * (loss + unsteady * keep)
        return f if f > 0.0 else 0.0
