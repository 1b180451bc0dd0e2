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

Each rotor is judged with its own type's constants. The minimum speed is EST_WET_OMEGA for
the vehicle's declared rotor; for another type it is the speed where the current that tells
the media apart (its load at EST_WET_RHO) is the declared rotor's at EST_WET_OMEGA: a small
water thruster's load in air, or an air propeller's in water held to a crawl, is too little
current to tell anything, and those rotors go by their depth.
Pure: times are arguments.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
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
    # per rotor (motor order): its type's (kt, kq, inertia, omega_min); () every rotor as above
    rotors: tuple[tuple[float, float, float, float], ...] = ()

    @classmethod
    def from_values(cls, v: Mapping[str, Any], geometry: Sequence[Any] | None = None
                    ) -> MediumParams:
        """From the declared values; with the geometry (autopilot.mixing.geometry), each
        rotor's type's constants and its minimum speed."""
        kt, kq, w_min = v["motor_ke_v_s_rad"], v["k_q_m5"], v["EST_WET_OMEGA"]
        rotors = () if geometry is None else tuple(
            (g.motor_ke_v_s_rad, g.k_q_m5, g.rotor_inertia_kg_m2,
             omega_min(w_min, kq / kt, g.k_q_m5 / g.motor_ke_v_s_rad)) for g in geometry)
        return cls(kt, kq, v["rotor_inertia_kg_m2"], w_min, v["EST_WET_RHO"],
                   v["EST_WET_CONF"], rotors)


def omega_min(w_min: float, amps_per_load: float, rotor_amps_per_load: float) -> float:
    """The least speed at which a rotor's load tells its medium: w_min for the declared rotor
    (its K_Q / K_t is amps_per_load's), and for another where its current at a load of one
    density equals the declared rotor's at w_min (K_Q omega^2 / K_t alike)."""
    if rotor_amps_per_load == amps_per_load:
        return w_min
    return w_min * math.sqrt(amps_per_load / rotor_amps_per_load)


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
        per = p.rotors or ((p.kt, p.kq, p.inertia, p.omega_min),) * len(esc.omega_rad_s)
        for (kt, kq, inertia, w_min), w, cur, w0, cur0 in zip(
                per, esc.omega_rad_s, esc.current_a, last.omega_rad_s, last.current_a,
                strict=True):
            torque = kt * 0.5 * (cur + cur0)
            inertial = inertia * (w - w0) / dt
            load = torque - inertial
            if (w < w_min or load < p.conf * (abs(torque) + abs(inertial))
                    or abs(cur - cur0) > p.conf * (abs(cur) + abs(cur0))):
                rho.append(None)  # too slow to tell, or the load lost in a transient
                wet.append(None)
                continue
            r = load / (kq * 0.5 * (w * w + w0 * w0))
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
