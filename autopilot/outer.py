"""The outer loops of the tick: a mode's Nav to horizontal and vertical acceleration demands,
through the position and height controllers. Pure: time steps are arguments.

Horizontal: the pilot's tilt (no demand here), else a velocity while one is known, else a
position while one is valid, else level. Vertical: the pilot's collective (no demand here),
else a climb rate, else a height. A controller not flown is reset, so it does not wind up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from autopilot.control.horizontal import PositionController
from autopilot.control.vertical import HeightController
from autopilot.mixing.allocation import Saturation
from autopilot.modes.nav import Nav, VehicleState


def net_weight_n(v: Mapping[str, Any], immersed: float) -> float:
    """Weight less buoyancy (N) at the hull column's immersion (0 in air, 1 under water):
    the thrust that holds the height."""
    g = v["g_air_m_s2"]
    return v["mass_kg"] * (g - immersed * (g - v["g_water_m_s2"]))


def horizontal_authority(v: Mapping[str, Any], immersed: float) -> tuple[float, float, float]:
    """What a tilt buys horizontally at the hull's immersion (0 in air, 1 under water):
    (g_h m/s^2, tilt_max rad, m_h kg). The thrust that holds the height is weight less
    buoyancy, so tilted by t it pushes sideways (weight less buoyancy) tan t, on the mass
    with its added mass m_h: g_h tan t m/s^2. In air g_h is g; under water (Table I's
    g_water) about a fiftieth of it, which is why the tilt limit is a water one there
    (TILT_MAX_DEG_W)."""
    m, g, g_w = v["mass_kg"], v["g_air_m_s2"], v["g_water_m_s2"]
    weight = net_weight_n(v, immersed)
    m_h = m + immersed * v["added_mass_x"] * m * (1.0 - g_w / g)
    tilt = v["TILT_MAX_DEG"] + immersed * (v["TILT_MAX_DEG_W"] - v["TILT_MAX_DEG"])
    return max(weight / m_h, 0.01 * g), math.radians(tilt), m_h


def thrust_direction(a_n: float, a_e: float, a_up: float, g_h: float, m_ratio: float,
                     immersed: float) -> tuple[float, float, float]:
    """The direction (NED, per unit of the mass with its added mass) the thrust points for
    the acceleration demand (m/s^2: north, east, up); g_h and m_ratio (mass over the mass with
    added mass) from horizontal_authority. In the air: a minus gravity. In the water the depth
    comes first: the thrust that holds it is small (weight less buoyancy), so a sink demand
    leaves next to nothing to tilt, and tilting for the position would then take thrust (the
    rotors push only, against the righting moment) and lift the vehicle off its depth. The
    horizontal demand is scaled by the share of the hover's thrust the height asks for, on the
    hover's: no bang-bang between level and the tilt limit as that thrust passes zero."""
    up = g_h + m_ratio * a_up
    if immersed <= 0.0:
        return a_n, a_e, -up
    share = min(1.0, max(0.0, up / g_h))
    return a_n * share, a_e * share, -g_h


def slew_tilt(prev: tuple[float, float], want: tuple[float, float], rate_rad_s: float,
              dt: float) -> tuple[float, float]:
    """A tilt, as its tangent north and east (horizontal demand over g_h), moved from prev
    towards want by at most rate_rad_s dt: it turns at about rate_rad_s at most. Under water a
    fast turn lifts the vehicle (the rotors push only, against the righting moment), so the
    position loop's tilt turns as the horizontal mode's does (CRUISE_ROT_DEG_S). Slewed as a
    tilt, not as an acceleration: the air's demands mean small tilts in the water. Level (no
    horizontal demand: a crossing, a breach) is taken at once: the righting moment turns the
    vehicle that way, and a breach must not begin tilted."""
    if want[0] == 0.0 and want[1] == 0.0:
        return want
    dn, de = want[0] - prev[0], want[1] - prev[1]
    step = rate_rad_s * dt
    d = math.hypot(dn, de)
    if d <= step:
        return want
    k = step / d
    return prev[0] + k * dn, prev[1] + k * de


def outer_loops(pos_ctl: PositionController, hgt_ctl: HeightController, dt: float, nav: Nav,
                st: VehicleState, vel_valid: bool, sat: Saturation,
                thrust_clipped: bool, acc_max_m_s2: float | None = None
                ) -> tuple[float, float, float]:
    """(north, east, up) acceleration (m/s^2) over dt (s); vel_valid: the estimate's velocity
    is on GPS; sat: the last allocation's saturation, thrust_clipped: its thrust was below none
    (the integrators hold against them); acc_max_m_s2: the horizontal acceleration the tilt
    limit allows here (None: the gains' own, air's), or the Nav's if that is less."""
    if nav.acc_max_m_s2 is not None:
        acc_max_m_s2 = nav.acc_max_m_s2 if acc_max_m_s2 is None \
            else min(acc_max_m_s2, nav.acc_max_m_s2)
    a_n = a_e = 0.0
    if nav.tilt_rp_rad is None and (st.pos_valid or vel_valid) and nav.vel_ne_m_s is not None:
        a_n, a_e = pos_ctl.update_velocity(dt, nav.vel_ne_m_s, st.vel_ne_m_s,
                                           hold=sat.roll_pitch, acc_max_m_s2=acc_max_m_s2)
    elif nav.tilt_rp_rad is None and st.pos_valid and nav.pos_ne_m is not None:
        a_n, a_e = pos_ctl.update(dt, nav.pos_ne_m, st.pos_ne_m, st.vel_ne_m_s,
                                  hold=sat.roll_pitch, speed_max_m_s=nav.speed_max_m_s,
                                  acc_max_m_s2=acc_max_m_s2)
    else:
        pos_ctl.reset()

    hold_up, hold_down = sat.thrust_upper, sat.thrust_lower or thrust_clipped
    a_up = 0.0
    if nav.climb_m_s is not None:
        a_up = hgt_ctl.update_climb(dt, nav.climb_m_s, st.climb_m_s, hold_up, hold_down)
    elif nav.height_m is not None and nav.thrust_frac is None:
        a_up = hgt_ctl.update(dt, nav.height_m, st.height_m, st.climb_m_s, hold_up=hold_up,
                              hold_down=hold_down, sink_max_m_s=nav.sink_max_m_s)
    else:
        hgt_ctl.reset()
    return a_n, a_e, a_up
