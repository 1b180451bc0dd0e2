"""One autopilot tick, top to bottom: sensors -> estimator -> setpoint -> attitude and rate
control -> per-rotor medium -> interface cut -> allocation -> rotor commands.

Pure: the tick takes the sensor frame (its time is the sim clock) and returns the commands.
The commander (arming, modes, missions) turns the estimate into a Nav demand; requests reach
it through `ap.commander`, between ticks. Every value comes from one parameter table
(`ap.params`); a set there is in force from the next tick on, the derived gains and limits
made again at once. A benchmark sets `ap.stage_timer` to be told each stage's wall seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from time import perf_counter
from typing import Any

from autopilot import failsafe as fs
from autopilot import paramtable, prearm
from autopilot.commander import IDLE, Commander
from autopilot.control.attitude import AttitudeController, AttitudeGains, tilt_quat
from autopilot.control.gains import GainSchedule
from autopilot.control.horizontal import HorizontalGains, PositionController
from autopilot.control.vertical import HeightController, VerticalGains
from autopilot.estimation.attitude import AttitudeFilter, AttitudeParams
from autopilot.estimation.extnav import ExtNav, ExtNavParams, SourceState, Verdict
from autopilot.estimation.gps_accel import GpsAccel
from autopilot.estimation.height import HeightFilter, HeightParams
from autopilot.estimation.horizontal import HorizontalFilter, HorizontalParams
from autopilot.estimation.medium import MediumParams, RotorLoadMedium
from autopilot.estimation.surface import SurfaceOffset, SurfaceParams
from autopilot.messages import (
    AttitudeEstimate,
    EscTelemetry,
    GpsFix,
    HeightEstimate,
    ImuFrame,
    PositionAid,
    RangeAid,
    TruthState,
    VelocityAid,
)
from autopilot.mixing.allocation import Allocation, Allocator, Saturation, Wrench
from autopilot.mixing.effectiveness import Effectiveness, effectiveness
from autopilot.mixing.geometry import UP, geometry
from autopilot.modes.nav import VehicleState
from autopilot.outer import (
    horizontal_authority,
    net_weight_n,
    outer_loops,
    slew_tilt,
    thrust_direction,
)
from autopilot.paramtable import ParamTable
from autopilot.transition import CutParams, InterfaceCut
from hauv import media
from hauv.frames import euler_321, quat_from_euler, rotation

StageTimer = Callable[[str, float], None]  # (stage, wall seconds spent in it this tick)
ScheduleTrace = Callable[[int, str], None]  # (frame, group): a slow group ran in that frame
AllocateStage = Callable[[Wrench, list[float], list[float]], Allocation]


def load_values(overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The declared values as a plain dict: vehicle, site (declination) and the autopilot's
    (autopilot.paramtable.load makes the table itself)."""
    return dict(paramtable.load(overrides).values)


@dataclass(frozen=True, slots=True)
class TickOutput:
    """Rotor commands (fractions of each rotor's full scale, motor order) and what the tick
    saw."""

    commands: tuple[float, ...]
    armed: bool
    height_m: float
    rotor_depth_m: tuple[float, ...]
    cut_scale: tuple[float, ...]
    saturation: Saturation
    mode: str = ""


