"""Horizontal position (m, NE) -> velocity demand -> acceleration demand (m/s^2, NE). Pure."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.control.pid import Pid


@dataclass(frozen=True, slots=True)
class HorizontalGains:
    pos_kp: float
    vel_kp: float
    vel_ki: float
    vel_max_m_s: float
    acc_max_m_s2: float

    @classmethod
    def from_values(cls, p: Mapping[str, Any]) -> HorizontalGains:
        return cls(p["POS_KP"], p["VEL_KP"], p["VEL_KI"], p["VEL_MAX_M_S"],
                   p["g_air_m_s2"] * math.tan(math.radians(p["TILT_MAX_DEG"])))


class PositionController:
    def __init__(self, gains: HorizontalGains) -> None:
        self.g = gains
        self.vel = [Pid(gains.vel_kp, gains.vel_ki, i_max=0.5 * gains.acc_max_m_s2)
                    for _ in range(2)]

    def reset(self) -> None:
        for pid in self.vel:
            pid.reset()

    def set_gains(self, gains: HorizontalGains) -> None:
        """New gains (the integrators are kept)."""
        self.g = gains
        for pid in self.vel:
            pid.kp, pid.ki = gains.vel_kp, gains.vel_ki

    def update(self, dt: float, pos_sp: tuple[float, float], pos: tuple[float, float],
               vel: tuple[float, float], hold: bool = False,
               speed_max_m_s: float | None = None,
               acc_max_m_s2: float | None = None) -> tuple[float, float]:
        """Acceleration demand (m/s^2, NE) towards pos_sp; hold: tilt saturated."""
        g = self.g
        vsp = [g.pos_kp * (s - p) for s, p in zip(pos_sp, pos, strict=True)]
        return self.update_velocity(dt, (vsp[0], vsp[1]), vel, hold, speed_max_m_s,
                                    acc_max_m_s2)

    def update_velocity(self, dt: float, vel_sp: tuple[float, float],
                        vel: tuple[float, float], hold: bool = False,
                        speed_max_m_s: float | None = None,
                        acc_max_m_s2: float | None = None) -> tuple[float, float]:
        """Acceleration demand (m/s^2, NE) to fly vel_sp (limited to the speed limit), at
        most acc_max_m_s2 (None: the gains' acc_max_m_s2), the integrators within half of it."""
        g = self.g
        acc_max = g.acc_max_m_s2 if acc_max_m_s2 is None else acc_max_m_s2
        for pid in self.vel:
            pid.i_max = 0.5 * acc_max
        vmax = g.vel_max_m_s if speed_max_m_s is None else min(g.vel_max_m_s, speed_max_m_s)
        vsp = list(vel_sp)
        speed = math.hypot(*vsp)
        if speed > vmax:  # keep the direction
            vsp = [v * vmax / speed for v in vsp]
        acc = [pid.update(dt, s, v, hold_up=hold, hold_down=hold)
               for pid, s, v in zip(self.vel, vsp, vel, strict=True)]
        mag = math.hypot(*acc)
        if mag > acc_max:
            acc = [a * acc_max / mag for a in acc]
        return acc[0], acc[1]
