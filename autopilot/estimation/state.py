"""The estimator as the tick runs it: the attitude and height filters and the horizontal
filter's integration of the IMU every frame (the cut and the rate loop need them fresh), the
horizontal filter's slow part at its own rate (autopilot.schedule: the vehicle model's pull
under water, the history external aids are fused against, their sources' notices), and each
frame's VehicleState for the modes, the outer loops and telemetry. GPS fixes and external aids
are taken between frames as they arrive. Pure: times are arguments.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from autopilot.estimation.attitude import AttitudeFilter, AttitudeParams
from autopilot.estimation.extnav import ExtNav, ExtNavParams
from autopilot.estimation.gps_accel import GpsAccel
from autopilot.estimation.height import HeightFilter, HeightParams
from autopilot.estimation.horizontal import HorizontalFilter, HorizontalParams
from autopilot.messages import AttitudeEstimate, HeightEstimate, ImuFrame, TruthState
from autopilot.modes.nav import VehicleState
from hauv.frames import rotation

Rotation = tuple[float, ...]  # body FRD -> NED, row-major (hauv.frames.rotation)


class StateEstimator:
    """The filters and what the estimate keeps between frames."""

    def __init__(self, v: Mapping[str, Any]) -> None:
        self.v = v
        self.att = AttitudeFilter(AttitudeParams.from_values(v))
        self.gps_accel = GpsAccel()
        self.hgt = HeightFilter(HeightParams.from_values(v))
        self.hor = HorizontalFilter(HorizontalParams.from_values(v),
                                    (v["home_lat_deg"], v["home_lon_deg"]))
        self.extnav = ExtNav(ExtNavParams.from_values(v))
        self._gps_since: float | None = None  # GPS fresh without a break since (sim s)
        self._slow_s: float | None = None  # when the slow part last ran (sim s)

    def update(self, imu: ImuFrame, dt: float
               ) -> tuple[AttitudeEstimate, HeightEstimate, Rotation]:
        """The frame's attitude and height, and the attitude's rotation; the horizontal
        filter's velocity and position advanced on the IMU by dt (s)."""
        t, accel = imu.time_s, imu.accel_frd_m_s2
        hor, att_est = self.hor, self.att
        att = att_est.update(dt, imu.gyro_frd_rad_s, accel, imu.mag_frd_gauss,
                             self.gps_accel.at(t), hor.velocity_innovation(t))
        rot = att_est.rotation()
        hgt = self.hgt.update(dt, att.quat, accel, imu.abs_pressure_hpa, rot)
        hor.predict(dt, att.quat, accel, rot)
        return att, hgt, rot

    def slow(self, t_s: float, dt: float, hgt: HeightEstimate, rot: Rotation,
             rate_frd_rad_s: tuple[float, float, float], thrust_ne_n: tuple[float, float]
             ) -> list[str]:
        """The horizontal filter's slow part at t_s, over the sim time since it last ran (dt
        s, the frame's, the first time): under water and without GPS the pull towards the
        velocity the vehicle model gives for the horizontal thrust (N, north and east), the
        estimate kept for aids measured in the past, and the notices of sources that began or
        stopped being used."""
        dt = dt if self._slow_s is None else t_s - self._slow_s
        self._slow_s = t_s
        hor = self.hor
        last = hor.last_fix_s
        age = math.inf if last is None else t_s - last
        hor.model(dt, thrust_ne_n, hgt.height_m < 0.0 and age >= 1.0, hgt.climb_m_s)
        ext = self.extnav
        ext.record(t_s, hor, rot, rate_frd_rad_s)
        return ext.poll(t_s)

    def state(self, t_s: float, att: AttitudeEstimate, hgt: HeightEstimate, rot: Rotation,
              truth: TruthState | None = None
              ) -> tuple[VehicleState, AttitudeEstimate, HeightEstimate, Rotation, bool]:
        """The VehicleState at t_s and whether the estimator is ready; given the sim's truth
        (flying on it: for debugging only) the attitude, height and rotation are the truth's
        and so is the state."""
        hor, ext = self.hor, self.extnav
        last = hor.last_fix_s
        age = math.inf if last is None else t_s - last
        fixed = age if ext.last_pos_s is None else min(age, t_s - ext.last_pos_s)
        # a position fix (GPS, or an external one) within 1 s, or dead reckoning from one
        pos_valid = fixed < 1.0 or (hgt.height_m < 0.0 and fixed < self.v["DR_MAX_S"])
        if age >= 1.0:
            self._gps_since = None
        elif self._gps_since is None:
            self._gps_since = t_s
        gps_s = 0.0 if self._gps_since is None else t_s - self._gps_since
        p, v = hor.pos_ne_m, hor.vel_ne_m_s
        pos_ne, vel_ne = (p[0], p[1]), (v[0], v[1])
        ready = self.att.ready and self.hgt.ready
        if truth is not None:
            att = AttitudeEstimate(truth.quat, truth.rate_frd_rad_s, (0.0, 0.0, 0.0))
            hgt = HeightEstimate(-truth.pos_ned_m[2], -truth.vel_ned_m_s[2],
                                 truth.pos_ned_m[2] > 0)
            rot = rotation(*truth.quat)
            pos_ne, vel_ne = truth.pos_ned_m[:2], truth.vel_ned_m_s[:2]
            pos_valid = ready = True
        # pitch and yaw as hauv.frames.euler_321 makes them, from the rotation's rows
        pitch = math.asin(max(-1.0, min(1.0, -rot[6])))
        yaw = math.atan2(rot[3], rot[0])
        st = VehicleState(t_s, pos_ne, vel_ne, hgt.height_m, hgt.climb_m_s, yaw, pitch,
                          pos_valid, gps_s, ext.floor(t_s))
        return st, att, hgt, rot, ready
