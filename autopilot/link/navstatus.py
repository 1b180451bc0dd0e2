"""What the estimate uses, for ground stations, from the autopilot's own state on the sim clock:
ESTIMATOR_STATUS with PX4's meaning of each flag, NAMED_VALUE_INT NAVSRC naming the horizontal
sources in use (hauv.navsource), and DISTANCE_SENSOR with the height above the floor while a
DVL's floor range is fresh (from the autopilot, pointing down, as ArduSub relays its
rangefinder). autopilot.link.telemetry streams them.

ESTIMATOR_STATUS's flags:
  ATTITUDE              the attitude filter has levelled
  VELOCITY_HORIZ        GPS velocity taken, or an external velocity fused, within 1 s
  VELOCITY_VERT,        the height filter is ready (pressure: above the surface in air, the
  POS_VERT_ABS          depth under water)
  POS_HORIZ_REL,        the horizontal position is valid (VehicleState.pos_valid: GPS or an
  POS_HORIZ_ABS         external position within 1 s, or under water dead reckoning from one
                        for up to DR_MAX_S); north and east count from the surveyed pad, so
                        the relative and the absolute position are one
  POS_VERT_AGL          a floor range within twice EV_MAX_AGE_S
  PRED_POS_HORIZ_REL    a horizontal aid is in use (NAVSRC's GPS, VELOCITY_AID, POSITION_AID)
  PRED_POS_HORIZ_ABS    GPS or an external position is in use
  GPS_GLITCH            the GPS gate is refusing fixes (EST_GPS_GATE_M, EST_VEL_GATE_M_S)
CONST_POS_MODE and ACCEL_ERROR are never set. The test ratios and the accuracies are 0
(MAVLink has no "unknown" for them): the gates keep no test ratio, and the one sigma the
estimate has is private to the external navigation gate.

NAVSRC's bits: GPS a fix fused within 1 s; VELOCITY_AID, POSITION_AID an external velocity or
position fused within twice the age its kind may have (EV_MAX_AGE_S, EV_POS_MAX_AGE_S: when a
source of it is dropped); DEAD_RECKONING none of these, the position still valid; STANDBY an
aid held back while GPS has priority.

DISTANCE_SENSOR: current_distance the tilt-corrected height above the floor (cm), min 0 and
max 65534 cm (the height relayed, not the sensor's own limits, which the autopilot does not
keep), type UNKNOWN, covariance 255 (unknown); sent only while the range is fresh.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import development as mavlink

from autopilot.estimation.extnav import DROP_AGES, POSITION, VELOCITY
from hauv import navsource as ns

if TYPE_CHECKING:
    from autopilot.loop import Autopilot

AIDED_S = 1.0  # a fix or an aid this recent: the estimate is aided by it
DOWN = mavlink.MAV_SENSOR_ROTATION_PITCH_270
MAX_CM = 65534  # the most a uint16 holds that is not UINT16_MAX (MAVLink's "unknown")
NAME = ns.NAME.encode()


def _recent(now_s: float, then_s: float | None, within_s: float) -> bool:
    return then_s is not None and now_s - then_s <= within_s


def sources(ap: Autopilot) -> int:
    """NAVSRC's bits (hauv.navsource) now."""
    st, hor, ext = ap.state, ap.hor_est, ap.extnav
    t = st.time_s  # type: ignore[union-attr]
    bits = 0
    if hor.last_fix_s is not None and t - hor.last_fix_s < AIDED_S:  # the estimate's rule
        bits |= ns.GPS
    if _recent(t, ext.last_vel_s, DROP_AGES * ext.age_s(VELOCITY)):
        bits |= ns.VELOCITY_AID
    if _recent(t, ext.last_pos_s, DROP_AGES * ext.age_s(POSITION)):
        bits |= ns.POSITION_AID
    if not bits and st.pos_valid:  # type: ignore[union-attr]
        bits |= ns.DEAD_RECKONING
    if any(s.standby for s in ap.nav_sources):
        bits |= ns.STANDBY
    return bits


def flags(ap: Autopilot, navsrc: int) -> int:
    """ESTIMATOR_STATUS's flags now, given NAVSRC's bits."""
    st, hor, ext = ap.state, ap.hor_est, ap.extnav
    t = st.time_s  # type: ignore[union-attr]
    out = 0
    if ap.att_est.ready:
        out |= mavlink.ESTIMATOR_ATTITUDE
    if hor.velocity_fresh(t) or _recent(t, ext.last_vel_s, AIDED_S):
        out |= mavlink.ESTIMATOR_VELOCITY_HORIZ
    if ap.hgt_est.ready:
        out |= mavlink.ESTIMATOR_VELOCITY_VERT | mavlink.ESTIMATOR_POS_VERT_ABS
    if st.pos_valid:  # type: ignore[union-attr]
        out |= mavlink.ESTIMATOR_POS_HORIZ_REL | mavlink.ESTIMATOR_POS_HORIZ_ABS
    if ext.floor(t) is not None:
        out |= mavlink.ESTIMATOR_POS_VERT_AGL
    if navsrc & (ns.GPS | ns.VELOCITY_AID | ns.POSITION_AID):
        out |= mavlink.ESTIMATOR_PRED_POS_HORIZ_REL
    if navsrc & (ns.GPS | ns.POSITION_AID):
        out |= mavlink.ESTIMATOR_PRED_POS_HORIZ_ABS
    if hor.refused_s(t) > 0.0:
        out |= mavlink.ESTIMATOR_GPS_GLITCH
    return out


def estimator_status(ap: Autopilot) -> list:
    """ESTIMATOR_STATUS, and NAVSRC with it (its interval is that stream's)."""
    st = ap.state
    bits = sources(ap)
    t_us = round(st.time_s * 1e6)  # type: ignore[union-attr]
    ms = int(st.time_s * 1000) & 0xFFFFFFFF  # type: ignore[union-attr]
    return [mavlink.MAVLink_estimator_status_message(t_us, flags(ap, bits), 0.0, 0.0, 0.0, 0.0,
                                                     0.0, 0.0, 0.0, 0.0),
            mavlink.MAVLink_named_value_int_message(ms, NAME, bits)]


def distance_sensor(ap: Autopilot) -> list:
    """DISTANCE_SENSOR (down) with the height above the floor, while a range is fresh."""
    st = ap.state
    floor_m = ap.extnav.floor(st.time_s)  # type: ignore[union-attr]
    if floor_m is None or not math.isfinite(floor_m):
        return []
    cm = max(0, min(MAX_CM, round(floor_m * 100.0)))
    return [mavlink.MAVLink_distance_sensor_message(
        int(st.time_s * 1000) & 0xFFFFFFFF, 0, MAX_CM, cm,  # type: ignore[union-attr]
        mavlink.MAV_DISTANCE_SENSOR_UNKNOWN, 0, DOWN, 255)]
