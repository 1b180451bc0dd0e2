"""One autopilot tick, top to bottom: sensors -> estimator -> setpoint -> attitude and rate
control -> per-rotor medium -> interface cut -> allocation -> rotor commands.

Pure: the tick takes the sensor frame (its time is the sim clock) and returns the commands.
The commander (arming, modes, missions) turns the estimate into a Nav demand; requests reach
it through `ap.commander`, between ticks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import params
from autopilot import failsafe as fs
from autopilot import prearm
from autopilot.commander import IDLE, Commander
from autopilot.control.attitude import AttitudeController, AttitudeGains, tilt_quat
from autopilot.control.gains import blend, water_values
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
from autopilot.modes.leg import LegParams
from autopilot.modes.nav import Nav, VehicleState
from autopilot.transition import CutParams, InterfaceCut
from hauv import media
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
    mode: str = ""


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
        displaced = v["mass_kg"] * (1.0 - v["g_water_m_s2"] / v["g_air_m_s2"])  # kg of water
        self.hor_est = HorizontalFilter(
            v["EST_POS_TAU_S"], v["EST_DR_TAU_S"],
            0.5 * v["rho_water_kg_m3"] * v["drag_coefficient"] * v["area_m2"],
            v["mass_kg"] + v["added_mass_x"] * displaced,
            (v["home_lat_deg"], v["home_lon_deg"]), v["EST_GPS_GATE_M"], v["EST_GPS_RESET_S"],
            v["EST_VEL_GATE_M_S"])
        self._thrust_ne_n = (0.0, 0.0)  # last tick's horizontal thrust, for dead reckoning
        self._pos_due = self._att_due = -math.inf  # when the outer loops run next (sim s)
        self._pos_last: float | None = None
        self._acc = (0.0, 0.0, 0.0)  # the outer loops' last demand: N, E, up (m/s^2)
        self._rate_sp = (0.0, 0.0, 0.0)  # the attitude loop's last demand (rad/s, FRD)
        self.load_medium = RotorLoadMedium(v)
        self._gains = self._gain_sets()  # (air, water) per controller
        self.att_ctl = AttitudeController(self._gains[0][0])
        self.pos_ctl = PositionController(self._gains[1][0])
        self.hgt_ctl = HeightController(self._gains[2][0])
        self._immersion = 0.0  # of the hull column: 0 in air, 1 under water; blends the gains
        self.cut = InterfaceCut(CutParams.from_values(v), len(self.geom))
        self.commander = Commander(v)
        self.commander.checks = lambda: prearm.sensor_failures(self)
        self.failsafes = fs.Failsafes(v)
        self.gcs_silent_s: float | None = None  # wall s since a GCS heartbeat (the GCS link)
        self.last_imu: ImuFrame | None = None
        self._across: str | None = None  # the last demand was across the surface, to ...
        self.state: VehicleState | None = None  # the last tick's, for telemetry
        self.attitude: AttitudeEstimate | None = None
        self.wet: list[bool] = [False] * len(self.geom)  # each rotor's medium as estimated
        self.last_fix: GpsFix | None = None
        self.gps_dropped = 0  # fixes stamped off the frames' clock
        self.battery = (math.nan, math.nan)  # bus voltage (V) and current (A) from the ESCs
        self.yaw_sp_rad: float | None = None
        self._cruise_pitch_rad = 0.0  # the horizontal mode's pitch, slewed to its target
        self._touch_s = 0.0
        self._gps_since: float | None = None
        self._last_t: float | None = None
        self._sat = Saturation()
        self._thrust_clipped = False
        n = len(self.geom)
        self._w_min_sq = [v["ALLOC_OMEGA_MIN"] ** 2] * n
        self._last_out: TickOutput | None = None

    def restart(self) -> None:
        """A new simulation (its clock went back): start over from boot, disarmed, keeping the
        commander's mission, its listeners and every parameter value."""
        c, v = self.commander, self.v
        self.__init__(v, self.ground_truth)  # type: ignore[misc]
        c.checks = self.commander.checks
        c.armed, c.landed, c.behaviour, c.guided_target, c.runner = False, True, None, None, None
        c.mission_seq, c.ready, c.fs_mode = 0, False, None
        self.commander = c
        c.say("Sim restarted: booting again, disarmed")

    def _gain_sets(self) -> list:
        """(air, water) gains for the attitude, position and height controllers."""
        w = water_values(self.v)
        return [(cls.from_values(self.v), cls.from_values(w))
                for cls in (AttitudeGains, HorizontalGains, VerticalGains)]

    def set_param(self, name: str, value: float | int) -> None:
        """Take a new value for an autopilot parameter (already checked) at once: the gains,
        the limits, the cut, the estimators and navigation read it from the next tick on."""
        v = self.v
        v[name] = value
        self._gains = self._gain_sets()
        self._immersion = -1.0  # re-blend on the next tick
        self.cut.p = CutParams.from_values(v)
        self.att_est.p = AttitudeParams.from_values(v)
        self.hgt_est.p = HeightParams.from_values(v)
        self.hor_est.tau_s, self.hor_est.model_tau_s = v["EST_POS_TAU_S"], v["EST_DR_TAU_S"]
        self.hor_est.gate_m, self.hor_est.reset_s = v["EST_GPS_GATE_M"], v["EST_GPS_RESET_S"]
        self.hor_est.vgate_m_s = v["EST_VEL_GATE_M_S"]
        self.load_medium.omega_min = v["EST_WET_OMEGA"]
        self.load_medium.rho_split = v["EST_WET_RHO"]
        self._w_min_sq = [v["ALLOC_OMEGA_MIN"] ** 2] * len(self.geom)
        c = self.commander
        c.leg_params = LegParams.from_values(v)
        c.dive_depth_m, c.breach_alt_m = v["DIVE_DEPTH_M"], v["BREACH_ALT_M"]

    def truth(self, state: TruthState) -> None:
        """Take the simulator's ground truth (used only when built with ground_truth=True)."""
        self._truth = state

    def esc(self, telemetry: EscTelemetry) -> None:
        """Take the ESC telemetry (rotor speed and current; it arrives between ticks)."""
        self.load_medium.update(telemetry)
        self.battery = (telemetry.bus_v, telemetry.bus_a)

    def gps(self, fix: GpsFix) -> None:
        """Take a GPS report (it arrives between ticks, at 10 Hz); one stamped off the sensor
        frames' clock (over a second behind, or half a second ahead) is dropped."""
        last = self._last_t
        if last is not None and not last - 1.0 <= fix.time_s <= last + 0.5:
            self.gps_dropped += 1
            return
        self.last_fix = fix
        self.gps_accel.gps(fix)
        self.hor_est.gps(fix)

    @property
    def last_output(self) -> TickOutput | None:
        """The last tick's output."""
        return self._last_out

    @property
    def last_time_s(self) -> float | None:
        """Sim time of the last tick (s), None before the first."""
        return self._last_t

    def tick(self, imu: ImuFrame) -> TickOutput:
        """Run one tick on a sensor frame; a frame not newer than the last gets the last answer."""
        if self._last_t is not None and imu.time_s <= self._last_t and self._last_out:
            return self._last_out  # the same frame again (a resend): answer as before
        dt = 1.0 / 400.0 if self._last_t is None else min(0.1, imu.time_s - self._last_t)
        self._last_t = imu.time_s
        self.last_imu = imu
        out = self._tick(imu, dt)
        self._last_out = out
        return out

    def _idle(self, height_m: float, armed: bool) -> TickOutput:
        n = len(self.geom)
        self.att_ctl.reset()
        self.pos_ctl.reset()
        self.hgt_ctl.reset()
        self.yaw_sp_rad = None
        self._cruise_pitch_rad = 0.0
        self._sat = Saturation()
        self._thrust_ne_n = (0.0, 0.0)
        self._pos_due = self._att_due = -math.inf
        self._pos_last = None
        return TickOutput((0.0,) * n, armed, height_m, (0.0,) * n, (1.0,) * n, Saturation(),
                          self.commander.mode.name)

    def _outer(self, dt: float, nav: Nav, pos_valid: bool, pos_ne: tuple[float, float],
               vel_ne: tuple[float, float], hgt: HeightEstimate,
               vel_valid: bool = False) -> tuple[float, float, float]:
        """Position/velocity and height/climb loops: (north, east, up) acceleration (m/s^2)."""
        # horizontal: pilot tilt, or velocity (while the velocity is known), or position
        a_n = a_e = 0.0
        if nav.tilt_rp_rad is None and (pos_valid or vel_valid) and nav.vel_ne_m_s is not None:
            a_n, a_e = self.pos_ctl.update_velocity(dt, nav.vel_ne_m_s, vel_ne,
                                                    hold=self._sat.roll_pitch)
        elif nav.tilt_rp_rad is None and pos_valid and nav.pos_ne_m is not None:
            a_n, a_e = self.pos_ctl.update(dt, nav.pos_ne_m, pos_ne, vel_ne,
                                           hold=self._sat.roll_pitch,
                                           speed_max_m_s=nav.speed_max_m_s)
        else:
            self.pos_ctl.reset()

        # vertical: collective from the pilot, or a climb rate, or a height
        hold_up = self._sat.thrust_upper
        hold_down = self._sat.thrust_lower or self._thrust_clipped
        a_up = 0.0
        if nav.climb_m_s is not None:
            a_up = self.hgt_ctl.update_climb(dt, nav.climb_m_s, hgt.climb_m_s, hold_up,
                                             hold_down)
        elif nav.height_m is not None and nav.thrust_frac is None:
            a_up = self.hgt_ctl.update(dt, nav.height_m, hgt.height_m, hgt.climb_m_s,
                                       hold_up=hold_up, hold_down=hold_down,
                                       sink_max_m_s=nav.sink_max_m_s)
        else:
            self.hgt_ctl.reset()

        return a_n, a_e, a_up

    def _tick(self, imu: ImuFrame, dt: float) -> TickOutput:
        v = self.v

        # estimation
        att = self.att_est.update(dt, imu.gyro_frd_rad_s, imu.accel_frd_m_s2, imu.mag_frd_gauss,
                                  self.gps_accel.at(imu.time_s))
        hgt = self.hgt_est.update(dt, att.quat, imu.accel_frd_m_s2, imu.abs_pressure_hpa)
        self.hor_est.predict(dt, att.quat, imu.accel_frd_m_s2)
        last = self.hor_est.last_fix_s
        age = math.inf if last is None else imu.time_s - last
        # under water and without GPS: dead reckoning leans on the vehicle model
        self.hor_est.model(dt, self._thrust_ne_n, hgt.height_m < 0.0 and age >= 1.0)
        pos_ne, vel_ne = tuple(self.hor_est.pos_ne_m), tuple(self.hor_est.vel_ne_m_s)
        pos_valid = age < 1.0 or (hgt.height_m < 0.0 and age < v["DR_MAX_S"])
        if age >= 1.0:
            self._gps_since = None
        elif self._gps_since is None:
            self._gps_since = imu.time_s
        gps_s = 0.0 if self._gps_since is None else imu.time_s - self._gps_since
        ready = self.att_est.initialised and self.hgt_est.ready
        if self.ground_truth:
            tr = self._truth
            ready = tr is not None
            if tr is not None:
                att = AttitudeEstimate(tr.quat, tr.rate_frd_rad_s, (0.0, 0.0, 0.0))
                hgt = HeightEstimate(-tr.pos_ned_m[2], -tr.vel_ned_m_s[2], tr.pos_ned_m[2] > 0)
                pos_ne, vel_ne = tr.pos_ned_m[:2], tr.vel_ned_m_s[:2]
                pos_valid = True
        _, pitch, yaw = euler_321(*att.quat)
        st = VehicleState(imu.time_s, pos_ne, vel_ne, hgt.height_m, hgt.climb_m_s, yaw, pitch,
                          pos_valid, gps_s)
        self.state, self.attitude = st, att

        # gains for the medium: air and water sets blended by the hull column's immersion
        top, bottom = v["hull_column_top_m"], v["hull_column_bottom_m"]
        immersed = min(1.0, max(0.0, (bottom - hgt.height_m) / (bottom - top)))
        if abs(immersed - self._immersion) > 0.02 or (immersed in (0.0, 1.0)
                                                      and immersed != self._immersion):
            self._immersion = immersed
            for ctl, (air, water) in zip((self.att_ctl, self.pos_ctl, self.hgt_ctl),
                                         self._gains, strict=True):
                ctl.set_gains(blend(air, water, immersed))

        # the failsafes, on this tick's estimate and the last tick's rotor media
        c = self.commander
        wet = self.wet
        medium = media.of_rotors(wet)
        finite = math.isfinite(att.quat[0] + hgt.height_m + pos_ne[0] + pos_ne[1])
        for trip in self.failsafes.update(fs.Watch(
                imu.time_s, c.armed and not c.landed, st.in_water, hgt.height_m, medium,
                self._across, self.battery[0], self.gcs_silent_s,
                self.hor_est.refused_s(imu.time_s), finite, self.hgt_est.unfused_s)):
            c.failsafe(trip, st)

        # the mode's demand
        nav = c.update(st, ready)
        side = None if nav.height_m is None else media.WATER if nav.height_m < 0.0 else media.AIR
        self._across = None if side == medium else side  # rotors not all where it is going
        if not c.armed or nav is IDLE:
            return self._idle(hgt.height_m, c.armed)
        if self.yaw_sp_rad is None:
            self.yaw_sp_rad = yaw
        if nav.yaw_rad is not None:
            self.yaw_sp_rad = nav.yaw_rad
        else:
            self.yaw_sp_rad = math.remainder(self.yaw_sp_rad + nav.yaw_rate_rad_s * dt, math.tau)

        # the outer loops, at POS_LOOP_HZ: horizontal and vertical acceleration demands
        if imu.time_s >= self._pos_due:
            pdt = dt if self._pos_last is None else imu.time_s - self._pos_last
            self._pos_last = imu.time_s
            self._pos_due = imu.time_s + 1.0 / v["POS_LOOP_HZ"] - 1e-6
            self._acc = self._outer(pdt, nav, pos_valid, pos_ne, vel_ne, hgt,
                                    self.hor_est.velocity_fresh(imu.time_s))
        a_n, a_e, a_up = self._acc

        # attitude: the horizontal mode's pitch (slewed), the pilot's tilt, or the tilt that
        # points the thrust along the demanded acceleration
        cruise_to = nav.cruise_pitch_rad if nav.cruise_pitch_rad is not None \
            and hgt.height_m < 0.0 else 0.0
        step = math.radians(v["CRUISE_ROT_DEG_S"]) * dt
        cp = self._cruise_pitch_rad
        self._cruise_pitch_rad = cp = min(cruise_to, cp + step) if cruise_to > cp \
            else max(cruise_to, cp - step)
        if cp > 0.0:
            # horizontal mode: nose down so the thrust points along the track; the thrust's
            # vertical part (cos pitch) holds the depth, the rest drives it forward
            q_sp = quat_from_euler(0.0, -cp, self.yaw_sp_rad)
            self.pos_ctl.reset()  # its output is not flown: no winding up meanwhile
        elif nav.tilt_rp_rad is not None:
            q_sp = quat_from_euler(nav.tilt_rp_rad[0], nav.tilt_rp_rad[1], self.yaw_sp_rad)
        else:
            q_sp = tilt_quat(self.yaw_sp_rad, (a_n, a_e, -v["g_air_m_s2"] - a_up),
                             math.radians(v["TILT_MAX_DEG"]))
        if imu.time_s >= self._att_due:  # the attitude loop, at ATT_LOOP_HZ
            self._att_due = imu.time_s + 1.0 / v["ATT_LOOP_HZ"] - 1e-6
            self._rate_sp = self.att_ctl.rate_setpoint(att.quat, q_sp)
        rp = self._sat.roll_pitch  # the rate loop, every frame
        torque = self.att_ctl.rate_torque(dt, att.rate_frd_rad_s, self._rate_sp,
                                          hold=(rp, rp, self._sat.yaw))

        # per-rotor medium from the estimated pose, confirmed by each rotor's load (a rotor
        # whose load says water is treated as wet whatever the pose says), and the cut
        _, _, _, _, _, _, r20, r21, r22 = rotation(*att.quat)
        depth = tuple(-hgt.height_m + r20 * g.x_m + r21 * g.y_m + r22 * g.z_m for g in self.geom)
        n = len(self.geom)
        by_load = self.load_medium.latest.wet or (None,) * n
        wet = [d > 0.0 or lw is True for d, lw in zip(depth, by_load, strict=True)]
        self.wet = wet
        rho = [v["rho_water_kg_m3"] if w else v["rho_air_kg_m3"] for w in wet]
        cut = self.cut.update(imu.time_s, depth, [-hgt.climb_m_s] * n)
        w_max = [(v["omega_max_water_rad_s"] if w else v["omega_max_air_rad_s"]) * s
                 for w, s in zip(wet, cut.scale, strict=True)]

        # collective thrust: weight less buoyancy, plus the demanded acceleration, along the tilt
        g = v["g_air_m_s2"]
        weight = v["mass_kg"] * (g - immersed * (g - v["g_water_m_s2"]))
        if nav.thrust_frac is not None:
            thrust = 2.0 * max(0.0, min(1.0, nav.thrust_frac)) * weight / max(0.3, r22)
        else:
            thrust = (weight + v["mass_kg"] * a_up) / max(0.3, r22)
        self._thrust_clipped = thrust < 0.0  # rotors only push: less than none is not possible
        thrust = max(0.0, thrust)
        if nav.land:  # touchdown: asked to sink at LAND_SPEED, yet not sinking
            touching = abs(hgt.climb_m_s) < 0.2 * v["LAND_SPEED_M_S"]
            self._touch_s = self._touch_s + dt if touching else 0.0
            if self._touch_s >= v["LAND_DETECT_S"]:
                self._touch_s = 0.0
                c.touchdown(st)
                return self._idle(hgt.height_m, False)
        else:
            self._touch_s = 0.0
        eff = effectiveness(self.geom, v["k_t_m4"], v["k_q_m5"], rho)
        out = allocate(eff, Wrench(thrust, *torque), self._w_min_sq, [w * w for w in w_max],
                       v["ALLOC_ITER"])
        self._sat = out.saturation
        total = sum(v["k_t_m4"] * r * w * w for r, w in zip(rho, out.omega_rad_s, strict=True))
        r00, r01, r02, r10, r11, r12, _, _, _ = rotation(*att.quat)
        self._thrust_ne_n = (-r02 * total, -r12 * total)
        wmax_air = v["omega_max_air_rad_s"]
        return TickOutput(tuple(w / wmax_air for w in out.omega_rad_s), True, hgt.height_m,
                          depth, cut.scale, out.saturation, c.mode.name)
