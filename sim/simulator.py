"""The simulator core: rigid body, motors, battery and sensors advanced one frame at a time.

Pure: no sockets, no clocks. `step(controls, armed)` applies one frame of actuator commands
(each a fraction of its rotor type's full scale, motor order of the vehicle's rotor table),
advances the sim time by
1/rate_hz in `substeps` physics steps, then samples the sensors once: `output` holds that
frame's FrameOutput until the next step. The server only packs it into the MAVLink HIL link.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from hauv.frames import EARTH_RADIUS_M
from sim.acoustic import AcousticParams, AcousticPositioner
from sim.battery import Battery
from sim.dvl import Dvl, DvlParams
from sim.dynamics import Effects, RigidBody, initial_state
from sim.floor import Floor
from sim.model import Config
from sim.motors import MotorBank, MotorParams
from sim.output import BatteryReport, EscReport, FrameOutput, GroundTruth, RotorReport
from sim.sea import PATCH_S, Sea, SeaParams
from sim.sensors import GpsSample, ImuSample, Sensors

__all__ = [
    "FrameOutput", "RotorReport", "Simulator", "decimation", "pad_start_ned_m", "place_start",
]


def pad_start_ned_m(cfg: Config) -> tuple[float, float, float]:
    """Where the vehicle stands on the pad: feet on the deck at home."""
    return (0.0, 0.0, -cfg.values["leg_foot_z_m"])


def place_start(cfg: Config, start_ned_m: tuple[float, float, float]
                ) -> tuple[float, float, float]:
    """A level start at rest, checked against the deck and the floor.

    A start over the pad whose feet would be in the deck stands on the deck instead (so
    `--start N,E,0` over the pad means "on the pad there"); one that puts any part of the vehicle
    inside the deck from below, or below the pool floor, raises ValueError.
    """
    m = cfg.model
    n, e, d = start_ned_m
    lowest = max(z for _, _, z in m.contact_pts_frd_m)
    floor = Floor.from_values(cfg.values)
    if any(d + z > floor.depth_m(n + x, e + y) for x, y, z in m.contact_pts_frd_m):
        raise ValueError(f"start depth {d:.2f} m puts the vehicle below the pool floor "
                         f"({floor.depth_m(n, e):g} m)")
    half, thick = m.pad_half_m, m.pad_thickness_m
    over_pad = [half > 0 and abs(n + x) <= half and abs(e + y) <= half
                for x, y, _ in m.contact_pts_frd_m]
    inside = [o and 0.0 < d + z < thick for o, (_, _, z) in zip(over_pad, m.contact_pts_frd_m)]
    if any(inside):
        highest = min(z for _, _, z in m.contact_pts_frd_m)
        if d + highest < thick / 2:  # mostly above the deck: stand on it
            return (n, e, -lowest)
        raise ValueError(f"start {n:g},{e:g} at depth {d:.2f} m is inside the launch pad "
                         f"(deck {thick:g} m thick, {2 * half:g} m square at home)")
    return (n, e, d)


def decimation(rate_hz: float, report_hz: float) -> int:
    """Frames between two reports at report_hz (a whole number, at least 1); 0: never."""
    return max(1, round(rate_hz / report_hz)) if report_hz > 0 else 0


class Simulator:
    """One vehicle in the world. Time starts at 0 and advances only through step().

    truth_rate_hz: ground-truth rate, rounded to a whole number of frames; 0 reports none.
    stage_timer, when set, is called with ("physics" | "sensors", wall seconds) every step.
    held: a hand holds the vehicle still where it is (the rigid body is not integrated; the
    motors, battery and sensors run: the IMU reads rest).
    """

    def __init__(self, cfg: Config, start_ned_m: tuple[float, float, float] | None = None,
                 seed: int = 0, rate_hz: float = 400.0, substeps: int = 1,
                 effects: Effects | None = None, yaw_rad: float = 0.0,
                 pitch_rad: float = 0.0, truth_rate_hz: float = 50.0) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0) or substeps < 1:
            raise ValueError("rate_hz must be finite and > 0, substeps >= 1")
        self.cfg = cfg
        self.model = cfg.model
        self.effects = effects or Effects()
        self.rate_hz = rate_hz
        self.substeps = substeps
        self.dt_s = 1.0 / rate_hz
        self.frame = 0
        self.time_s = 0.0
        rng = np.random.default_rng(seed)
        phases = (rng.uniform(0.0, 2.0 * math.pi, len(self.model.rotors))).tolist()
        start = (place_start(cfg, start_ned_m) if start_ned_m is not None
                 else pad_start_ned_m(cfg))
        self.body = RigidBody(self.model, self.effects, phases,
                              initial_state(start, yaw_rad=yaw_rad, pitch_rad=pitch_rad))
        self.floor = self.body.floor = Floor.from_values(cfg.values)
        self.sea = Sea(SeaParams.from_values(cfg.values), seed)
        self.body.crest_m = self.sea.crest_bound_m
        # above this height of the CG (m, NED d below it) nothing the sea moves can reach it
        self._sea_clear_d = -(self.model.reach_m + self.sea.crest_bound_m + 0.5)
        self._refresh_patch(self.time_s)
        self.motors = MotorBank([MotorParams.of(r.type, cfg.values) for r in self.model.rotors],
                                ideal=self.effects.ideal_motors)
        self.battery = Battery(cfg.values, cfg.battery_ocv_cell_v)
        gps_ant_d = start[2] + cfg.values["gps_antenna_z_m"]
        self.sensors = Sensors(cfg.values, self.model.rho_water_kg_m3, self.model.g_m_s2, rng,
                               gps_has_fix=gps_ant_d + self.surface_up_m() <= 0.0)
        self.accel_ned_m_s2 = (0.0, 0.0, 0.0)
        self._n = len(self.model.rotors)
        self._stopped = [0.0] * self._n
        self._load = [0.0] * self._n
        self._wet = [0.0] * len(self.model.rotors)
        self._full_scale = self.model.rotor_full_scale_rad_s
        self._one_scale = (self._full_scale[0] if len(set(self._full_scale)) == 1 else None)
        m = self.model
        self._kt_over_kq = tuple(kt / kq for kt, kq in zip(m.rotor_k_t_m4, m.rotor_k_q_m5,
                                                           strict=True))
        vals = cfg.values
        self.esc_every = decimation(rate_hz, vals["esc_telemetry_hz"])
        self.battery_every = decimation(rate_hz, vals["battery_telemetry_hz"])
        self.truth_every = decimation(rate_hz, truth_rate_hz)
        self._lat0_rad = math.radians(vals["home_lat_deg"])
        self._output: FrameOutput | None = None
        # the underwater aids, off by default: then nothing drawn, nothing sent
        self.dvl = (Dvl(DvlParams.from_values(vals), self.floor, seed)
                    if vals["dvl_enabled"] else None)
        self.usbl = (AcousticPositioner(AcousticParams.from_values(vals), seed)
                     if vals["usbl_enabled"] else None)
        self.held = False
        self.stage_timer: Callable[[str, float], None] | None = None

    @property
    def time_usec(self) -> int:
        return round(self.time_s * 1e6)

    @property
    def state(self) -> list[float]:
        return self.body.state

    @property
    def output(self) -> FrameOutput:
        """This frame's sensor output, sampled by the last step(); none before the first."""
        out = self._output
        if out is None:
            raise RuntimeError("no frame yet: step() samples the sensors")
        return out

    def step(self, controls: Sequence[float], armed: bool) -> FrameOutput:
        """Apply one frame of commands (each rotor's a fraction of its full scale), advance
        1/rate_hz and sample the sensors; the new frame's output."""
        timer = self.stage_timer
        if timer is not None:
            return self._timed_step(controls, armed, timer)
        self._advance(self._commands(controls, armed))
        out = self._output = self._sample()
        return out

    def _timed_step(self, controls: Sequence[float], armed: bool,
                    timer: Callable[[str, float], None]) -> FrameOutput:
        t0 = time.perf_counter()
        self._advance(self._commands(controls, armed))
        t1 = time.perf_counter()
        out = self._output = self._sample()
        t2 = time.perf_counter()
        timer("physics", t1 - t0)
        timer("sensors", t2 - t1)
        return out

    def _commands(self, controls: Sequence[float], armed: bool) -> list[float]:
        """Rotor speed commands (rad/s): the controls clipped to [0, 1] of each rotor's full
        scale (vehicles.RotorType.full_scale_rad_s)."""
        if len(controls) < self._n:
            raise ValueError(f"need {self._n} rotor commands, got {len(controls)}")
        if not armed:
            return self._stopped
        wmax = self._one_scale
        if wmax is not None:  # every rotor of one full scale (most vehicles)
            return [0.0 if not c > 0.0 else (wmax if c >= 1.0 else c * wmax)
                    for c in controls[:self._n]]
        return [0.0 if not c > 0.0 else (wmax if c >= 1.0 else c * wmax)
                for c, wmax in zip(controls, self._full_scale)]

    def _advance(self, cmd: list[float]) -> None:
        """Rigid body, motors and battery over one frame."""
        n_sub = self.substeps
        h = self.dt_s / n_sub
        body, motors, battery = self.body, self.motors, self.battery
        free = not self.held
        s = body.state
        if not free:
            s[3] = s[4] = s[5] = s[10] = s[11] = s[12] = 0.0
        v0n, v0e, v0d = s[3], s[4], s[5]
        sea = not self.sea.calm
        omega, torque = motors.omega_rad_s, motors.torque_nm
        for _ in range(n_sub):
            t = self.time_s
            if sea:
                self._refresh_patch(t)
            self._wet, load = body.rotor_loads(t)
            self._load = load
            battery.step(motors.step(cmd, load, battery.voltage_v, h), h)
            body.set_rotors(omega, torque)
            if free:
                body.step(t, h)
            self.time_s = t + h
        k = self.frame = self.frame + 1
        self.time_s = k * self.dt_s  # no drift from summing h
        s = body.state
        inv = self.rate_hz
        self.accel_ned_m_s2 = ((s[3] - v0n) * inv, (s[4] - v0e) * inv, (s[5] - v0d) * inv)

    def _refresh_patch(self, t: float) -> None:
        """The sea near the vehicle for the next frames: a new patch every PATCH_S while
        anything the sea moves can reach it (none in the calm pool, or high in the air)."""
        body = self.body
        n, e, d = body.state[:3]
        if self.sea.calm or d < self._sea_clear_d:
            body.patch = None
            return
        pt = body.patch
        if pt is None or t - pt.t0_s >= PATCH_S - 1e-9:
            body.patch = self.sea.patch(n, e, d, t)

    def surface_up_m(self) -> float:
        """The local surface's elevation (m, up) under the CG now (0 in the calm pool)."""
        n, e = self.body.state[:2]
        pt = self.body.patch
        if pt is not None:
            return pt.eta_at(n, e, self.time_s)
        return self.sea.elevation_m(n, e, self.time_s)

    def _sample(self) -> FrameOutput:
        """The sensors (IMU, then GPS: they share one noise stream) and the reports due now."""
        k, t, body = self.frame, self.time_s, self.body
        s = body.state
        usec = round(t * 1e6)  # time_usec
        rot = body.rotation_of(s)
        sensors = self.sensors
        pt = body.patch
        eta = 0.0
        due = t + 1e-9 >= sensors.next_gps_s  # else Sensors.gps gives None
        if pt is None:
            imu = sensors.imu(usec, s, self.accel_ned_m_s2, self.dt_s, 0.0, 0.0, rot)
            gps = sensors.gps(t, usec, s, None, rot) if due else None
        else:
            eta = pt.eta_at(s[0], s[1], t)
            imu = sensors.imu(usec, s, self.accel_ned_m_s2, self.dt_s, eta, pt.head_at(t), rot)
            gps = sensors.gps(t, usec, s, pt, rot) if due else None
        dvl = None if self.dvl is None else self.dvl.step(t, s, eta)
        fix = None if self.usbl is None else self.usbl.step(t, s, eta)
        esc_n, bat_n, truth_n = self.esc_every, self.battery_every, self.truth_every
        esc = bat = truth = None
        if esc_n and k % esc_n == 0:
            mb = self.motors
            esc = EscReport(tuple(mb.omega_rad_s), tuple(mb.current_a), self.battery.voltage_v,
                            mb.bus_current_a)
        if bat_n and k % bat_n == 0:
            b = self.battery
            bat = BatteryReport(b.cells, b.voltage_v, b.current_a, b.consumed_mah, b.energy_j,
                                b.soc)
        if truth_n and k % truth_n == 0:
            truth = self._truth()
        return FrameOutput(k, usec, t, imu, gps, esc, bat, truth, dvl, fix)

    def _truth(self) -> GroundTruth:
        s, vals = self.body.state, self.cfg.values
        n, e, d, vn, ve, vd, qw, qx, qy, qz, p, q, r = s[:13]
        an, ae, ad = self.accel_ned_m_s2
        ad -= self.model.g_m_s2
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self.body.rotation_of(s)
        force = (r00 * an + r10 * ae + r20 * ad, r01 * an + r11 * ae + r21 * ad,
                 r02 * an + r12 * ae + r22 * ad)
        lat = vals["home_lat_deg"] + math.degrees(n / EARTH_RADIUS_M)
        lon = vals["home_lon_deg"] + math.degrees(e / (EARTH_RADIUS_M * math.cos(self._lat0_rad)))
        return GroundTruth((n, e, d), (vn, ve, vd), (qw, qx, qy, qz), (p, q, r), force, lat, lon,
                           vals["surface_alt_amsl_m"] - d, self.rotors(),
                           tuple(self.body.rotor_depths_m(t=self.time_s)), self.surface_up_m())

    def imu(self) -> ImuSample:
        """This frame's HIL_SENSOR sample (taken by step(); reading it draws no noise)."""
        return self.output.imu

    def gps(self) -> GpsSample | None:
        """This frame's HIL_GPS sample if one was due (gps_rate_hz), else None."""
        return self.output.gps

    def rotors(self) -> RotorReport:
        """Per-rotor truth at the last step: speed, motor current, thrust, wet fraction."""
        mb = self.motors
        thrust = tuple([k * ld * w * w for k, ld, w in zip(self._kt_over_kq, self._load,
                                                           mb.omega_rad_s, strict=True)])
        return RotorReport(tuple(mb.omega_rad_s), tuple(mb.current_a), thrust, tuple(self._wet))
