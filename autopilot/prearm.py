"""Pre-arm checks: each returns what it found wrong, in words a pilot acts on. Pure.

sensor_failures looks at a SensorSnapshot (the loop's last sensor frame, GPS fix, estimate,
battery and failsafes); param_failures at parameter values that contradict each other;
mission_failures at a mission AUTO would fly beyond the fences. RUN_PREARM_CHECKS reports them
all; an arming is refused with the first. lacking_media says in which medium the vehicle's
rotors cannot fly it (vehicles.authority); the commander refuses the modes, targets and
mission items there (mission_medium_failures).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot import failsafe as fs
from autopilot.messages import GpsFix, ImuFrame
from hauv import mission as m
from hauv.media import AIR, WATER

GYRO_RANGE_RAD_S = 34.9  # 2000 deg/s: a reading there is a saturated or broken gyro
ACCEL_RANGE_M_S2 = 156.9  # 16 g
MAG_GAUSS = (0.15, 1.0)
NO_TORQUE = 1e-6  # a torque (N m) under this share of the thrust (N) times a metre is none
WHERE = {AIR: "in the air", WATER: "under water"}


@dataclass(frozen=True, slots=True)
class SensorSnapshot:
    """What the sensor checks look at, as of the last tick."""

    imu: ImuFrame | None  # the last sensor frame; None before the first
    fix: GpsFix | None  # the last GPS report taken
    estimator_ready: bool  # attitude aligned and pressure reference taken
    in_water: bool  # the estimate's hull below the surface
    pos_valid: bool  # the estimate has a horizontal position
    failsafes: frozenset[str]  # the active failsafes' kinds (autopilot.failsafe)
    battery_v: float  # bus voltage; NaN before the first ESC telemetry
    plausible_hpa: tuple[float, float]  # the barometer's believable range (low, high)
    batt_arm_v: float  # BATT_ARM_V: the least voltage to arm on (0: no check)


def sensor_failures(s: SensorSnapshot) -> list[str]:
    """The simulator link, the sensors, the estimate and the battery, as of the last frame."""
    imu, f = s.imu, s.failsafes
    if imu is None:
        return ["no sensor data yet (is the simulator running?)"]
    out = []
    if fs.SIM in f:
        out.append("simulator link lost")
    gyro = math.sqrt(sum(x * x for x in imu.gyro_frd_rad_s))
    acc = math.sqrt(sum(x * x for x in imu.accel_frd_m_s2))
    mag = math.sqrt(sum(x * x for x in imu.mag_frd_gauss))
    if not gyro < GYRO_RANGE_RAD_S:
        out.append(f"gyro: {gyro:.1f} rad/s, at the end of its range")
    if not acc < ACCEL_RANGE_M_S2:
        out.append(f"accelerometer: {acc:.0f} m/s^2, at the end of its range")
    if not MAG_GAUSS[0] < mag < MAG_GAUSS[1]:
        out.append(f"compass: field {mag:.2f} gauss (interference?)")
    low, high = s.plausible_hpa
    if not low < imu.abs_pressure_hpa < high:
        out.append(f"barometer: {imu.abs_pressure_hpa:.0f} hPa")
    if not s.estimator_ready:
        out.append("estimator not ready (attitude and pressure reference)")
    elif not s.in_water and not s.pos_valid:
        fix = s.fix
        out.append("GPS: no 3D fix" if fix is None or not fix.fix_3d
                   else "estimator: no horizontal position yet")
    if fs.EKF in f:
        out.append("estimator diverged from GPS")
    volt, arm = s.battery_v, s.batt_arm_v
    if math.isnan(volt):
        out.append("battery: no telemetry")
    elif fs.BATT_CRT in f or fs.BATT_LOW in f:
        out.append(f"battery {'critical' if fs.BATT_CRT in f else 'low'}: {volt:.2f} V")
    elif arm > 0.0 and volt < arm:
        out.append(f"battery {volt:.2f} V, below the reserve BATT_ARM_V {arm:g} V")
    return out


def param_failures(v: Mapping[str, Any]) -> list[str]:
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


def outside_fences(height_m: float, v: Mapping[str, Any]) -> str | None:
    """Why a target height_m (m above the surface, < 0 a depth) is not inside the fences less
    FENCE_MARGIN_M (an overshoot must not breach them); None inside, or with the fences off.
    The one rule for takeoff, goto, reposition, every mission item and the arming check."""
    if not v["FENCE_ENABLE"]:
        return None
    margin = v["FENCE_MARGIN_M"]
    if height_m > v["FENCE_ALT_M"] - margin:
        return (f"{height_m:.1f} m high, not inside FENCE_ALT_M {v['FENCE_ALT_M']:g} m less "
                "FENCE_MARGIN_M (the altitude fence)")
    if -height_m > v["FENCE_DEPTH_M"] - margin:
        return (f"{-height_m:.2f} m deep, not inside FENCE_DEPTH_M {v['FENCE_DEPTH_M']:g} m "
                "less FENCE_MARGIN_M (the depth fence)")
    return None


def mission_fence_failures(mission: m.Mission, site: m.Site, v: Mapping[str, Any]
                           ) -> list[str]:
    """Every item of the mission with a target outside the fences, by its wire number."""
    out = []
    for seq, item in enumerate(mission.items):
        if item.command not in m.POSITIONAL or m.is_here(item):
            continue
        why = outside_fences(m.local_target(item, site)[2], v)
        if why is not None:
            out.append(f"mission item {seq + mission.wire_offset}: {why}")
    return out


def mission_failures(mission: m.Mission, site: m.Site, v: Mapping[str, Any]) -> list[str]:
    """What stops AUTO flying this mission: none loaded, or an item beyond a fence (checked
    at the upload too; here again, as the fences may have changed since)."""
    if not mission.items:
        return ["AUTO has no mission"]
    return mission_fence_failures(mission, site, v)


def lacking_media(vehicle: Any) -> dict[str, str]:
    """The media (air, water) where the vehicle (vehicles.Vehicle) cannot fly, each with why:
    every rotor at its limit there does not lift its net weight (vehicles.authority's hover
    fraction of 1 or more), or makes no torque one way about an axis."""
    from vehicles.authority import authority

    out = {}
    for medium in (AIR, WATER):
        a = authority(vehicle, medium)
        where = WHERE[medium]
        if not a.hover_fraction < 1.0:
            out[medium] = (f"the vehicle cannot hold its height {where}: its rotors at their "
                           f"limits there lift {1.0 / a.hover_fraction:.0%} of its net weight")
            continue
        none = [axis for axis, t in (("roll", a.roll_nm), ("pitch", a.pitch_nm),
                                     ("yaw", a.yaw_nm)) if t <= NO_TORQUE * a.thrust_n]
        if none:
            out[medium] = (f"the vehicle cannot command {' or '.join(none)} {where}: its "
                           "rotors make no such torque there")
    return out


def medium_of_height(height_m: float) -> str:
    """The medium a target height (m above the surface; < 0 a depth) is in."""
    return WATER if height_m < 0.0 else AIR


def mission_medium_failures(mission: m.Mission, site: m.Site, lacking: Mapping[str, str]
                            ) -> list[str]:
    """Every item of the mission whose leg is flown in a medium the vehicle cannot fly in
    (lacking: lacking_media's), by its wire number: a target's height decides, a takeoff,
    landing and return to launch are in the air."""
    if not lacking:
        return []
    out = []
    for seq, item in enumerate(mission.items):
        if item.command in (m.NAV_TAKEOFF, m.NAV_LAND, m.NAV_RETURN_TO_LAUNCH):
            medium = AIR
        elif item.command in m.POSITIONAL and not m.is_here(item):
            medium = medium_of_height(m.local_target(item, site)[2])
        else:
            continue
        if medium in lacking:
            out.append(f"mission item {seq + mission.wire_offset}: {lacking[medium]}")
    return out
