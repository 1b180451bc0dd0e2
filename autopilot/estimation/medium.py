"""Each rotor's medium from its load: a wet rotor draws far more current for its speed.

The motor torque K_t i turns the rotor against its load K_Q rho omega^2 and its own inertia,
so rho = (K_t i - I_r domega/dt) / (K_Q omega^2): about 1.2 in air and 1000 in water. Above a
minimum speed the load says wet or dry on its own; the autopilot checks it against the
medium it expects from the estimated pose and rotor geometry. Pure: times are arguments.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.messages import EscTelemetry


@dataclass(frozen=True, slots=True)
class MediumParams:
    """The motor and rotor constants (SI) and the thresholds (EST_WET_*)."""

    kt: float  # torque constant = back-EMF constant (N m/A)
    kq: float  # rotor torque coefficient (kg m^2: torque / (rho omega^2))
    inertia: float  # rotor and motor inertia (kg m^2)
    omega_min: float  # below this speed (rad/s) the load says nothing
    rho_split: float  # above this density (kg/m^3) the rotor is wet

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> MediumParams:
        return cls(v["motor_ke_v_s_rad"], v["k_q_m5"], v["rotor_inertia_kg_m2"],
                   v["EST_WET_OMEGA"], v["EST_WET_RHO"])


@dataclass(frozen=True, slots=True)
class LoadMedium:
    """Per rotor: the density its load implies (kg/m^3, None if too slow to tell), and wet."""

    rho_kg_m3: tuple[float | None, ...]
    wet: tuple[bool | None, ...]


class RotorLoadMedium:
    def __init__(self, p: MediumParams) -> None:
        self.p = p
        self._last: EscTelemetry | None = None
        self.latest = LoadMedium((), ())

    def update(self, esc: EscTelemetry) -> LoadMedium:
        last, self._last = self._last, esc
        p = self.p
        rho: list[float | None] = []
        wet: list[bool | None] = []
        fresh = last is not None and esc.time_s > last.time_s
        for i, (w, cur) in enumerate(zip(esc.omega_rad_s, esc.current_a, strict=True)):
            if not fresh or w < p.omega_min:  # no rate of change yet, or too slow to tell
                rho.append(None)
                wet.append(None)
                continue
            accel = (w - last.omega_rad_s[i]) / (esc.time_s - last.time_s)
            r = (p.kt * cur - p.inertia * accel) / (p.kq * w * w)
            rho.append(r)
            wet.append(r > p.rho_split)
        self.latest = LoadMedium(tuple(rho), tuple(wet))
        return self.latest
