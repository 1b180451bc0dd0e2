"""Penalty contact with the sea floor (sim.floor) and the launch-pad deck.

Each contact point (body FRD) that penetrates gets a spring-damper normal force (compression
only) along the surface's normal and regularised Coulomb friction in its plane: linear in slip
speed below contact_slip_m_s, mu N above. The deck is a slab from the surface down to
pad_thickness_m over the pad's square; a point inside it is pushed out through the nearer face.
"""

from __future__ import annotations

import math

from sim.floor import Floor
from sim.model import Model


def contact_wrench(m: Model, s: list[float], rot: tuple[float, ...], floor: Floor | None = None
                   ) -> tuple[float, float, float, float, float, float]:
    """Contact of the feet, rotor hubs and column ends with the floor and the deck.

    s is the rigid-body state (sim.dynamics layout), rot its rotation matrix (hauv.frames);
    floor: the sea floor (None: flat at the model's floor_depth_m).
    Returns (force N, E, D in N; torque about the CG in body FRD, N m).
    """
    n, e, d, vn, ve, vd, _, _, _, _, p, q, r = s
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    k, c, mu, slip = (m.contact_stiffness_n_m, m.contact_damping_n_s_m,
                      m.contact_friction, m.contact_slip_m_s)
    flat = floor is None or floor.is_flat
    depth = m.floor_depth_m if floor is None else floor.depth_ref_m
    half, thick = m.pad_half_m, m.pad_thickness_m
    fn = fe = fd = tx = ty = tz = 0.0
    floor_near = d > depth - m.reach_m if flat else True
    for x, y, z in m.contact_pts_frd_m:
        pd = d + r20 * x + r21 * y + r22 * z
        if pd <= 0.0:  # above the surface: nothing to touch
            continue
        pn = pe = None
        un = ue = 0.0
        ud = 1.0  # the unit normal into the surface touched (NED): the flat floor's
        if flat:
            pen = pd - depth if floor_near else -1.0
        else:
            pn = n + r00 * x + r01 * y + r02 * z
            pe = e + r10 * x + r11 * y + r12 * z
            pen, un, ue, ud = floor.penetration(pn, pe, pd)  # type: ignore[union-attr]
        if pen <= 0.0:
            if half <= 0.0 or pd >= thick:
                continue
            if pn is None:
                pn = n + r00 * x + r01 * y + r02 * z
                pe = e + r10 * x + r11 * y + r12 * z
            if abs(pn) > half or abs(pe) > half:  # type: ignore[arg-type]
                continue
            un = ue = 0.0
            up = pd < thick - pd
            pen, ud = (pd, 1.0) if up else (thick - pd, -1.0)
        # contact point velocity: v + R (w x r); its normal and tangential parts
        ox, oy, oz = q * z - r * y, r * x - p * z, p * y - q * x
        vpn = vn + r00 * ox + r01 * oy + r02 * oz
        vpe = ve + r10 * ox + r11 * oy + r12 * oz
        vpd = vd + r20 * ox + r21 * oy + r22 * oz
        vnorm = vpn * un + vpe * ue + vpd * ud
        normal = k * pen + c * vnorm
        if normal <= 0.0:
            continue
        tn, te, td = vpn - vnorm * un, vpe - vnorm * ue, vpd - vnorm * ud
        vt = math.sqrt(tn * tn + te * te + td * td)
        ft = -mu * normal / (vt if vt > slip else slip)
        gn, ge, gd = ft * tn - normal * un, ft * te - normal * ue, ft * td - normal * ud
        # force into body axes, torque r x F
        bx = r00 * gn + r10 * ge + r20 * gd
        by = r01 * gn + r11 * ge + r21 * gd
        bz = r02 * gn + r12 * ge + r22 * gd
        fn += gn
        fe += ge
        fd += gd
        tx += y * bz - z * by
        ty += z * bx - x * bz
        tz += x * by - y * bx
    return fn, fe, fd, tx, ty, tz
