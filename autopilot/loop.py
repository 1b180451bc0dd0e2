"""One autopilot tick, top to bottom: sensors -> estimator -> setpoint -> attitude and rate
control -> per-rotor medium -> interface cut -> allocation -> rotor commands.

Pure: the tick takes the sensor frame (its time is the sim clock) and returns the commands.
This first version flies one behaviour: hold a height (through the surface too) at the boot
heading, and the position where it was asked to while GPS is fresh (level without it); the
mode registry and the missions come next (issue 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import params
from autopilot.control.attitude import AttitudeController, AttitudeGains, tilt_quat
from autopilot.control.horizontal import HorizontalGains, PositionController
from autopilot.control.vertical import HeightController, VerticalGains
from autopilot.estimation.attitude import AttitudeFilter, AttitudeParams
from autopilot.estimation.gps_accel import GpsAccel
from autopilot.estimation.height import HeightFilter, HeightParams
from autopilot.estimation.horizontal import HorizontalFilter
from autopilot.estimation.medium import RotorLoadMedium
from autopilot.messages import (
    AttitudeEstimate,
    EscTelemetry,
    GpsFix,
    HeightEstimate,
    ImuFrame,
    TruthState,
)
from autopilot.mixing.allocation import Saturation, Wrench, allocate
from autopilot.mixing.effectiveness import effectiveness
from autopilot.mixing.geometry import x8_geometry
from autopilot.transition import CutParams, InterfaceCut
from hauv.frames import euler_321, quat_from_euler, rotation


def load_values(overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The autopilot's view of the declarations: vehicle, site (declination) and its own."""
    decls: dict[str, params.Declaration] = {}
    for name in ("vehicle", "world", "autopilot"):
        decls.update(params.load(name))
    if overrides:
        decls = params.apply_overrides(decls, overrides)
    return {name: d.value for name, d in decls.items()}


@dataclass(frozen=True, slots=True)
class TickOutput:
    """Rotor commands (fractions of omega_max_air, motor order) and what the tick saw."""

    commands: tuple[float, ...]
    armed: bool
    height_m: float
    rotor_depth_m: tuple[float, ...]
    cut_scale: tuple[float, ...]
    saturation: Saturation


