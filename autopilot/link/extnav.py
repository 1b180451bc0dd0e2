"""External navigation messages -> typed aids (autopilot.messages), or a refusal with its reason.

From the simulator's datagrams (its DVL, its acoustic fix) or a ground-station or API link (a
companion computer), the same messages: ODOMETRY (velocity in body FRD or local NED, and a
local NED position when it has one), VISION_POSITION_ESTIMATE, VISION_SPEED_ESTIMATE,
GPS_INPUT and DISTANCE_SENSOR pointing down. Times are on the vehicle's clock (the sim clock in
SITL: TIMESYNC answers it, ATTITUDE's time_boot_ms is it in ms); a time of 0 is taken as the
last sensor frame's. Positions are north and east of the vehicle's home (LOCAL_POSITION_NED's
frame); GPS_INPUT's latitude and longitude are turned into it. Refused: a field that is not a
number, a frame not named, a time beyond the last sensor frame by more than EV_FUTURE_S, an
ODOMETRY of quality under EV_QUAL_MIN, a covariance below zero, a GPS_INPUT without a 3D fix,
a range outside the sensor's own limits or not pointing down (PITCH_270, or CUSTOM with a unit
quaternion turning body x onto an axis within 60 deg of body down, as a tilted DVL reports it).
Pure but for on_message, which hands the aids to an Autopilot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.messages import PositionAid, RangeAid, VelocityAid
from hauv.frames import EARTH_RADIUS_M

if TYPE_CHECKING:
    from autopilot.estimation.extnav import Verdict
    from autopilot.loop import Autopilot

Aid = VelocityAid | PositionAid | RangeAid
MESSAGE_IDS = frozenset((mavlink.MAVLINK_MSG_ID_ODOMETRY,
                         mavlink.MAVLINK_MSG_ID_VISION_POSITION_ESTIMATE,
                         mavlink.MAVLINK_MSG_ID_VISION_SPEED_ESTIMATE,
                         mavlink.MAVLINK_MSG_ID_GPS_INPUT,
                         mavlink.MAVLINK_MSG_ID_DISTANCE_SENSOR))
BODY_FRD, LOCAL_NED = mavlink.MAV_FRAME_BODY_FRD, mavlink.MAV_FRAME_LOCAL_NED
DOWN = mavlink.MAV_SENSOR_ROTATION_PITCH_270
CUSTOM = mavlink.MAV_SENSOR_ROTATION_CUSTOM
IGNORE_VEL_H = mavlink.GPS_INPUT_IGNORE_FLAG_VEL_HORIZ
IGNORE_SPEED_ACC = mavlink.GPS_INPUT_IGNORE_FLAG_SPEED_ACCURACY
IGNORE_HORIZ_ACC = mavlink.GPS_INPUT_IGNORE_FLAG_HORIZONTAL_ACCURACY
GPS_VEL_SIGMA_M_S = 0.3  # a GPS_INPUT velocity without its accuracy (ArduPilot's default)


class Refused(Exception):  # noqa: N818 - a refusal, not an error
    """An aid not taken, and why."""


def source_of(m) -> str:
    """The sender's name: the message and its system/component ids."""
    return f"{m.get_type()} {m.get_srcSystem()}/{m.get_srcComponent()}"


def _finite(*xs: float) -> None:
    if not all(math.isfinite(x) for x in xs):
        raise Refused("a field is not a number")


def _sigma(variance: float, default: float) -> float:
    """The 1-sigma of a covariance's diagonal entry: NaN is 'unknown' (MAVLink's), the default."""
    if math.isnan(variance):
        return default
    if not variance >= 0.0 or math.isinf(variance):
        raise Refused(f"covariance {variance:g} is not a variance")
    return math.sqrt(variance)


def _time(stamp_s: float, now_s: float | None, future_s: float) -> float:
    if now_s is None:
        raise Refused("no sensor frame yet")
    if stamp_s == 0.0:
        return now_s
    if stamp_s > now_s + future_s:
        raise Refused(f"from the future: {stamp_s - now_s:.3f} s after the last sensor frame")
    return stamp_s


def decode(m, now_s: float | None, home_deg: tuple[float, float] | None,
           v: Mapping[str, Any]) -> list[Aid]:
    """The aids of one message: now_s the last sensor frame's time (s), home_deg the
    estimate's origin (lat, lon), v the parameter values. Raises Refused."""
    mid = m.get_msgId()
    src = source_of(m)
    future = v["EV_FUTURE_S"]
    if mid == mavlink.MAVLINK_MSG_ID_ODOMETRY:
        return _odometry(m, src, _time(m.time_usec * 1e-6, now_s, future), v)
    if mid == mavlink.MAVLINK_MSG_ID_VISION_POSITION_ESTIMATE:
        _finite(m.x, m.y)
        t = _time(m.usec * 1e-6, now_s, future)
        cov = list(m.covariance) if m.covariance else [math.nan]
        s = max(_sigma(cov[0], v["EV_POS_NOISE"]),
                _sigma(cov[6], v["EV_POS_NOISE"]) if len(cov) > 6 else 0.0)
        return [PositionAid(t, m.x, m.y, s, src)]
    if mid == mavlink.MAVLINK_MSG_ID_VISION_SPEED_ESTIMATE:
        _finite(m.x, m.y, m.z)
        t = _time(m.usec * 1e-6, now_s, future)
        cov = list(m.covariance) if m.covariance else [math.nan]
        default = v["EV_VERR_MIN"]
        s = max(_sigma(cov[0], default), _sigma(cov[4], default) if len(cov) > 4 else 0.0)
        return [VelocityAid(t, (m.x, m.y, m.z), False, s, src)]
    if mid == mavlink.MAVLINK_MSG_ID_GPS_INPUT:
        return _gps_input(m, src, _time(m.time_usec * 1e-6, now_s, future), home_deg, v)
    if mid == mavlink.MAVLINK_MSG_ID_DISTANCE_SENSOR:
        return [_range(m, src, _time(m.time_boot_ms * 1e-3, now_s, future))]
    raise Refused(f"{m.get_type()} is not an external navigation message")


