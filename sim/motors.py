"""ESC speed governors and brushless motors turning propellers against the medium's load.

Each rotor (with its own type's inertia, back-EMF constant, resistance and current limit; the
ESC's governor gains are the vehicle's): I_r domega/dt = K_t i - Q,  Q = k_load omega^2
(k_load = K_Q rho_i times the ventilation factor), i = (duty V_bus - K_e omega) / R clipped
to +-current_max (the ESC limit, both ways: active braking). The ESC governor sets the duty
from the speed command with feed-forward of the back-EMF, a proportional term and an integral
term that absorbs the load.

The step is semi-implicit: the duty comes from the speed at the start of the step, the speed
at the end solves the quadratic I_r (w' - w)/dt = K_t i(w') - k w'^2 exactly, so a rotor
plunged into water at air speed (load x816, a sub-millisecond time constant) stays stable at
any dt. That is the spike the throttle cut avoids: current pinned at the limit, thrust
K_T i_max K_t / K_Q, several times hover. Leaving the water, the integral term still carries
the water load and the rotor over-speeds until it unwinds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from vehicles import RotorType


@dataclass(frozen=True, slots=True)
class MotorParams:
    """One rotor's motor, ESC and rotor constants (SI)."""

    ke_v_s_rad: float
    resistance_ohm: float
    current_max_a: float
    kp: float
    ki: float
    inertia_kg_m2: float

    @classmethod
    def from_values(cls, p: dict[str, Any]) -> MotorParams:
        """The declared rotor's (the vehicle's `main` type) with the vehicle's ESC gains."""
        return cls(p["motor_ke_v_s_rad"], p["motor_resistance_ohm"], p["motor_current_max_a"],
                   p["esc_kp"], p["esc_ki"], p["rotor_inertia_kg_m2"])

    @classmethod
    def of(cls, t: RotorType, p: dict[str, Any]) -> MotorParams:
        """A rotor of type t with the vehicle's ESC gains (esc_kp, esc_ki in p)."""
        return cls(t.motor_ke_v_s_rad, t.motor_resistance_ohm, t.motor_current_max_a,
                   p["esc_kp"], p["esc_ki"], t.rotor_inertia_kg_m2)


class MotorBank:
    """All rotors' ESC and motor state, in plain lists indexed by motor order.

    mp: each rotor's constants (motor order), or one for all n rotors."""

    def __init__(self, mp: MotorParams | Sequence[MotorParams], n: int | None = None,
                 ideal: bool = False) -> None:
        mps = [mp] * (n or 0) if isinstance(mp, MotorParams) else list(mp)
        if n is not None and len(mps) != n:
            raise ValueError(f"{len(mps)} motors' constants for {n} rotors")
        n = len(mps)
        self.mps = tuple(mps)
        # the rotors of each distinct set of constants: the loop's constants are set per group
        groups: dict[MotorParams, list[int]] = {}
        for i, m in enumerate(mps):
            groups.setdefault(m, []).append(i)
        self._groups = tuple((m, tuple(ix)) for m, ix in groups.items())
        self.ideal = ideal  # speed follows the command at once, torque = load (the paper's model)
        self.omega_rad_s = [0.0] * n
        self.current_a = [0.0] * n
        self.torque_nm = [0.0] * n
        self.duty = [0.0] * n
        self._integ = [0.0] * n
        self._zeros = (0.0,) * n
        self.bus_current_a = 0.0

    def step(self, cmd_rad_s: list[float], load_k: list[float], v_bus: float, dt: float
             ) -> float:
        """Advance all motors by dt (s); return the current drawn from the bus (A)."""
        omega, cur, torque, duty_l, integ = (self.omega_rad_s, self.current_a, self.torque_nm,
                                             self.duty, self._integ)
        v = v_bus if v_bus > 1e-3 else 1e-3
        bus = 0.0
        if not self.ideal and not any(cmd_rad_s) and not any(omega):
            # stopped and told to stay so (on the pad before arming): each rotor's step below
            # makes every figure +0.0 and leaves its integrator at 0
            zeros = self._zeros
            omega[:] = cur[:] = torque[:] = duty_l[:] = integ[:] = zeros
            self.bus_current_a = 0.0
            return 0.0
        if self.ideal:
            for mp, ix in self._groups:
                ke, res = mp.ke_v_s_rad, mp.resistance_ohm
                for i in ix:
                    w_cmd = cmd_rad_s[i]
                    omega[i] = w_cmd
                    torque[i] = load_k[i] * w_cmd * w_cmd
                    cur[i] = torque[i] / ke
                    duty_l[i] = min(1.0, (ke * w_cmd + res * cur[i]) / v)
                    bus += duty_l[i] * cur[i]
            self.bus_current_a = bus
            return bus
        sqrt = math.sqrt
        for mp, ix in self._groups:
            ke, res, imax, kp, ki, ir = (mp.ke_v_s_rad, mp.resistance_ohm, mp.current_max_a,
                                         mp.kp, mp.ki, mp.inertia_kg_m2)
            kv_r = ke * v / res
            # the group's constants of the step, as the per-rotor formulas compute them
            b = ir + dt * ke * ke / res
            bb, irr, dkv, dke, nimax = b * b, ir * ir, dt * kv_r, dt * ke, -imax
            for i in ix:
                w_cmd = cmd_rad_s[i]
                w = omega[i]
                err = w_cmd - w
                if w_cmd <= 0.0:
                    integ[i] = 0.0
                u = ke * w_cmd / v + kp * err + integ[i]
                u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
                # unclipped current: (I_r + dt Kt Ke/R) w' + dt k w'^2 = I_r w + dt Kt u V / R
                a = dt * load_k[i]
                irw = ir * w
                c = irw + dkv * u
                w1 = 2.0 * c / (b + sqrt(bb + 4.0 * a * c)) if c > 0.0 else 0.0
                i_m = (u * v - ke * w1) / res
                if i_m > imax or i_m < nimax:
                    i_m = imax if i_m > 0.0 else nimax
                    c = irw + dke * i_m
                    if c > 0.0:
                        w1 = 2.0 * c / (ir + sqrt(irr + 4.0 * a * c))
                    else:  # braking stops the rotor within the step; the ESC never reverses it
                        w1 = 0.0
                        i_m = -ir * w / dke if dt > 0.0 else 0.0
                    # the ESC lowers its duty to hold the current at the limit (no wind-up)
                    u = (res * i_m + ke * w1) / v
                    u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
                elif w_cmd > 0.0 and (0.0 < u < 1.0 or (u >= 1.0) == (err < 0.0)):
                    # integrate only while it can act (no wind-up at the duty limit)
                    integ[i] += ki * err * dt
                omega[i] = w1
                cur[i] = i_m
                torque[i] = ke * i_m
                duty_l[i] = u
                bus += u * i_m  # in motor order when all share one set of constants
        self.bus_current_a = bus
        return bus
