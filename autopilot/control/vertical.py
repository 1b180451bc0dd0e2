"""Height (m, up) -> climb rate -> vertical acceleration demand (m/s^2, up). Pure."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.control.pid import Pid


@dataclass(frozen=True, slots=True)
class VerticalGains:
    hgt_kp: float
    climb_kp: float
    climb_ki: float
    climb_max_m_s: float
    climb_imax: float

    @classmethod
    def from_values(cls, p: Mapping[str, Any]) -> VerticalGains:
        return cls(p["HGT_KP"], p["CLIMB_KP"], p["CLIMB_KI"], p["CLIMB_MAX_M_S"],
                   p["CLIMB_IMAX"])


class HeightController:
    def __init__(self, gains: VerticalGains) -> None:
        self.g = gains
        self.climb = Pid(gains.climb_kp, gains.climb_ki, i_max=gains.climb_imax)

    def reset(self) -> None:
        self.climb.reset()

    def set_gains(self, gains: VerticalGains) -> None:
        """New gains (the integrator is kept)."""
        self.g = gains
        self.climb.kp, self.climb.ki, self.climb.i_max = (gains.climb_kp, gains.climb_ki,
                                                          gains.climb_imax)

    def update_climb(self, dt: float, climb_sp_m_s: float, climb_m_s: float,
                     hold_up: bool = False, hold_down: bool = False) -> float:
        """Vertical acceleration demand (m/s^2, up) to fly climb_sp_m_s (limited)."""
        g = self.g
        sp = max(-g.climb_max_m_s, min(g.climb_max_m_s, climb_sp_m_s))
        return self.climb.update(dt, sp, climb_m_s, hold_up=hold_up, hold_down=hold_down)

    def update(self, dt: float, height_sp_m: float, height_m: float, climb_m_s: float,
               hold_up: bool = False, hold_down: bool = False,
               sink_max_m_s: float | None = None) -> float:
        """Vertical acceleration demand (m/s^2, up) towards height_sp_m; hold_up/hold_down:
        the thrust is saturated that way; sink_max_m_s caps the descent (landing)."""
        g = self.g
        sink = g.climb_max_m_s if sink_max_m_s is None else sink_max_m_s
        climb_sp = max(-sink, min(g.climb_max_m_s, g.hgt_kp * (height_sp_m - height_m)))
        return self.climb.update(dt, climb_sp, climb_m_s, hold_up=hold_up, hold_down=hold_down)
