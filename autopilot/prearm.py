"""Pre-arm checks: each returns what it found wrong, in words a pilot acts on. Pure.

sensor_failures looks at the autopilot's last sensor frame, GPS fix, estimate, battery and
failsafes; param_failures at parameter values that contradict each other; mission_failures
at a mission AUTO would fly beyond the fences. RUN_PREARM_CHECKS reports them all; an arming
is refused with the first.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from autopilot import failsafe as fs
from hauv import mission as m

if TYPE_CHECKING:
    from autopilot.loop import Autopilot

GYRO_RANGE_RAD_S = 34.9  # 2000 deg/s: a reading there is a saturated or broken gyro
ACCEL_RANGE_M_S2 = 156.9  # 16 g
MAG_GAUSS = (0.15, 1.0)


def sensor_failures(ap: Autopilot) -> list[str]:
    """The simulator link, the sensors, the estimate and the battery, as of the last frame."""
    v, f = ap.v, ap.failsafes
    if ap.last_imu is None:
        return ["no sensor data yet (is the simulator running?)"]
    out = []
    if fs.SIM in f.active:
        out.append("simulator link lost")
    imu = ap.last_imu
    gyro = math.sqrt(sum(x * x for x in imu.gyro_frd_rad_s))
    acc = math.sqrt(sum(x * x for x in imu.accel_frd_m_s2))
    mag = math.sqrt(sum(x * x for x in imu.mag_frd_gauss))
    if not gyro < GYRO_RANGE_RAD_S:
        out.append(f"gyro: {gyro:.1f} rad/s, at the end of its range")
    if not acc < ACCEL_RANGE_M_S2:
        out.append(f"accelerometer: {acc:.0f} m/s^2, at the end of its range")
    if not MAG_GAUSS[0] < mag < MAG_GAUSS[1]:
        out.append(f"compass: field {mag:.2f} gauss (interference?)")
    low, high = ap.hgt_est.p.plausible_hpa
    if not low < imu.abs_pressure_hpa < high:
        out.append(f"barometer: {imu.abs_pressure_hpa:.0f} hPa")
    st = ap.state
    in_water = st is not None and st.in_water
    if not (ap.att_est.initialised and ap.hgt_est.ready):
        out.append("estimator not ready (attitude and pressure reference)")
    elif not in_water and (st is None or not st.pos_valid):
        fix = ap.last_fix
        out.append("GPS: no 3D fix" if fix is None or not fix.fix_3d
                   else "estimator: no horizontal position yet")
    if fs.EKF in f.active:
        out.append("estimator diverged from GPS")
    volt = ap.battery[0]
    if math.isnan(volt):
        out.append("battery: no telemetry")
    elif fs.BATT_CRT in f.active or fs.BATT_LOW in f.active:
        out.append(f"battery {'critical' if fs.BATT_CRT in f.active else 'low'}: {volt:.2f} V")
    elif v["BATT_ARM_V"] > 0.0 and volt < v["BATT_ARM_V"]:
        out.append(f"battery {volt:.2f} V, below the reserve BATT_ARM_V {v['BATT_ARM_V']:g} V")
    return out


def param_failures(v: dict[str, Any]) -> list[str]:
    """Parameters that contradict each other."""
    out = []
    crt, low, arm = v["BATT_CRT_V"], v["BATT_LOW_V"], v["BATT_ARM_V"]
    if crt > 0.0 and low > 0.0 and crt >= low:
        out.append(f"params: BATT_CRT_V {crt:g} must be below BATT_LOW_V {low:g}")
    if low > 0.0 and arm > 0.0 and low >= arm:
        out.append(f"params: BATT_LOW_V {low:g} must be below BATT_ARM_V {arm:g}")
    if v["SURFACE_DEPTH_M"] >= v["DIVE_DEPTH_M"]:
        out.append("params: SURFACE_DEPTH_M must be less than DIVE_DEPTH_M")
    if v["FENCE_ENABLE"]:
        inside = v["FENCE_ALT_M"] - v["FENCE_MARGIN_M"]
        for name in ("TKOFF_ALT_M", "RTL_ALT_M", "BREACH_ALT_M", "LAND_RETRY_ALT_M"):
            if v[name] > inside:
                out.append(f"params: {name} {v[name]:g} is not inside FENCE_ALT_M "
                           f"{v['FENCE_ALT_M']:g} less FENCE_MARGIN_M")
        if v["DIVE_DEPTH_M"] > v["FENCE_DEPTH_M"] - v["FENCE_MARGIN_M"]:
            out.append(f"params: DIVE_DEPTH_M {v['DIVE_DEPTH_M']:g} is not inside "
                       f"FENCE_DEPTH_M {v['FENCE_DEPTH_M']:g} less FENCE_MARGIN_M")
    return out


def mission_failures(mission: m.Mission, site: m.Site, v: dict[str, Any]) -> list[str]:
    """What stops AUTO flying this mission: none loaded, or an item beyond a fence."""
    if not mission.items:
        return ["AUTO has no mission"]
    if not v["FENCE_ENABLE"]:
        return []
    out = []
    margin = v["FENCE_MARGIN_M"]  # as for the parameters: an overshoot must not breach it
    for seq, item in enumerate(mission.items):
        if item.command not in m.POSITIONAL or m.is_here(item):
            continue
        h = m.local_target(item, site)[2]
        if h > v["FENCE_ALT_M"] - margin:
            out.append(f"mission item {seq + mission.wire_offset}: {h:.1f} m high, not "
                       f"inside FENCE_ALT_M {v['FENCE_ALT_M']:g} m less FENCE_MARGIN_M")
        elif -h > v["FENCE_DEPTH_M"] - margin:
            out.append(f"mission item {seq + mission.wire_offset}: {-h:.2f} m deep, not "
                       f"inside FENCE_DEPTH_M {v['FENCE_DEPTH_M']:g} m less FENCE_MARGIN_M")
    return out
