"""What the simulator reports for one frame: typed, frozen, sampled once in Simulator.step().

Frames: body FRD, world NED with the origin at home on the water surface; quaternions
(w, x, y, z) rotate body FRD into NED (hauv.frames). Motor order of params/vehicle.yaml.
"""

from __future__ import annotations

from dataclasses import dataclass

from sim.acoustic import AcousticFix
from sim.dvl import DvlReport
from sim.sensors import GpsSample, ImuSample


@dataclass(slots=True)
class RotorReport:
    """Per-rotor truth at the end of a frame (motor order). Read-only by convention (a campaign
    asks for one every frame: not frozen, whose __init__ costs five times a plain one's)."""

    omega_rad_s: tuple[float, ...]
    current_a: tuple[float, ...]
    thrust_n: tuple[float, ...]
    wet: tuple[float, ...]  # 0 in air, 1 in water, between inside the surface band


@dataclass(frozen=True, slots=True)
class EscReport:
    """ESC telemetry: rotor speeds, motor currents, and the bus the motors draw from."""

    omega_rad_s: tuple[float, ...]
    current_a: tuple[float, ...]
    bus_voltage_v: float  # battery terminal voltage
    bus_current_a: float  # drawn by the motors (the avionics draw is not on the ESC bus)


@dataclass(frozen=True, slots=True)
class BatteryReport:
    """The pack: terminal voltage, total current (motors and avionics), what was drawn."""

    cells: int
    voltage_v: float
    current_a: float
    consumed_mah: float
    energy_j: float
    soc: float  # state of charge: 1 full, 0 empty, below 0 drawn past empty


@dataclass(frozen=True, slots=True)
class GroundTruth:
    """The true state at the end of the frame, and where it is on the globe."""

    pos_ned_m: tuple[float, float, float]
    vel_ned_m_s: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    rate_frd_rad_s: tuple[float, float, float]
    specific_force_frd_m_s2: tuple[float, float, float]  # over the last frame, noise-free
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    rotors: RotorReport
    rotor_depths_m: tuple[float, ...]  # hub depth below the local surface (negative above)
    surface_up_m: float = 0.0  # the local surface's elevation under the CG (0: the calm pool)


@dataclass(slots=True)
class FrameOutput:
    """Everything the sim reports at one frame's time. The IMU sample is in every frame; the
    others are None in frames where they are not due (GPS at gps_rate_hz, ESC at
    esc_telemetry_hz, battery at battery_telemetry_hz, truth at the sim's truth rate, a DVL
    report or an acoustic fix in the frame it is ready in, when enabled: sim.dvl, sim.acoustic).
    Read-only by convention (made every frame: not frozen, whose __init__ costs five times a
    plain one's)."""

    frame: int
    time_usec: int
    time_s: float
    imu: ImuSample
    gps: GpsSample | None
    esc: EscReport | None
    battery: BatteryReport | None
    truth: GroundTruth | None
    dvl: DvlReport | None = None
    fix: AcousticFix | None = None
