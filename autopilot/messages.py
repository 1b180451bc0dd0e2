"""Typed messages between the autopilot's stages (PX4's uORB topics, as frozen dataclasses).

Frames: body FRD, world NED with the origin at home on the water surface; quaternions
(w, x, y, z) rotate body FRD into NED.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(slots=True)
class ImuFrame:
    """One sensor frame (from HIL_SENSOR): time on the sim clock. Read-only by convention (one
    a frame: not frozen, whose __init__ costs four times a plain one's)."""

    time_s: float
    accel_frd_m_s2: tuple[float, float, float]  # specific force
    gyro_frd_rad_s: tuple[float, float, float]
    mag_frd_gauss: tuple[float, float, float]
    abs_pressure_hpa: float


@dataclass(slots=True)
class AttitudeEstimate:
    """Attitude and rates, bias removed. Read-only by convention (one a frame: not frozen)."""

    quat: tuple[float, float, float, float]
    rate_frd_rad_s: tuple[float, float, float]
    gyro_bias_frd_rad_s: tuple[float, float, float]


@dataclass(slots=True)
class HeightEstimate:
    """Height of the CG above the water surface (m, negative = depth) and its rate (m/s, up).
    Read-only by convention (one a frame: not frozen)."""

    height_m: float
    climb_m_s: float
    sensor_in_water: bool


@dataclass(frozen=True, slots=True)
class GpsFix:
    """One GPS report (from HIL_GPS); position and velocity mean something with a 3D fix."""

    time_s: float
    fix_3d: bool
    vel_ned_m_s: tuple[float, float, float]
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_amsl_m: float = float("nan")
    satellites: int = 255  # 255: unknown


@dataclass(frozen=True, slots=True)
class EscTelemetry:
    """Per-rotor speed (rad/s) and motor current (A) from the ESCs, motor order; the battery
    bus voltage (V) and current (A), NaN if not reported."""

    time_s: float
    omega_rad_s: tuple[float, ...]
    current_a: tuple[float, ...]
    bus_v: float = float("nan")
    bus_a: float = float("nan")


@dataclass(frozen=True, slots=True)
class TruthState:
    """Ground truth from the simulator (HIL_STATE_QUATERNION): for debugging only."""

    time_s: float
    quat: tuple[float, float, float, float]
    rate_frd_rad_s: tuple[float, float, float]
    pos_ned_m: tuple[float, float, float]
    vel_ned_m_s: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class VelocityAid:
    """An external velocity (a DVL, a companion's odometry): m/s in body FRD axes when
    body_frd, else north, east, down; its 1-sigma error per axis (m/s); time on the vehicle's
    clock (s) when it was measured; source names the sender (message, system/component)."""

    time_s: float
    vel_m_s: tuple[float, float, float]
    body_frd: bool
    sigma_m_s: float
    source: str


@dataclass(frozen=True, slots=True)
class PositionAid:
    """An external horizontal position (an acoustic fix, a companion's vision): m north and
    east of home, as the estimate's; its 1-sigma error per axis (m); time as VelocityAid's."""

    time_s: float
    n_m: float
    e_m: float
    sigma_m: float
    source: str


@dataclass(frozen=True, slots=True)
class RangeAid:
    """A range to the floor (m) along the sensor's axis (a unit vector in body FRD: straight
    down unless the sender says otherwise) and its 1-sigma error (m)."""

    time_s: float
    floor_range_m: float
    sigma_m: float
    source: str
    axis_frd: tuple[float, float, float] = (0.0, 0.0, 1.0)