class Autopilot:
    """The tick and the state it carries between ticks."""

    def __init__(self, params: ParamTable | Mapping[str, Any],
                 ground_truth: bool = False) -> None:
        self.params = paramtable.as_table(params)
        self.v = self.params.values
        self.ground_truth = ground_truth  # fly on the sim's truth: for debugging only
        # told after each tick the wall s of "estimator", "allocation", "modes and control"
        self.stage_timer: StageTimer | None = None
        # told (frame, group) each time a slow group runs (the autopilot's and the links')
        self.trace: ScheduleTrace | None = None
        self.frame = 0  # sensor frames ticked on since start (a resent frame counts once)
        self.geom = geometry(self.params.vehicle, self.v)  # the vehicle's rotors, motor order
        g = self.geom  # per-rotor constants as plain-float tuples, for the hot path
        self._w_air = tuple(r.omega_max_air_rad_s for r in g)
        self._w_water = tuple(r.omega_max_water_rad_s for r in g)
        self._full_scale = tuple(r.full_scale_rad_s for r in g)
        self._k_t = tuple(r.k_t_m4 for r in g)
        self._axes = None if all(r.axis_frd == UP for r in g) else tuple(
            tuple(r.k_t_m4 * a for a in r.axis_frd) for r in g)  # None: every rotor pushes up
        self._boot(Commander(self.params, self.sensor_failures))
        self.params.subscribe(self._take_params)

    def _boot(self, commander: Commander) -> None:
        """Everything a boot starts afresh: estimators, controllers, the cut, failsafes."""
        v, n = self.v, len(self.geom)
        self.commander = commander
        self._truth: TruthState | None = None
        self.att_est = AttitudeFilter(AttitudeParams.from_values(v))
        self.gps_accel = GpsAccel()
        self.hgt_est = HeightFilter(HeightParams.from_values(v))
        self.hor_est = HorizontalFilter(HorizontalParams.from_values(v),
                                        (v["home_lat_deg"], v["home_lon_deg"]))
        self.load_medium = RotorLoadMedium(MediumParams.from_values(v, self.geom))
        self.surface = SurfaceOffset(SurfaceParams.from_values(v))
        self.extnav = ExtNav(ExtNavParams.from_values(v))
        self.cut = InterfaceCut(CutParams.from_values(v), n, [g.upper for g in self.geom])
        self._tuned: tuple[tuple[Any, Callable[[Mapping[str, Any]], Any]], ...] = (
            (self.att_est, AttitudeParams.from_values), (self.hgt_est, HeightParams.from_values),
            (self.hor_est, HorizontalParams.from_values),
            (self.load_medium, lambda values: MediumParams.from_values(values, self.geom)),
            (self.surface, SurfaceParams.from_values), (self.extnav, ExtNavParams.from_values),
            (self.cut, CutParams.from_values))  # each takes .p = build(v) on a set
        self.att_ctl = AttitudeController(AttitudeGains.from_values(v))
        self.pos_ctl = PositionController(HorizontalGains.from_values(v))
        self.hgt_ctl = HeightController(VerticalGains.from_values(v))
        self.gains = GainSchedule(v, ((self.att_ctl, AttitudeGains), (self.pos_ctl,
                                  HorizontalGains), (self.hgt_ctl, VerticalGains)))
        self._w_min_sq = [v["ALLOC_OMEGA_MIN"] ** 2] * n
        self._effectiveness: dict[tuple[float, ...], Effectiveness] = {}  # by rotor densities
        self.allocator = Allocator()  # warm-started from its last frame's answer
        self.failsafes = fs.Failsafes(v)
        self.gcs_silent_s: float | None = None  # wall s since a GCS heartbeat (the GCS link)
        self._rest()
        self._acc = (0.0, 0.0, 0.0)  # the outer loops' last demand: N, E, up (m/s^2)
        self._rate_sp = (0.0, 0.0, 0.0)  # the attitude loop's last demand (rad/s, FRD)
        self.last_imu: ImuFrame | None = None
        self._across: str | None = None  # the last demand was across the surface, to ...
        self.state: VehicleState | None = None  # the last tick's, for telemetry
        self.attitude: AttitudeEstimate | None = None
        self.wet: list[bool] = [False] * n  # each rotor's medium as estimated
        self._probe_until = [-math.inf] * n  # back from the cut: held to water speed until
        self._cut_air_side = [False] * n  # it entered its cut zone from the air, sinking
        self.last_fix: GpsFix | None = None
        self.gps_dropped = 0  # fixes stamped off the frames' clock
        self.battery = (math.nan, math.nan)  # bus voltage (V) and current (A) from the ESCs
        self._touch_s = 0.0
        self._gps_since: float | None = None
        self._last_t: float | None = None
        self._thrust_clipped = False
        self._last_out: TickOutput | None = None

    def restart(self, why: str = "Sim restarted") -> None:
        """A new simulation (its clock went back) or a ground station's reboot: start over
        from boot, disarmed, with a new commander that keeps only the mission, the listeners
        and the parameter table (what a reboot reads back from the state dir)."""
        old = self.commander
        self._boot(Commander(self.params, self.sensor_failures, old.mission, old.listeners))
        self.commander.say(f"{why}: booting again, disarmed")

    def _take_params(self, _name: str) -> None:
        """A value was set: the gains (blended again on the next tick), the estimators' and
        the cut's parameters and the rotor speed floor are made again from the table."""
        v = self.v
        self.gains.retune(v)
        for part, build in self._tuned:
            part.p = build(v)
        self._w_min_sq = [v["ALLOC_OMEGA_MIN"] ** 2] * len(self.geom)
        self._effectiveness.clear()

    def sensor_failures(self) -> list[str]:
        """The pre-arm sensor checks on the last tick's frame, fix, estimate and battery."""
        st = self.state
        return prearm.sensor_failures(prearm.SensorSnapshot(
            self.last_imu, self.last_fix, self.att_est.ready and self.hgt_est.ready,
            st is not None and st.in_water, st is not None and st.pos_valid,
            frozenset(self.failsafes.active), self.battery[0], self.hgt_est.p.plausible_hpa,
            self.v["BATT_ARM_V"]))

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

    def external_nav(self, aid: VelocityAid | PositionAid | RangeAid) -> Verdict:
        """Take an external navigation aid (a DVL, an acoustic fix, a companion's odometry;
        autopilot.link.extnav decodes the messages): gated and, while GPS is not fresh, fused
        (autopilot.estimation.extnav). It arrives between ticks; its time is on the sim clock."""
        last = self._last_t
        if last is None:
            return self.extnav.refuse(aid.source, "no sensor frame yet")
        return self.extnav.take(aid, last, self.hor_est, self.hor_est.velocity_fresh(last))

    @property
    def nav_sources(self) -> tuple[SourceState, ...]:
        """Every external navigation source heard: in use since when, or dropped."""
        return self.extnav.states(self._last_t or 0.0)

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
        self.frame += 1
        self.last_imu = imu
        timer = self.stage_timer
        if timer is None:
            estimate = self._estimate(imu, dt)
            out = self._control(imu, dt, *estimate, self._allocate)
        else:
            out = self._timed_tick(imu, dt, timer)
        self._last_out = out
        return out

    def _timed_tick(self, imu: ImuFrame, dt: float, timer: StageTimer) -> TickOutput:
        """The tick, telling timer the wall seconds of its three stages."""
        spent = [0.0]

        def timed(wrench: Wrench, rho: list[float], w_max: list[float]) -> Allocation:
            t = perf_counter()
            out = self._allocate(wrench, rho, w_max)
            spent[0] += perf_counter() - t
            return out
        t0 = perf_counter()
        est = self._estimate(imu, dt)
        t1 = perf_counter()
        out = self._control(imu, dt, *est, timed)
        t2 = perf_counter()
        timer("estimator", t1 - t0)
        timer("allocation", spent[0])
        timer("modes and control", t2 - t1 - spent[0])
        return out

    def _estimate(self, imu: ImuFrame, dt: float
                  ) -> tuple[AttitudeEstimate, HeightEstimate, VehicleState, bool]:
        """The attitude, height and horizontal filters: this tick's estimate, and whether the
        estimator is ready."""
        att = self.att_est.update(dt, imu.gyro_frd_rad_s, imu.accel_frd_m_s2, imu.mag_frd_gauss,
                                  self.gps_accel.at(imu.time_s),
                                  self.hor_est.velocity_innovation(imu.time_s))
        hgt = self.hgt_est.update(dt, att.quat, imu.accel_frd_m_s2, imu.abs_pressure_hpa)
        self.hor_est.predict(dt, att.quat, imu.accel_frd_m_s2)
        last = self.hor_est.last_fix_s
        age = math.inf if last is None else imu.time_s - last
        # under water and without GPS: dead reckoning leans on the vehicle model
        self.hor_est.model(dt, self._thrust_ne_n, hgt.height_m < 0.0 and age >= 1.0,
                           hgt.climb_m_s)
        ext = self.extnav
        ext.record(imu.time_s, self.hor_est, rotation(*att.quat), att.rate_frd_rad_s)
        for text in ext.poll(imu.time_s):
            self.commander.say(text)
        fixed = age if ext.last_pos_s is None else min(age, imu.time_s - ext.last_pos_s)
        pos_ne, vel_ne = tuple(self.hor_est.pos_ne_m), tuple(self.hor_est.vel_ne_m_s)
        # a position fix (GPS, or an external one) within 1 s, or dead reckoning from one
        pos_valid = fixed < 1.0 or (hgt.height_m < 0.0 and fixed < self.v["DR_MAX_S"])
        if age >= 1.0:
            self._gps_since = None
        elif self._gps_since is None:
            self._gps_since = imu.time_s
        gps_s = 0.0 if self._gps_since is None else imu.time_s - self._gps_since
        ready = self.att_est.ready and self.hgt_est.ready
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
                          pos_valid, gps_s, ext.floor(imu.time_s))
        self.state, self.attitude = st, att
        return att, hgt, st, ready

    def _rest(self) -> None:
        """The controllers and what the loops keep between ticks, as on the ground."""
        self.att_ctl.reset()
        self.pos_ctl.reset()
        self.hgt_ctl.reset()
        self.yaw_sp_rad: float | None = None
        self._cruise_pitch_rad = 0.0  # the horizontal mode's pitch, slewed to its target
        self._sat = Saturation()
        self._thrust_ne_n = (0.0, 0.0)  # last tick's horizontal thrust, for dead reckoning
        self._pos_due = self._att_due = -math.inf  # when the outer loops run next (sim s)
        self._pos_last: float | None = None
        self._tan = (0.0, 0.0)  # the tilt it asked for: tangent N, E (under water: slewed)
        self._authority = (self.v["g_air_m_s2"], math.radians(self.v["TILT_MAX_DEG"]), 1.0)

    def _idle(self, height_m: float, armed: bool) -> TickOutput:
        """Rotors stopped (disarmed, or armed on the ground), the loops at rest."""
        self._rest()
        n = len(self.geom)
        return TickOutput((0.0,) * n, armed, height_m, (0.0,) * n, (1.0,) * n, Saturation(),
                          self.commander.mode.name)

    def _media(self, dt: float, rot: tuple[float, ...], hgt: HeightEstimate
               ) -> tuple[tuple[float, ...], list[bool]]:
        """Each rotor hub's estimated depth under the local surface (m, > 0 under water) and
        whether it is wet, from the attitude's rotation matrix (body to NED, row-major), the
        height and the surface's offset the loads tell (estimation.surface), advanced by dt:
        by the pose, or by its load (a rotor whose load says water is wet whatever the pose
        says)."""
        _, _, _, _, _, _, r20, r21, r22 = rot
        raw = [-hgt.height_m + r20 * g.x_m + r21 * g.y_m + r22 * g.z_m for g in self.geom]
        load = self.load_medium.latest
        n = len(self.geom)
        off = self.surface.update(dt, raw, load.steady or (None,) * n)
        depth = tuple(d + off for d in raw)
        by_load = load.wet or (None,) * n
        return depth, [d > 0.0 or lw is True for d, lw in zip(depth, by_load, strict=True)]

    def _probe_media(self, t: float, depth: tuple[float, ...], in_zone: tuple[bool, ...],
                     sinking: bool, w_max: list[float]) -> None:
        """A rotor the cut took in the air, sinking towards the water, that comes back out of its
        zone on the air side turns at no more than the water's speed for EST_PROBE_S (unless
        its load says air first, or the pose puts it under water): stopped, it could not feel
        the water, and the surface its depth counts from is an estimate (a crest it cannot see
        may have come over it); in the water its load says so within two ESC reports, and it
        is then wet. A rotor that came up out of the water knows where it left it. sinking:
        the vehicle's climb is downwards now. w_max: the speed bounds (rad/s) at time t (s),
        capped in place."""
        until, air_side = self._probe_until, self._cut_air_side
        verdict = self.load_medium.latest.wet or (None,) * len(until)
        probe_s = self.v["EST_PROBE_S"]
        for i, (d, z, lw, cap) in enumerate(zip(depth, in_zone, verdict, self._w_water,
                                                strict=True)):
            if z:
                if until[i] != math.inf:  # it enters its zone: from the air, going down?
                    air_side[i] = d <= 0.0 and sinking
                    until[i] = math.inf
                continue
            if until[i] == math.inf:  # it has just left its zone
                until[i] = t + probe_s if air_side[i] and d <= 0.0 else -math.inf
            if lw is False or d > 0.0:
                until[i] = -math.inf
            if t < until[i] and w_max[i] > cap:
                w_max[i] = cap

    def _allocate(self, wrench: Wrench, rho: list[float], w_max: list[float]) -> Allocation:
        """Rotor speeds for the wrench: each rotor's effectiveness in its medium (rho, kg/m^3),
        then the allocation within the speed bounds (w_max, rad/s)."""
        key = tuple(rho)
        eff = self._effectiveness.get(key)
        if eff is None:  # one per set of media met (2^n at most), made again on a set
            eff = self._effectiveness[key] = effectiveness(self.geom, rho)
        return self.allocator.allocate(eff, wrench, self._w_min_sq, [w * w for w in w_max],
                                       self.v["ALLOC_ITER"])

    def _control(self, imu: ImuFrame, dt: float, att: AttitudeEstimate, hgt: HeightEstimate,
                 st: VehicleState, ready: bool, allocator: AllocateStage) -> TickOutput:
        """Modes and control on the estimate: failsafes, the mode's demand, the outer, attitude
        and rate loops, each rotor's medium and cut, and the collective; allocator turns the
        wrench into rotor speeds."""
        v = self.v

        # gains for the medium: air and water sets blended by the hull column's immersion
        top, bottom = v["hull_column_top_m"], v["hull_column_bottom_m"]
        immersed = min(1.0, max(0.0, (bottom - hgt.height_m) / (bottom - top)))
        self.gains.update(immersed)

        # the failsafes, on this tick's estimate and the last tick's rotor media
        c = self.commander
        wet = self.wet
        medium = media.of_rotors(wet)
        finite = math.isfinite(att.quat[0] + hgt.height_m + st.pos_ne_m[0] + st.pos_ne_m[1])
        for trip in self.failsafes.update(fs.Watch(
                imu.time_s, c.armed and not c.landed, st.in_water, hgt.height_m, medium,
                self._across, self.battery[0], self.gcs_silent_s,
                self.hor_est.refused_s(imu.time_s), finite, self.hgt_est.unfused_s,
                tuple(wet))):
            c.failsafe(trip, st)

        # the mode's demand
        nav = c.update(st, ready)
        side = None if nav.height_m is None else media.WATER if nav.height_m < 0.0 else media.AIR
        self._across = None if side == medium else side  # rotors not all where it is going
        if not c.armed or nav is IDLE:
            self.wet = self._media(dt, rotation(*att.quat), hgt)[1]  # stopped: the pose tells
            return self._idle(hgt.height_m, c.armed)
        if self.yaw_sp_rad is None:
            self.yaw_sp_rad = st.yaw_rad
        if nav.yaw_rad is not None:
            self.yaw_sp_rad = nav.yaw_rad
        else:
            self.yaw_sp_rad = math.remainder(self.yaw_sp_rad + nav.yaw_rate_rad_s * dt, math.tau)

        # the outer loops, at POS_LOOP_HZ: horizontal and vertical acceleration demands
        if imu.time_s >= self._pos_due:
            pdt = dt if self._pos_last is None else imu.time_s - self._pos_last
            self._pos_last = imu.time_s
            self._pos_due = imu.time_s + 1.0 / v["POS_LOOP_HZ"] - 1e-6
            g_h, tilt_max, m_h = horizontal_authority(v, immersed)
            self._authority = (g_h, tilt_max, v["mass_kg"] / m_h)
            a_n, a_e, a_up = outer_loops(self.pos_ctl, self.hgt_ctl, pdt, nav, st,
                                         self.hor_est.velocity_fresh(imu.time_s), self._sat,
                                         self._thrust_clipped, g_h * math.tan(tilt_max))
            tan = (a_n / g_h, a_e / g_h)
            if immersed > 0.0:
                tan = slew_tilt(self._tan, tan, math.radians(v["CRUISE_ROT_DEG_S"]), pdt)
            self._tan = tan
            self._acc = (tan[0] * g_h, tan[1] * g_h, a_up)
        a_n, a_e, a_up = self._acc
        g_h, tilt_max, m_ratio = self._authority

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
            q_sp = tilt_quat(self.yaw_sp_rad, thrust_direction(a_n, a_e, a_up, g_h, m_ratio,
                                                               immersed), tilt_max)
        if imu.time_s >= self._att_due:  # the attitude loop, at ATT_LOOP_HZ
            self._att_due = imu.time_s + 1.0 / v["ATT_LOOP_HZ"] - 1e-6
            self._rate_sp = self.att_ctl.rate_setpoint(att.quat, q_sp)
        rp = self._sat.roll_pitch  # the rate loop, every frame
        torque = self.att_ctl.rate_torque(dt, att.rate_frd_rad_s, self._rate_sp,
                                          hold=(rp, rp, self._sat.yaw))

        # per-rotor medium from the estimated pose, confirmed by each rotor's load, and the cut
        rot = rotation(*att.quat)
        depth, wet = self._media(dt, rot, hgt)
        n = len(self.geom)
        r22 = rot[8]
        self.wet = wet
        rho = [v["rho_water_kg_m3"] if w else v["rho_air_kg_m3"] for w in wet]
        cut = self.cut.update(imu.time_s, depth, [-hgt.climb_m_s] * n)
        w_max = [(ww if w else wa) * s for w, s, wa, ww in zip(wet, cut.scale, self._w_air,
                                                             self._w_water, strict=True)]
        self._probe_media(imu.time_s, depth, cut.in_zone, hgt.climb_m_s < 0.0, w_max)

        # collective thrust: weight less buoyancy, plus the demanded acceleration, along the tilt
        weight = net_weight_n(v, immersed)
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

        # the rotor speeds, and the horizontal thrust they make (for dead reckoning)
        out = allocator(Wrench(thrust, *torque), rho, w_max)
        self._sat = out.saturation
        r00, r01, r02, r10, r11, r12, _, _, _ = rot
        if self._axes is None:  # every rotor pushes along body up
            total = sum(k * r * w * w for k, r, w in zip(self._k_t, rho, out.omega_rad_s,
                                                         strict=True))
            self._thrust_ne_n = (-r02 * total, -r12 * total)
        else:  # the rotors' force in body axes, turned to north and east
            rw2 = [r * w * w for r, w in zip(rho, out.omega_rad_s, strict=True)]
            fx = sum(a[0] * q for a, q in zip(self._axes, rw2, strict=True))
            fy = sum(a[1] * q for a, q in zip(self._axes, rw2, strict=True))
            fz = sum(a[2] * q for a, q in zip(self._axes, rw2, strict=True))
            self._thrust_ne_n = (r00 * fx + r01 * fy + r02 * fz, r10 * fx + r11 * fy + r12 * fz)
        return TickOutput(tuple(w / f for w, f in zip(out.omega_rad_s, self._full_scale,
                                                        strict=True)),
                          True, hgt.height_m, depth, cut.scale, out.saturation, c.mode.name)
