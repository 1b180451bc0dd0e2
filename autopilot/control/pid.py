"""A PID whose clamped integrator stops growing in a direction the output is saturated in.

Pure: dt is passed in."""

from __future__ import annotations


class Pid:
    """u = kp e + ki int(e) - kd d(measurement)/dt, integrator within +-i_max (output units)."""

    def __init__(self, kp: float, ki: float, kd: float = 0.0, i_max: float = float("inf")):
        self.kp, self.ki, self.kd, self.i_max = kp, ki, kd, i_max
        self.integ = 0.0
        self._last: float | None = None

    def reset(self) -> None:
        self.integ = 0.0
        self._last = None

    def update(self, dt: float, setpoint: float, measurement: float,
               hold_up: bool = False, hold_down: bool = False) -> float:
        """hold_up / hold_down: the output is saturated that way, so the integrator does not
        grow that way (it may still unwind)."""
        err = setpoint - measurement
        if self.ki > 0.0 and not (hold_up and err > 0.0) and not (hold_down and err < 0.0):
            i = self.integ + self.ki * err * dt
            self.integ = -self.i_max if i < -self.i_max else (self.i_max if i > self.i_max else i)
        deriv = 0.0
        if self.kd and self._last is not None and dt > 0.0:
            deriv = (measurement - self._last) / dt
        self._last = measurement
        return self.kp * err + self.integ - self.kd * deriv