class Autopilot:
    """The tick and the state it carries between ticks."""

    def __init__(self, values: dict[str, Any], ground_truth: bool = False) -> None:
        v = values
        self.v = v
        self.ground_truth = ground_truth  # fly on the sim's truth: for debugging only
        self._truth: TruthState | None = None
        self.geom = x8_geometry(v)
        self.att_est = AttitudeFilter(AttitudeParams.from_values(v))
        self.gps_accel = GpsAccel()
        self.hgt_est = HeightFilter(HeightParams.from_values(v))
        self.hor_est = HorizontalFilter(v["EST_POS_TAU_S"])
        self.load_medium = RotorLoadMedium(v)
        self.att_ctl = AttitudeController(AttitudeGains.from_values(v))
        self.pos_ctl = PositionController(HorizontalGains.from_values(v))
        self.pos_sp_ne_m: tuple[float, float] | None = None
        self.landing = False
        self.cruise_pitch_rad: float | None = None  # the paper's horizontal mode, under water
        self.landed_disarmed = False
        self._touch_s = 0.0
        self.hgt_ctl = HeightController(VerticalGains.from_values(v))
        self.cut = InterfaceCut(CutParams.from_values(v), len(self.geom))
        self.height_sp_m: float | None = None
        self.yaw_sp_rad: float | None = None
        self._last_t: float | None = None
        self._sat = Saturation()
        self._thrust_clipped = False
        n = len(self.geom)
        self._w_min_sq = [v["ALLOC_OMEGA_MIN"] ** 2] * n
        self._last_out: TickOutput | None = None

    def land(self) -> None:
        """Descend at LAND_SPEED_M_S where it is; disarm on touchdown."""
        self.landing = True

    def truth(self, state: TruthState) -> None:
        """Take the simulator's ground truth (used only when built with ground_truth=True)."""
        self._truth = state

    def esc(self, telemetry: EscTelemetry) -> None:
        """Take the ESC telemetry (rotor speed and current; it arrives between ticks)."""
        self.load_medium.update(telemetry)

    def gps(self, fix: GpsFix) -> None:
        """Take a GPS report (it arrives between ticks, at 10 Hz)."""
        self.gps_accel.gps(fix)
        self.hor_est.gps(fix)

    def tick(self, imu: ImuFrame) -> TickOutput:
        """Run one tick on a sensor frame; a frame not newer than the last gets the last answer."""
        if self._last_t is not None and imu.time_s <= self._last_t and self._last_out:
            return self._last_out  # the same frame again (a resend): answer as before
        dt = 1.0 / 400.0 if self._last_t is None else imu.time_s - self._last_t
        self._last_t = imu.time_s
        out = self._tick(imu, dt)
        self._last_out = out
        return out

    def _tick(self, imu: ImuFrame, dt: float) -> TickOutput:
        v = self.v

        # estimation
        att = self.att_est.update(dt, imu.gyro_frd_rad_s, imu.accel_frd_m_s2, imu.mag_frd_gauss,
                                  self.gps_accel.at(imu.time_s))
        hgt = self.hgt_est.update(dt, att.quat, imu.accel_frd_m_s2, imu.abs_pressure_hpa)
        self.hor_est.predict(dt, att.quat, imu.accel_frd_m_s2)
        pos_ne, vel_ne = tuple(self.hor_est.pos_ne_m), tuple(self.hor_est.vel_ne_m_s)
        last = self.hor_est.last_fix_s
        gps_fresh = last is not None and imu.time_s - last < 1.0
        ready = self.att_est.initialised and self.hgt_est.ready
        if self.ground_truth:
            tr = self._truth
            ready = tr is not None
            if tr is not None:
                att = AttitudeEstimate(tr.quat, tr.rate_frd_rad_s, (0.0, 0.0, 0.0))
                hgt = HeightEstimate(-tr.pos_ned_m[2], -tr.vel_ned_m_s[2], tr.pos_ned_m[2] > 0)
                pos_ne, vel_ne = tr.pos_ned_m[:2], tr.vel_ned_m_s[:2]
                gps_fresh = True
        n = len(self.geom)
        if not ready or self.height_sp_m is None or self.landed_disarmed:
            return TickOutput((0.0,) * n, False, hgt.height_m, (0.0,) * n, (1.0,) * n,
                              Saturation())
        if self.yaw_sp_rad is None:
            self.yaw_sp_rad = euler_321(*att.quat)[2]

        # setpoint: hold the height; hold the position while GPS is fresh, else stay level
        if self.pos_sp_ne_m is None:
            self.pos_sp_ne_m = (pos_ne[0], pos_ne[1])
        if gps_fresh:
            a_n, a_e = self.pos_ctl.update(dt, self.pos_sp_ne_m, pos_ne, vel_ne,
                                           hold=self._sat.roll_pitch)
        else:
            a_n = a_e = 0.0
            self.pos_ctl.reset()
        height_sp = self.height_sp_m
        if self.landing:  # aim well below: the sink cap sets the pace, touchdown ends it
            height_sp = hgt.height_m - 10.0
        a_up = self.hgt_ctl.update(dt, height_sp, hgt.height_m, hgt.climb_m_s,
                                   hold_up=self._sat.thrust_upper,
                                   hold_down=self._sat.thrust_lower or self._thrust_clipped,
                                   sink_max_m_s=v["LAND_SPEED_M_S"] if self.landing else None)
        if self.cruise_pitch_rad is not None and hgt.height_m < 0.0:
            # horizontal mode: nose down so the thrust points along the track; the thrust's
            # vertical part (cos pitch) holds the depth, the rest drives it forward
            q_sp = quat_from_euler(0.0, -self.cruise_pitch_rad, self.yaw_sp_rad)
        else:
            q_sp = tilt_quat(self.yaw_sp_rad, (a_n, a_e, -v["g_air_m_s2"] - a_up),
                             math.radians(v["TILT_MAX_DEG"]))
        rp = self._sat.roll_pitch
        torque = self.att_ctl.update(dt, att.quat, att.rate_frd_rad_s, q_sp,
                                     hold=(rp, rp, self._sat.yaw))

        # per-rotor medium from the estimated pose, confirmed by each rotor's load (a rotor
        # whose load says water is treated as wet whatever the pose says), and the cut
        _, _, _, _, _, _, r20, r21, r22 = rotation(*att.quat)
        depth = tuple(-hgt.height_m + r20 * g.x_m + r21 * g.y_m + r22 * g.z_m for g in self.geom)
        by_load = self.load_medium.latest.wet or (None,) * n
        wet = [d > 0.0 or lw is True for d, lw in zip(depth, by_load, strict=True)]
        rho = [v["rho_water_kg_m3"] if w else v["rho_air_kg_m3"] for w in wet]
        cut = self.cut.update(imu.time_s, depth, [-hgt.climb_m_s] * n)
        w_max = [(v["omega_max_water_rad_s"] if w else v["omega_max_air_rad_s"]) * s
                 for w, s in zip(wet, cut.scale, strict=True)]

        # collective thrust: weight less buoyancy, plus the demanded acceleration, along the tilt
        top, bottom = v["hull_column_top_m"], v["hull_column_bottom_m"]
        immersed = min(1.0, max(0.0, (bottom - hgt.height_m) / (bottom - top)))  # column wet
        g = v["g_air_m_s2"]
        weight = v["mass_kg"] * (g - immersed * (g - v["g_water_m_s2"]))
        thrust = (weight + v["mass_kg"] * a_up) / max(0.3, r22)
        self._thrust_clipped = thrust < 0.0  # rotors only push: less than none is not possible
        thrust = max(0.0, thrust)
        if self.landing:  # touchdown: asked to sink at LAND_SPEED, yet not sinking
            touching = abs(hgt.climb_m_s) < 0.2 * v["LAND_SPEED_M_S"]
            self._touch_s = self._touch_s + dt if touching else 0.0
            if self._touch_s >= v["LAND_DETECT_S"]:
                self.landed_disarmed = True
        eff = effectiveness(self.geom, v["k_t_m4"], v["k_q_m5"], rho)
        out = allocate(eff, Wrench(thrust, *torque), self._w_min_sq, [w * w for w in w_max],
                       v["ALLOC_ITER"])
        self._sat = out.saturation
        wmax_air = v["omega_max_air_rad_s"]
        return TickOutput(tuple(w / wmax_air for w in out.omega_rad_s), True, hgt.height_m,
                          depth, cut.scale, out.saturation)
