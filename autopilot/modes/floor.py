"""Floor keeping: how deep a mode may send the vehicle while its DVL says how far the floor
is (ArduSub keeps its depth target above the bottom a rangefinder or a bottom contact shows).

The range (VehicleState.floor_m: the DVL's height over the floor, vertical, fresh or None) is
carried to the vehicle's lowest point: the DVL sits dvl_z_m below the CG, the feet
leg_foot_z_m below it at leg_foot_radius_m from its axis, tilted by the pitch. That point
keeps FLOOR_CLEAR_M over the floor under the DVL: the CG is not sent below the height that
leaves it so (a depth target is raised to it, a sink demand stopped there), and a descent is
slowed so that FLOOR_DECEL_M_S2 stops it there. The position loop meanwhile tilts no further
than FLOOR_TILT_DEG, so that the DVL keeps the floor in view. Without a range, out of the
water, or with FLOOR_CLEAR_M 0, nothing is limited. In water too shallow for the clearance
the limit is SURFACE_DEPTH_M: floor keeping does not take the vehicle out of the water. Pure.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from autopilot.modes.nav import Nav, VehicleState

AT_LIMIT_M = 0.1  # a sink demand cut this near the limit is stopped by it (not just slowed)


@dataclass(frozen=True, slots=True)
class FloorParams:
    """FLOOR_* of params/autopilot.yaml and the vehicle's DVL mount and feet (m, body FRD)."""

    clear_m: float = 0.0  # 0: no floor keeping
    decel_m_s2: float = 0.3
    dvl_z_m: float = 0.13
    foot_z_m: float = 0.23
    foot_r_m: float = 0.2
    hgt_kp: float = 2.0  # the depth loop's gain (HGT_KP_W): a climb demand back above it
    climb_max_m_s: float = 1.5
    surface_depth_m: float = 0.3  # SURFACE_DEPTH_M: the limit never rises above this depth
    tilt_max_rad: float = math.radians(20.0)  # FLOOR_TILT_DEG

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> FloorParams:
        return cls(v["FLOOR_CLEAR_M"], v["FLOOR_DECEL_M_S2"], v["dvl_z_m"], v["leg_foot_z_m"],
                   v["leg_foot_radius_m"], v["HGT_KP_W"], v["CLIMB_MAX_M_S"],
                   v["SURFACE_DEPTH_M"], math.radians(v["FLOOR_TILT_DEG"]))


@dataclass(frozen=True, slots=True)
class Limit:
    """The floor's limit this tick: the lowest height (m above the surface) the CG may be sent
    to, the floor's depth under the DVL (m) and the lowest point's clearance over it (m)."""

    height_m: float
    floor_depth_m: float
    clearance_m: float


def limit_of(st: VehicleState, p: FloorParams) -> Limit | None:
    """This tick's limit, None without a fresh range, out of the water or with clear_m 0."""
    rng = st.floor_m
    if rng is None or p.clear_m <= 0.0 or not st.in_water:
        return None
    c, s = math.cos(st.pitch_rad), abs(math.sin(st.pitch_rad))
    dvl_below_m = p.dvl_z_m * c
    clearance = rng + dvl_below_m - (p.foot_z_m * c + p.foot_r_m * s)
    height = min(st.height_m - (clearance - p.clear_m), -p.surface_depth_m)
    return Limit(height, -st.height_m + dvl_below_m + rng, clearance)


def limited_height_m(height_m: float, lim: Limit | None) -> float:
    """A height target (m above the surface) raised to the limit, if there is one."""
    return height_m if lim is None or height_m >= lim.height_m else lim.height_m


def keep_lock(nav: Nav, lim: Limit | None, p: FloorParams, g_h_m_s2: float) -> Nav:
    """nav with the position loop's tilt at most p.tilt_max_rad while there is a limit (a
    fresh range): tilted further, the DVL looking down the body loses the floor. g_h_m_s2:
    what a tilt's tangent buys horizontally under water (autopilot.outer.horizontal_authority).
    """
    if lim is None:
        return nav
    acc = g_h_m_s2 * math.tan(p.tilt_max_rad)
    if nav.acc_max_m_s2 is not None and nav.acc_max_m_s2 <= acc:
        return nav
    return replace(nav, acc_max_m_s2=acc)


def limit(nav: Nav, st: VehicleState, lim: Limit | None, p: FloorParams) -> tuple[Nav, bool]:
    """nav with its vertical demand kept above the limit, and whether the limit changed it
    (more than the descent's slowing). A height target is raised to it, its sink capped at
    sqrt(2 decel room) (room: the CG's height over it); a climb demand sinking faster than
    that is raised to it, and below the limit it climbs back at the depth loop's rate. The
    pilot's collective (thrust_frac: STABILIZE) is the pilot's."""
    if lim is None or nav.thrust_frac is not None:
        return nav, False
    room = st.height_m - lim.height_m
    sink = math.sqrt(2.0 * p.decel_m_s2 * room) if room > 0.0 else 0.0
    if nav.climb_m_s is not None:
        least = -sink if room > 0.0 else min(p.climb_max_m_s, -p.hgt_kp * room)
        if nav.climb_m_s >= least:
            return nav, False
        return replace(nav, climb_m_s=least), room < AT_LIMIT_M
    if nav.height_m is None:
        return nav, False
    cap = sink if nav.sink_max_m_s is None else min(sink, nav.sink_max_m_s)
    h = nav.height_m
    if h >= lim.height_m:
        return (nav if nav.sink_max_m_s == cap else replace(nav, sink_max_m_s=cap)), False
    return replace(nav, height_m=lim.height_m, sink_max_m_s=cap), True
