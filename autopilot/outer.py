"""The outer loops of the tick: a mode's Nav to horizontal and vertical acceleration demands,
through the position and height controllers. Pure: time steps are arguments.

Horizontal: the pilot's tilt (no demand here), else a velocity while one is known, else a
position while one is valid, else level. Vertical: the pilot's collective (no demand here),
else a climb rate, else a height. A controller not flown is reset, so it does not wind up.
"""

from __future__ import annotations

from autopilot.control.horizontal import PositionController
from autopilot.control.vertical import HeightController
from autopilot.mixing.allocation import Saturation
from autopilot.modes.nav import Nav, VehicleState


def outer_loops(pos_ctl: PositionController, hgt_ctl: HeightController, dt: float, nav: Nav,
                st: VehicleState, vel_valid: bool, sat: Saturation,
                thrust_clipped: bool) -> tuple[float, float, float]:
    """(north, east, up) acceleration (m/s^2) over dt (s); vel_valid: the estimate's velocity
    is on GPS; sat: the last allocation's saturation, thrust_clipped: its thrust was below none
    (the integrators hold against them)."""
    a_n = a_e = 0.0
    if nav.tilt_rp_rad is None and (st.pos_valid or vel_valid) and nav.vel_ne_m_s is not None:
        a_n, a_e = pos_ctl.update_velocity(dt, nav.vel_ne_m_s, st.vel_ne_m_s,
                                           hold=sat.roll_pitch)
    elif nav.tilt_rp_rad is None and st.pos_valid and nav.pos_ne_m is not None:
        a_n, a_e = pos_ctl.update(dt, nav.pos_ne_m, st.pos_ne_m, st.vel_ne_m_s,
                                  hold=sat.roll_pitch, speed_max_m_s=nav.speed_max_m_s)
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
