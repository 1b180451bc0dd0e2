"""The frame as data: where each rotor is, which way it pushes and spins, and what it can do
(body FRD, motor order), from the vehicle file's rotor table (vehicles.load).

A rotor of the vehicle's declared type (`main`) takes its constants from the parameter table
(a --params or --world file's values of k_t_m4, the speed limits and the motor's are in force
for it, as for the simulator); another type keeps the vehicle file's. The layers: a coaxial
row's own (upper/lower), else by height: rotors all at one height are one layer, otherwise
those above the middle of the span are the upper one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from vehicles import Vehicle

ONE_LAYER_M = 0.01  # rotors whose hubs are within this of one height are one layer
UP = (0.0, 0.0, -1.0)  # body up, FRD: the default thrust axis


@dataclass(frozen=True, slots=True)
class RotorGeometry:
    """One rotor: hub in body FRD (m); spin_z -1 for CCW seen from above (+1 CW); whether it
    is of the upper layer (every rotor is, with one layer); its thrust axis (unit, FRD); its
    thrust and torque coefficients (per rho omega^2), speed limits in each medium and the
    speed an actuator command of 1.0 means (rad/s); motor constants for the load estimate."""

    x_m: float
    y_m: float
    z_m: float
    spin_z: float
    upper: bool
    axis_frd: tuple[float, float, float] = UP
    k_t_m4: float = 0.0
    k_q_m5: float = 0.0
    omega_max_air_rad_s: float = 0.0
    omega_max_water_rad_s: float = 0.0
    full_scale_rad_s: float = 1.0
    motor_ke_v_s_rad: float = 0.0
    rotor_inertia_kg_m2: float = 0.0
    type_name: str = "main"


def layers(rotors: Sequence[Any]) -> tuple[bool, ...]:
    """Which rotors (vehicles.Rotor, motor order) are of the upper layer: a coaxial row's
    layer, else by height (one height: every rotor, a single layer)."""
    if all(r.layer for r in rotors):
        return tuple(r.layer == "upper" for r in rotors)
    z = [r.pos_frd_m[2] for r in rotors]
    lo, hi = min(z), max(z)
    if hi - lo < ONE_LAYER_M:
        return (True,) * len(rotors)
    mid = 0.5 * (lo + hi)
    return tuple(zi < mid for zi in z)


def geometry(vehicle: Vehicle | None = None, values: Mapping[str, Any] | None = None
             ) -> tuple[RotorGeometry, ...]:
    """The rotors in motor order, of vehicle (default: the default vehicle), its declared
    rotor type's constants from values (default: the vehicle's)."""
    import vehicles

    if vehicle is None:
        vehicle = vehicles.load()
    v = vehicle.values if values is None else values
    out = []
    for r, upper in zip(vehicle.rotors, layers(vehicle.rotors), strict=True):
        t = r.type
        if t.name == vehicles.MAIN:
            t = vehicles.RotorType(t.name, *(v[k] for k in vehicles.ROTOR_FIELDS))
        x, y, z = r.pos_frd_m
        out.append(RotorGeometry(x, y, z, r.spin_z, upper, tuple(r.axis_frd), t.k_t_m4,
                                 t.k_q_m5, t.omega_max_air_rad_s, t.omega_max_water_rad_s,
                                 t.full_scale_rad_s, t.motor_ke_v_s_rad, t.rotor_inertia_kg_m2,
                                 t.name))
    return tuple(out)