def _odometry(m, src: str, t: float, v: Mapping[str, Any]) -> list[Aid]:
    if m.quality < v["EV_QUAL_MIN"]:
        raise Refused(f"quality {m.quality} (under {v['EV_QUAL_MIN']}: failed, unknown or none)")
    aids: list[Aid] = []
    if m.child_frame_id not in (BODY_FRD, LOCAL_NED):
        raise Refused(f"velocity frame {m.child_frame_id} (BODY_FRD {BODY_FRD} or LOCAL_NED "
                      f"{LOCAL_NED} taken)")
    _finite(m.vx, m.vy, m.vz)
    lo, hi = v["EV_VERR_MIN"], v["EV_VERR_MAX"]
    by_quality = hi + (lo - hi) * (min(100, m.quality) - 1) / 99.0
    cov = m.velocity_covariance
    s = max(_sigma(cov[0], by_quality), _sigma(cov[6], by_quality))
    aids.append(VelocityAid(t, (m.vx, m.vy, m.vz), m.child_frame_id == BODY_FRD, s, src))
    if not (math.isnan(m.x) and math.isnan(m.y)):  # a DVL has none: NaN says so
        if m.frame_id != LOCAL_NED:
            raise Refused(f"position frame {m.frame_id} (LOCAL_NED {LOCAL_NED} taken)")
        _finite(m.x, m.y)
        pc = m.pose_covariance
        ps = max(_sigma(pc[0], v["EV_POS_NOISE"]), _sigma(pc[6], v["EV_POS_NOISE"]))
        aids.append(PositionAid(t, m.x, m.y, ps, src))
    return aids


def _gps_input(m, src: str, t: float, home_deg: tuple[float, float] | None,
               v: Mapping[str, Any]) -> list[Aid]:
    if m.fix_type < 3:
        raise Refused(f"fix type {m.fix_type}: no 3D fix")
    if home_deg is None:
        raise Refused("no home to place a latitude and longitude from")
    lat0, lon0 = home_deg
    n = math.radians(m.lat * 1e-7 - lat0) * EARTH_RADIUS_M
    e = math.radians(m.lon * 1e-7 - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
    flags = m.ignore_flags
    acc = v["EV_POS_NOISE"] if flags & IGNORE_HORIZ_ACC else m.horiz_accuracy
    _finite(acc)
    aids: list[Aid] = [PositionAid(t, n, e, acc, src)]
    if not flags & IGNORE_VEL_H:
        _finite(m.vn, m.ve)
        s = GPS_VEL_SIGMA_M_S if flags & IGNORE_SPEED_ACC else m.speed_accuracy
        _finite(s)
        aids.append(VelocityAid(t, (m.vn, m.ve, 0.0), False, s, src))
    return aids


def _range(m, src: str, t: float) -> RangeAid:
    axis = (0.0, 0.0, 1.0)
    if m.orientation == CUSTOM:
        w, x, y, z = m.quaternion
        _finite(w, x, y, z)
        if abs(w * w + x * x + y * y + z * z - 1.0) > 1e-3:
            raise Refused("orientation CUSTOM: its quaternion is not a unit one")
        axis = (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y))
        if axis[2] < 0.5:
            off_deg = math.degrees(math.acos(max(-1.0, min(1.0, axis[2]))))
            raise Refused(f"orientation CUSTOM: its axis is {off_deg:.0f} deg from body down "
                          "(60 at most)")
    elif m.orientation != DOWN:
        raise Refused(f"orientation {m.orientation}: not pointing down (PITCH_270 {DOWN}, or "
                      f"CUSTOM {CUSTOM} with a quaternion)")
    if not m.min_distance <= m.current_distance <= m.max_distance:
        raise Refused(f"{m.current_distance} cm outside its range {m.min_distance}-"
                      f"{m.max_distance} cm")
    if m.signal_quality == 1:  # 0 unknown, 1 invalid, 100 perfect
        raise Refused("signal quality 1: invalid")
    cov = m.covariance  # cm^2, 255 unknown
    sigma = 0.01 * math.sqrt(cov) if cov not in (0, 255) else 0.01 * max(1, m.min_distance)
    return RangeAid(t, m.current_distance * 0.01, max(sigma, 0.01), src, axis)


def on_message(ap: Autopilot, m) -> list[Verdict]:
    """Any link's one external navigation message, decoded and handed to the autopilot (the
    call a link makes for a message in MESSAGE_IDS): what became of each aid in it."""
    try:
        aids = decode(m, ap.last_time_s, ap.hor_est.home, ap.v)
    except Refused as exc:
        return [ap.extnav.refuse(source_of(m), str(exc))]
    return [ap.external_nav(a) for a in aids]
