"""The simulator core: rigid body, motors, battery and sensors advanced one frame at a time.

Pure: no sockets, no clocks. `step(controls, armed)` applies one frame of actuator commands
(fractions of omega_max_air, motor order of params/vehicle.yaml) and advances the sim time by
1/rate_hz, in `substeps` physics steps. The server wraps this in the MAVLink HIL link.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.battery import Battery
from sim.dynamics import Effects, RigidBody, initial_state
from sim.model import Config
from sim.motors import MotorBank, MotorParams
from sim.sensors import GpsSample, ImuSample, Sensors


@dataclass(frozen=True, slots=True)
class RotorReport:
    """Per-rotor truth at the end of a frame (motor order)."""

    omega_rad_s: tuple[float, ...]
    current_a: tuple[float, ...]
    thrust_n: tuple[float, ...]
    wet: tuple[float, ...]  # 0 in air, 1 in water, between inside the surface band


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
    if d + lowest > m.floor_depth_m:
        raise ValueError(f"start depth {d:.2f} m puts the vehicle below the pool floor "
                         f"({m.floor_depth_m:g} m)")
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


class Simulator:
    """One vehicle in the world. Time starts at 0 and advances only through step()."""

    def __init__(self, cfg: Config, start_ned_m: tuple[float, float, float] | None = None,
                 seed: int = 0, rate_hz: float = 400.0, substeps: int = 1,
                 effects: Effects | None = None, yaw_rad: float = 0.0,
                 pitch_rad: float = 0.0) -> None:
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
        self.motors = MotorBank(MotorParams.from_values(cfg.values), len(self.model.rotors),
                                ideal=self.effects.ideal_motors)
        self.battery = Battery(cfg.values, cfg.battery_ocv_cell_v)
        gps_ant_d = start[2] + cfg.values["gps_antenna_z_m"]
        self.sensors = Sensors(cfg.values, self.model.rho_water_kg_m3, self.model.g_m_s2, rng,
                               gps_has_fix=gps_ant_d <= 0.0)
        self.accel_ned_m_s2 = (0.0, 0.0, 0.0)
        self._n = len(self.model.rotors)
        self._stopped = [0.0] * self._n
        self._load = [0.0] * self._n
        self._wet = [0.0] * len(self.model.rotors)

    @property
    def time_usec(self) -> int:
        return round(self.time_s * 1e6)

    @property
    def state(self) -> list[float]:
        return self.body.state

    def step(self, controls: Sequence[float], armed: bool) -> None:
        """Apply one frame of commands (fractions of omega_max_air) and advance 1/rate_hz."""
        wmax = self.model.omega_max_air_rad_s
        if len(controls) < self._n:
            raise ValueError(f"need {self._n} rotor commands, got {len(controls)}")
        if armed:
            cmd = [0.0 if not c > 0.0 else (wmax if c >= 1.0 else c * wmax)
                   for c in controls[:self._n]]
        else:
            cmd = self._stopped
        h = self.dt_s / self.substeps
        body, motors, battery = self.body, self.motors, self.battery
        v0n, v0e, v0d = body.state[3:6]
        for _ in range(self.substeps):
            t = self.time_s
            self._wet, self._load = body.rotor_loads(t)
            battery.step(motors.step(cmd, self._load, battery.voltage_v, h), h)
            body.set_rotors(motors.omega_rad_s, motors.torque_nm)
            body.step(t, h)
            self.time_s = t + h
        self.frame += 1
        self.time_s = self.frame * self.dt_s  # no drift from summing h
        _, _, _, v1n, v1e, v1d = body.state[:6]
        inv = self.rate_hz
        self.accel_ned_m_s2 = ((v1n - v0n) * inv, (v1e - v0e) * inv, (v1d - v0d) * inv)

    def imu(self) -> ImuSample:
        """The HIL_SENSOR sample for the current time."""
        return self.sensors.imu(self.time_usec, self.body.state, self.accel_ned_m_s2, self.dt_s)

    def gps(self) -> GpsSample | None:
        """The HIL_GPS sample if one is due now (gps_rate_hz), else None."""
        return self.sensors.gps(self.time_s, self.time_usec, self.body.state)

    def rotors(self) -> RotorReport:
        """Per-rotor truth at the last step: speed, motor current, thrust, wet fraction."""
        mb, m = self.motors, self.model
        k = m.k_t_m4 / m.k_q_m5
        thrust = tuple(k * ld * w * w for ld, w in zip(self._load, mb.omega_rad_s, strict=True))
        return RotorReport(tuple(mb.omega_rad_s), tuple(mb.current_a), thrust, tuple(self._wet))
