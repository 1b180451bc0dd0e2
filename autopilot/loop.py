"""One autopilot tick, top to bottom: sensors -> estimator -> setpoint -> attitude and rate
control -> per-rotor medium -> interface cut -> allocation -> rotor commands.

Pure: the tick takes the sensor frame (its time is the sim clock) and returns the commands.
Not everything runs in every frame (autopilot.schedule): the attitude and height filters, the
rate loop, the rotors' media, the cut and the allocation do; the attitude loop every
ATT_LOOP_HZ frame; the slow groups (the horizontal estimator's slow part, the commander, the
outer loops) each on its own odd frames, and between their runs the loops fly on what they
made last, each run taking the sim time since its last as its dt. The commander (arming,
modes, missions, failsafes) turns the estimate into a Nav demand; requests reach it through
`ap.commander`, between ticks. Every value comes from one parameter table (`ap.params`); a
set there is in force from the next tick on, the derived gains and limits made again at once
(a set of a rate the schedule cannot keep is refused with the reason). A
benchmark sets `ap.stage_timer` to be told each stage's wall seconds, and `ap.trace` to be
told each slow group's frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from operator import truediv
from time import perf_counter
from typing import Any

from autopilot import failsafe as fs
from autopilot import paramtable, prearm
from autopilot import schedule as sch
from autopilot.commander import IDLE, Commander
from autopilot.control.attitude import AttitudeController, AttitudeGains, tilt_quat
from autopilot.control.gains import GainSchedule
from autopilot.control.horizontal import HorizontalGains, PositionController
from autopilot.control.vertical import HeightController, VerticalGains
from autopilot.estimation.attitude import AttitudeParams
from autopilot.estimation.extnav import ExtNavParams, SourceState, Verdict
from autopilot.estimation.height import HeightParams
from autopilot.estimation.horizontal import HorizontalParams
from autopilot.estimation.medium import MediumParams
from autopilot.estimation.state import Rotation, StateEstimator
from autopilot.estimation.surface import SurfaceParams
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
from autopilot.mixing.allocation import MET, Allocation, Allocator, Saturation, Wrench
from autopilot.mixing.effectiveness import Effectiveness, effectiveness
from autopilot.mixing.geometry import geometry
from autopilot.modes.nav import Nav, VehicleState
from autopilot.outer import (
    horizontal_authority,
    net_weight_n,
    outer_loops,
    slew_tilt,
    thrust_direction,
)
from autopilot.paramtable import ParamTable
from autopilot.rotormedia import RotorMedia
from autopilot.transition import CutParams
from hauv import media
from hauv.frames import quat_from_euler

StageTimer = Callable[[str, float], None]  # (stage, wall seconds spent in it this tick)
ScheduleTrace = Callable[[int, str], None]  # (frame, group): a slow group ran in that frame
AllocateStage = Callable[[Wrench, list[float], list[float]], Allocation]


def load_values(overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The declared values as a plain dict: vehicle, site (declination) and the autopilot's
    (autopilot.paramtable.load makes the table itself)."""
    return dict(paramtable.load(overrides).values)


@dataclass(slots=True)
class TickOutput:
    """Rotor commands (fractions of each rotor's full scale, motor order) and what the tick
    saw; frame: the sensor frames ticked on since start, this one included. Read-only by
    convention (one a frame: not frozen, whose __init__ costs four times a plain one's)."""

    commands: tuple[float, ...]
    armed: bool
    height_m: float
    rotor_depth_m: tuple[float, ...]
    cut_scale: tuple[float, ...]
    saturation: Saturation
    mode: str = ""
    frame: int = 0


