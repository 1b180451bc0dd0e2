"""What a rotor table can command: each rotor's effectiveness column and the vehicle's
authority in each medium.

Rotor i at hub r_i with thrust axis a_i (unit, body FRD) and spin_z_i, in a medium of density
rho at speed omega: force k_t rho omega^2 a_i, moment k_t rho omega^2 (r_i x a_i) + k_q rho
omega^2 spin_z_i a_i (the drag torque of a rotor spinning CCW seen from above, spin_z -1,
yaws the body clockwise, +z FRD). Per unit of rho omega^2, the column is (collective thrust
along body up, roll, pitch, yaw) = (-k_t a_z, M_x, M_y, M_z). Rotors only push: omega^2 >= 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from vehicles import Rotor, Vehicle

AXES = ("collective thrust", "roll", "pitch", "yaw")


def column(r: Rotor) -> tuple[float, float, float, float]:
    """Rotor r's (thrust up N, roll, pitch, yaw N m) per unit of rho omega^2 (kg/m^3 rad^2/s^2)."""
    (x, y, z), (ax, ay, az), t = r.pos_frd_m, r.axis_frd, r.type
    kt, kq, s = t.k_t_m4, t.k_q_m5, r.spin_z
    return (-kt * az, kt * (y * az - z * ay) + kq * s * ax, kt * (z * ax - x * az) + kq * s * ay,
            kt * (x * ay - y * ax) + kq * s * az)


def matrix(rotors: Sequence[Rotor]) -> np.ndarray:
    """The 4 x n effectiveness per unit of rho omega^2, motor order."""
    return np.array([column(r) for r in rotors], dtype=float).T


def missing_axes(rotors: Sequence[Rotor]) -> tuple[int, list[tuple[str, list[str]]]]:
    """The effectiveness's rank and, for each wrench direction the rotors cannot make (a left
    null vector), the axis it weighs most and the others it ties that axis to: ("yaw",
    ["collective thrust"]) is a yaw that cannot be commanded apart from the thrust. Rows are
    scaled to unit norm first (newtons against newton-metres); ties go to the later axis."""
    b = matrix(rotors)
    norms = np.linalg.norm(b, axis=1)
    if np.any(norms == 0.0):
        return int(np.sum(norms > 0.0)), [(AXES[i], []) for i in range(4) if norms[i] == 0.0]
    u, s, _ = np.linalg.svd(b / norms[:, None])
    rank = int(np.sum(s > 1e-9 * s[0]))
    out = []
    for k in range(rank, 4):
        w = np.abs(u[:, k])
        order = sorted(range(4), key=lambda i: (-round(w[i], 9), -i))
        out.append((AXES[order[0]], [AXES[i] for i in order[1:] if w[i] >= 0.3 * w.max()]))
    return rank, out


def check_authority(v: Vehicle) -> str:
    """Why the vehicle cannot fly in air (one line), or "" if its rotors command roll, pitch,
    yaw and collective thrust there."""
    rank, missing = missing_axes(v.rotors)
    if not missing:
        if all(c[0] <= 0.0 for c in map(column, v.rotors)):
            return "no rotor pushes the vehicle up (every thrust axis points down or sideways)"
        return ""
    why = "; ".join(f"cannot command {axis}" + (f" apart from {' and '.join(tied)}" if tied
                                                  else "") for axis, tied in missing)
    why += f" (the rotors' effectiveness has rank {rank} of 4"
    spins = {r.spin_z for r in v.rotors}
    if any(axis == "yaw" for axis, _ in missing) and len(spins) == 1:
        way = "cw" if spins == {1.0} else "ccw"
        why += f": every rotor spins {way}, and a yaw torque needs rotors of both spins"
    return why + ")"


@dataclass(frozen=True, slots=True)
class Authority:
    """In one medium, every rotor at its speed limit there: the largest collective thrust (N,
    body up), the smallest of the largest torques each way about each axis (N m), and the
    hover fraction (the net weight over that thrust, or for a hull that floats its net buoyancy
    over the thrust downwards; over 1: it cannot hold its height or depth)."""

    medium: str
    thrust_n: float
    roll_nm: float
    pitch_nm: float
    yaw_nm: float
    hover_fraction: float


def authority(v: Vehicle, medium: str) -> Authority:
    """The vehicle's authority in 'air' or 'water' (each rotor wholly in it)."""
    val = v.values
    water = medium == "water"
    rho = val["rho_water_kg_m3"] if water else val["rho_air_kg_m3"]
    w2 = np.array([(r.type.omega_max_water_rad_s if water else r.type.omega_max_air_rad_s) ** 2
                   for r in v.rotors])
    b = matrix(v.rotors) * rho * w2  # each column at its rotor's top speed
    pos, neg = np.clip(b, 0.0, None).sum(axis=1), -np.clip(b, None, 0.0).sum(axis=1)
    torque = np.minimum(pos, neg)
    g = val["g_water_m_s2"] if water else val["g_air_m_s2"]
    weight = v.values["mass_kg"] * g  # net: negative for a hull that floats
    hold = pos[0] if weight >= 0.0 else neg[0]  # a floating one must be pushed down
    return Authority(medium, float(pos[0]), float(torque[1]), float(torque[2]),
                     float(torque[3]), float(abs(weight) / hold) if hold > 0.0 else float("inf"))
