"""Each rotor's medium from its load: a wet rotor draws far more current for its speed.

The motor torque K_t i turns the rotor against its load K_Q rho omega^2 and its own inertia,
so rho = (K_t i - I_r domega/dt) / (K_Q omega^2): about 1.2 in air and 1000 in water. Between
two reports the speed change gives the mean acceleration, so the torque and the load are taken
as their means over the same interval (the mean of the two currents, of the two omega^2).

The load is the small difference of two large terms while a dry rotor brakes or spins up at the
current limit, and two samples 10 ms apart do not see when within the interval a current
stepped: there a timing error of a fraction of the interval reads as water. So the load says
something only where it is at least EST_WET_CONF of the two terms' sizes
(|K_t i| + |I_r domega/dt|) and the current changed by at most that share of its size: a
rotor in steady state (all of it load), a wet one whatever it does (water's load dwarfs the
inertia), a rotor plunged at air speed (from the second report on: the load both brakes it and
holds the current at the limit). Otherwise, and below a minimum speed, it says nothing and the
autopilot goes by the medium it expects from the estimated pose and rotor geometry.
Pure: times are arguments.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.messages import EscTelemetry

STEADY_S = 0.03  # two verdicts this close (three ESC reports at 100 Hz) make a steady one


@dataclass(frozen=True, slots=True)
class MediumParams:
    """The motor and rotor constants (SI) and the thresholds (EST_WET_*)."""

    kt: float  # torque constant = back-EMF constant (N m/A)
    kq: float  # rotor torque coefficient (kg m^2: torque / (rho omega^2))
    inertia: float  # rotor and motor inertia (kg m^2)
    omega_min: float  # below this speed (rad/s) the load says nothing
    rho_split: float  # above this density (kg/m^3) the rotor is wet
    conf: float  # the load's least share of |motor torque| + |inertia torque| to say anything

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> MediumParams:
        return cls(v["motor_ke_v_s_rad"], v["k_q_m5"], v["rotor_inertia_kg_m2"],
                   v["EST_WET_OMEGA"], v["EST_WET_RHO"], v["EST_WET_CONF"])


@dataclass(frozen=True, slots=True)
class LoadMedium:
    """Per rotor: the density its load implies (kg/m^3, None if too slow to tell), wet, and
    steady: a verdict that agrees with the rotor's last one, given within STEADY_S (None
    when not: a lone verdict may be a transient read wrong)."""

    rho_kg_m3: tuple[float | None, ...]
    wet: tuple[bool | None, ...]
    steady: tuple[bool | None, ...] = ()


class RotorLoadMedium:
    def __init__(self, p: MediumParams) -> None:
        self.p = p
        self._last: EscTelemetry | None = None
        self.latest = LoadMedium((), ())
        self._said: list[tuple[bool | None, float]] = []  # per rotor: last verdict, when (s)

    def update(self, esc: EscTelemetry) -> LoadMedium:
        last, self._last = self._last, esc
        p = self.p
        rho: list[float | None] = []
        wet: list[bool | None] = []
        fresh = last is not None and esc.time_s > last.time_s
        if not fresh:  # no rate of change yet
            unknown = (None,) * len(esc.omega_rad_s)
            self.latest = LoadMedium(unknown, unknown)
            return self.latest
        dt = esc.time_s - last.time_s
        for w, cur, w0, cur0 in zip(esc.omega_rad_s, esc.current_a, last.omega_rad_s,
                                    last.current_a, strict=True):
            torque = p.kt * 0.5 * (cur + cur0)
            inertial = p.inertia * (w - w0) / dt
            load = torque - inertial
            if (w < p.omega_min or load < p.conf * (abs(torque) + abs(inertial))
                    or abs(cur - cur0) > p.conf * (abs(cur) + abs(cur0))):
                rho.append(None)  # too slow to tell, or the load lost in a transient
                wet.append(None)
                continue
            r = load / (p.kq * 0.5 * (w * w + w0 * w0))
            rho.append(r)
            wet.append(r > p.rho_split)
        t = esc.time_s
        if len(self._said) != len(wet):
            self._said = [(None, t)] * len(wet)
        steady: list[bool | None] = []
        for i, w in enumerate(wet):
            before, at = self._said[i]
            steady.append(w if w is not None and w == before and t - at <= STEADY_S else None)
            if w is not None:
                self._said[i] = (w, t)
        self.latest = LoadMedium(tuple(rho), tuple(wet), tuple(steady))
        return self.latest