class Autopilot:
    """The tick and the state it carries between ticks."""

    def __init__(self, params: ParamTable | Mapping[str, Any],
                 ground_truth: bool = False) -> None:
        """ParamError (schedule.ScheduleError) if the declared rates cannot be scheduled."""
        self.params = paramtable.as_table(params)
        self.v = self.params.values
        self.ground_truth = ground_truth  # fly on the sim's truth: for debugging only
        # told after each tick the wall s of "estimator", "allocation", "modes and control"
        self.stage_timer: StageTimer | None = None
        # told (frame, group) each time a slow group runs (the autopilot's and the links')
        self.trace: ScheduleTrace | None = None
        self.frame = 0  # sensor frames ticked on since start (a resent frame counts once)
        self.schedule = sch.make(self.v)
        self._slots = self.schedule.slots
        self._rates = {n: self.v[n] for n in sch.NAMES}  # the rates the schedule is of
        self.geom = geometry(self.params.vehicle, self.v)  # the vehicle's rotors, motor order
        g = self.geom  # per-rotor constants as plain-float tuples, for the hot path
        self._full_scale = tuple(r.full_scale_rad_s for r in g)
        n = len(g)
        self._idle_out = ((0.0,) * n, (1.0,) * n)  # a stopped frame's commands, cut scales
        self._boot(Commander(self.params, self.sensor_failures))
        self.params.add_check(self._schedulable)
        self.params.subscribe(self._take_params)

    def _boot(self, commander: Commander) -> None:
        """Everything a boot starts afresh: estimators, controllers, the cut, failsafes."""
        v, n = self.v, len(self.geom)
        self.commander = commander
        self._truth: TruthState | None = None
        self.est = est = StateEstimator(v)
        self.att_est, self.hgt_est, self.hor_est = est.att, est.hgt, est.hor
        self.gps_accel, self.extnav = est.gps_accel, est.extnav
        self.rotors = RotorMedia(v, self.geom)
        self.load_medium, self.surface, self.cut = (self.rotors.load, self.rotors.surface,
                                                    self.rotors.cut)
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
        self._effectiveness: dict[tuple[float, ...], Effectiveness] = {}  # by rotor densities
        self.allocator = Allocator()  # warm-started from its last frame's answer
        self.failsafes = fs.Failsafes(v)
        self.gcs_silent_s: float | None = None  # wall s since a GCS heartbeat (the GCS link)
        self._constants()
        self._nav: Nav = IDLE  # the commander's last demand, flown until its next run
        self._resting = False
        self._rest()
        self.last_imu: ImuFrame | None = None
        self.state: VehicleState | None = None  # the last tick's, for telemetry
        self.attitude: AttitudeEstimate | None = None
        self.wet: list[bool] = [False] * n  # each rotor's medium as estimated
        self.last_fix: GpsFix | None = None
        self.gps_dropped = 0  # fixes stamped off the frames' clock
        self.battery = (math.nan, math.nan)  # bus voltage (V) and current (A) from the ESCs
        self._touch_s = 0.0
        self._last_t: float | None = None
        self._thrust_clipped = False
        self._last_out: TickOutput | None = None

    def _constants(self) -> None:
        """What the frame reads of the table, as plain floats (made again on a set)."""
        v = self.v
        self._w_min_sq = [v["ALLOC_OMEGA_MIN"] ** 2] * len(self.geom)
        self._hull = (v["hull_column_top_m"], v["hull_column_bottom_m"])
        self._mass_kg = v["mass_kg"]
        self._land = (0.2 * v["LAND_SPEED_M_S"], v["LAND_DETECT_S"])
        self._cruise_rot_rad_s = math.radians(v["CRUISE_ROT_DEG_S"])
        self._weight = (math.nan, 0.0)  # (immersion, weight less buoyancy there, N)
        self.rotors.retune(v)

    def restart(self, why: str = "Sim restarted") -> None:
        """A new simulation (its clock went back) or a ground station's reboot: start over
        from boot, disarmed, with a new commander that keeps only the mission, the listeners
        and the parameter table (what a reboot reads back from the state dir)."""
        old = self.commander
        self._boot(Commander(self.params, self.sensor_failures, old.mission, old.listeners))
        self.commander.say(f"{why}: booting again, disarmed")

    def _schedulable(self, name: str, values: Mapping[str, Any]) -> str | None:
        """Why a set of a rate cannot be taken (the schedule cannot keep it), or None."""
        if name not in sch.NAMES:
            return None
        why = sch.check(values)
        if why is None:
            return None
        fits = sch.suggest(values, name)
        return (f"{why}; {name} stays {self.v[name]:g}"
                + (f" ({' or '.join(f'{x:g}' for x in fits)} would fit)" if fits else ""))

    def _take_params(self, name: str) -> None:
        """A value was set: the gains (blended again on the next tick), the estimators' and
        the cut's parameters, the schedule and the constants the frame reads are made again
        from the table (a rate the schedule cannot keep was refused: _schedulable)."""
        v = self.v
        if name in sch.NAMES and v[name] != self._rates[name]:
            self.schedule = sch.make(v)
            self._slots = self.schedule.slots
            self._rates = {n: v[n] for n in sch.NAMES}
        self.gains.retune(v)
        for part, build in self._tuned:
            part.p = build(v)
        self._constants()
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
        slots = self._slots
        group, att_due = slots[self.frame % len(slots)]  # schedule.at, without the call
        timer = self.stage_timer
        if timer is None:
            estimate = self._estimate(imu, dt, group)
            out = self._control(imu, dt, *estimate, group, att_due, self._allocate)
        else:
            out = self._timed_tick(imu, dt, group, att_due, timer)
        self._last_out = out
        return out

    def _timed_tick(self, imu: ImuFrame, dt: float, group: str | None, att_due: bool,
                    timer: StageTimer) -> TickOutput:
        """The tick, telling timer the wall seconds of its three stages."""
        spent = [0.0]

        def timed(wrench: Wrench, rho: list[float], w_max: list[float]) -> Allocation:
            t = perf_counter()
            out = self._allocate(wrench, rho, w_max)
            spent[0] += perf_counter() - t
            return out
        t0 = perf_counter()
        est = self._estimate(imu, dt, group)
        t1 = perf_counter()
        out = self._control(imu, dt, *est, group, att_due, timed)
        t2 = perf_counter()
        timer("estimator", t1 - t0)
        timer("allocation", spent[0])
        timer("modes and control", t2 - t1 - spent[0])
        return out

    def _estimate(self, imu: ImuFrame, dt: float, group: str | None
                  ) -> tuple[AttitudeEstimate, HeightEstimate, Rotation, VehicleState, bool]:
        """This frame's estimate (autopilot.estimation.state), its rotation, and whether the
        estimator is ready; in the estimator's frames its slow part too."""
        est, t = self.est, imu.time_s
        att, hgt, rot = est.update(imu, dt)
        if group == sch.ESTIMATOR:
            if self.trace is not None:
                self.trace(self.frame, group)
            for text in est.slow(t, dt, hgt, rot, att.rate_frd_rad_s, self._thrust_ne_n()):
                self.commander.say(text)
        truth = self._truth if self.ground_truth else None
        st, att, hgt, rot, ready = est.state(t, att, hgt, rot, truth)
        if self.ground_truth and truth is None:
            ready = False
        self.state, self.attitude = st, att
        return att, hgt, rot, st, ready

    def _thrust_ne_n(self) -> tuple[float, float]:
        """The horizontal thrust (N, north and east) of the last frame's rotor speeds, for
        dead reckoning; none while stopped."""
        spent = self._spent
        return (0.0, 0.0) if spent is None else self.rotors.thrust_ne_n(*spent)

    def _rest(self) -> None:
        """The controllers and what the loops keep between ticks, as on the ground."""
        if self._resting:
            return
        self._resting = True
        self.att_ctl.reset()
        self.pos_ctl.reset()
        self.hgt_ctl.reset()
        self.yaw_sp_rad: float | None = None
        self._cruise_pitch_rad = 0.0  # the horizontal mode's pitch, slewed to its target
        self._sat = MET
        self._spent: tuple[list[float], tuple[float, ...], Rotation] | None = None  # the
        # last frame's rotor densities, speeds and rotation: its horizontal thrust
        self._pos_last: float | None = None  # when the outer loops last ran (sim s)
        self._att_last: float | None = None  # ... and the attitude loop
        self._acc = (0.0, 0.0, 0.0)  # the outer loops' last demand: N, E, up (m/s^2)
        self._rate_sp = (0.0, 0.0, 0.0)  # the attitude loop's last demand (rad/s, FRD)
        self._tan = (0.0, 0.0)  # the tilt it asked for: tangent N, E (under water: slewed)
        self._authority = (self.v["g_air_m_s2"], math.radians(self.v["TILT_MAX_DEG"]), 1.0)

    def _idle(self, height_m: float, armed: bool) -> TickOutput:
        """Rotors stopped (disarmed, or armed on the ground), the loops at rest."""
        self._rest()
        stopped, whole = self._idle_out
        return TickOutput(stopped, armed, height_m, stopped, whole, MET,
                          self.commander.mode.name, self.frame)

    def _allocate(self, wrench: Wrench, rho: list[float], w_max: list[float]) -> Allocation:
        """Rotor speeds for the wrench: each rotor's effectiveness in its medium (rho, kg/m^3),
        then the allocation within the speed bounds (w_max, rad/s)."""
        key = tuple(rho)
        eff = self._effectiveness.get(key)
        if eff is None:  # one per set of media met (2^n at most), made again on a set
            eff = self._effectiveness[key] = effectiveness(self.geom, rho)
        return self.allocator.allocate(eff, wrench, self._w_min_sq, [w * w for w in w_max],
                                       self.v["ALLOC_ITER"])

    def _command(self, t: float, att: AttitudeEstimate, hgt: HeightEstimate,
                 st: VehicleState, ready: bool) -> None:
        """The commander's group: the failsafes, on this frame's estimate, the last frame's
        rotor media and the last demand, then the mode's new demand."""
        c, wet, nav = self.commander, self.wet, self._nav
        medium = media.of_rotors(wet)
        side = None if nav.height_m is None else media.WATER if nav.height_m < 0.0 else media.AIR
        across = None if side == medium else side  # rotors not all where it is going
        finite = math.isfinite(att.quat[0] + hgt.height_m + st.pos_ne_m[0] + st.pos_ne_m[1])
        for trip in self.failsafes.update(fs.Watch(
                t, c.armed and not c.landed, st.in_water, hgt.height_m, medium, across,
                self.battery[0], self.gcs_silent_s, self.hor_est.refused_s(t), finite,
                self.hgt_est.unfused_s, tuple(wet))):
            c.failsafe(trip, st)
        self._nav = c.update(st, ready)

    def _outer(self, t: float, dt: float, nav: Nav, st: VehicleState, immersed: float) -> None:
        """The outer loops' group, over the sim time since they last ran: horizontal and
        vertical acceleration demands, and what a tilt buys at this immersion."""
        v = self.v
        pdt = dt if self._pos_last is None else t - self._pos_last
        self._pos_last = t
        g_h, tilt_max, m_h = horizontal_authority(v, immersed)
        self._authority = (g_h, tilt_max, self._mass_kg / m_h)
        a_n, a_e, a_up = outer_loops(self.pos_ctl, self.hgt_ctl, pdt, nav, st,
                                     self.hor_est.velocity_fresh(t), self._sat,
                                     self._thrust_clipped, g_h * math.tan(tilt_max))
        tan = (a_n / g_h, a_e / g_h)
        if immersed > 0.0:
            tan = slew_tilt(self._tan, tan, self._cruise_rot_rad_s, pdt)
        self._tan = tan
        self._acc = (tan[0] * g_h, tan[1] * g_h, a_up)

    def _attitude(self, t: float, dt: float, nav: Nav, att: AttitudeEstimate,
                  height_m: float, st: VehicleState, immersed: float) -> None:
        """The attitude loop, over the sim time since it last ran: the heading (the mode's, or
        turned at its rate), the horizontal mode's pitch (slewed), the pilot's tilt, or the
        tilt that points the thrust along the demanded acceleration; then the body rates
        towards it."""
        adt = dt if self._att_last is None else t - self._att_last
        self._att_last = t
        if self.yaw_sp_rad is None:
            self.yaw_sp_rad = st.yaw_rad
        if nav.yaw_rad is not None:
            self.yaw_sp_rad = nav.yaw_rad
        else:
            self.yaw_sp_rad = math.remainder(self.yaw_sp_rad + nav.yaw_rate_rad_s * adt,
                                             math.tau)
        cruise_to = nav.cruise_pitch_rad if nav.cruise_pitch_rad is not None \
            and height_m < 0.0 else 0.0
        step = self._cruise_rot_rad_s * adt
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
            a_n, a_e, a_up = self._acc
            g_h, tilt_max, m_ratio = self._authority
            q_sp = tilt_quat(self.yaw_sp_rad, thrust_direction(a_n, a_e, a_up, g_h, m_ratio,
                                                               immersed), tilt_max)
        self._rate_sp = self.att_ctl.rate_setpoint(att.quat, q_sp)

    def _control(self, imu: ImuFrame, dt: float, att: AttitudeEstimate, hgt: HeightEstimate,
                 rot: Rotation, st: VehicleState, ready: bool, group: str | None,
                 att_due: bool, allocator: AllocateStage) -> TickOutput:
        """Modes and control on the estimate: in their frames the commander (failsafes, the
        mode's demand), the outer loops and the attitude loop; every frame the rate loop, each
        rotor's medium and cut, and the collective; allocator turns the wrench into rotor
        speeds."""
        t = imu.time_s

        # gains for the medium: air and water sets blended by the hull column's immersion
        top, bottom = self._hull
        immersed = min(1.0, max(0.0, (bottom - hgt.height_m) / (bottom - top)))
        self.gains.update(immersed)

        if group == sch.COMMANDER:
            if self.trace is not None:
                self.trace(self.frame, group)
            self._command(t, att, hgt, st, ready)
        c, nav = self.commander, self._nav
        if not c.armed or c.landed or nav is IDLE:
            if not c.armed or c.landed:  # an arming (or a disarm and an arming between two
                self._nav = IDLE  # frames) waits for the commander's next demand
            self.wet = self.rotors.depth(dt, rot, hgt.height_m)[1]  # stopped: the pose tells
            return self._idle(hgt.height_m, c.armed)
        self._resting = False
        if group == sch.POSITION:
            if self.trace is not None:
                self.trace(self.frame, group)
            self._outer(t, dt, nav, st, immersed)
        if att_due:
            self._attitude(t, dt, nav, att, hgt.height_m, st, immersed)
        sat = self._sat  # the rate loop, every frame
        rp = sat.roll_pitch
        torque = self.att_ctl.rate_torque(dt, att.rate_frd_rad_s, self._rate_sp,
                                          hold=(rp, rp, sat.yaw))

        # per-rotor medium from the estimated pose, confirmed by each rotor's load, and the cut
        depth, wet = self.rotors.depth(dt, rot, hgt.height_m)
        self.wet = wet
        rho, w_max, scale = self.rotors.bounds(t, depth, wet, hgt.climb_m_s)

        # collective thrust: weight less buoyancy, plus the demanded acceleration, along the tilt
        if self._weight[0] != immersed:
            self._weight = (immersed, net_weight_n(self.v, immersed))
        weight = self._weight[1]
        r22 = rot[8]
        if nav.thrust_frac is not None:
            thrust = 2.0 * max(0.0, min(1.0, nav.thrust_frac)) * weight / max(0.3, r22)
        else:
            thrust = (weight + self._mass_kg * self._acc[2]) / max(0.3, r22)
        self._thrust_clipped = thrust < 0.0  # rotors only push: less than none is not possible
        thrust = max(0.0, thrust)
        if nav.land:  # touchdown: asked to sink at LAND_SPEED, yet not sinking
            slow, detect_s = self._land
            self._touch_s = self._touch_s + dt if abs(hgt.climb_m_s) < slow else 0.0
            if self._touch_s >= detect_s:
                self._touch_s = 0.0
                c.touchdown(st)
                self._nav = IDLE
                return self._idle(hgt.height_m, False)
        else:
            self._touch_s = 0.0

        # the rotor speeds, kept with the media and the pose for the horizontal thrust
        out = allocator(Wrench(thrust, *torque), rho, w_max)
        self._sat = out.saturation
        self._spent = (rho, out.omega_rad_s, rot)
        return TickOutput(tuple(map(truediv, out.omega_rad_s, self._full_scale)), True,
                          hgt.height_m, depth, scale, out.saturation, c.mode.name, self.frame)
