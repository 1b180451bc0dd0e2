"""The vehicle's acceleration (m/s^2, NED) from successive GPS velocities, low-passed.

It lets the attitude filter expect the specific force of an accelerating vehicle rather than
of one at rest. Without a fix (under water) it decays to zero. Pure: times are arguments.
"""

from __future__ import annotations

import math

from autopilot.messages import GpsFix


class GpsAccel:
    def __init__(self, tau_s: float = 0.3, stale_s: float = 0.5) -> None:
        self.tau_s, self.stale_s = tau_s, stale_s
        self.accel_ned = (0.0, 0.0, 0.0)
        self._last: GpsFix | None = None

    def gps(self, fix: GpsFix) -> None:
        """Take one GPS report."""
        last = self._last
        self._last = fix if fix.fix_3d else None
        if not fix.fix_3d or last is None:
            return
        dt = fix.time_s - last.time_s
        if dt <= 0.0 or dt > self.stale_s:
            return
        raw = [(a - b) / dt for a, b in zip(fix.vel_ned_m_s, last.vel_ned_m_s, strict=True)]
        k = 1.0 - math.exp(-dt / self.tau_s)
        self.accel_ned = tuple(o + k * (r - o) for o, r in zip(self.accel_ned, raw, strict=True))

    def at(self, t_s: float) -> tuple[float, float, float]:
        """The estimate at time t_s: zero once the last fix is older than stale_s."""
        if self._last is None or t_s - self._last.time_s > self.stale_s:
            self.accel_ned = (0.0, 0.0, 0.0)
        return self.accel_ned
