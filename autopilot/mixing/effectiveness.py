"""Control effectiveness of each rotor, per unit of omega^2, in the medium it is in now.

Rotor i at hub r_i, thrust axis a_i (unit, body FRD), spin_z_i, with K_T and K_Q of its type,
in density rho_i: thrust along body up -a_z K_T rho_i; torque K_T rho_i (r_i x a_i) + K_Q
rho_i spin_z_i a_i (vehicles.authority.column's convention). For the default axis (body up)
that is thrust K_T rho_i, roll -y_i K_T rho_i, pitch x_i K_T rho_i and yaw -spin_z_i K_Q rho_i
(a CCW rotor's reaction yaws the body clockwise, +z FRD), computed as exactly that. The
density ratio water/air is 816, so the same omega means 816 times the thrust in water: the
matrix is made for each set of rotor densities met (the loop keeps them).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from autopilot.mixing.geometry import UP, RotorGeometry


@dataclass(frozen=True, slots=True)
class Effectiveness:
    """Rows of the 4 x n effectiveness matrix (N or N m per rad^2/s^2), motor order."""

    thrust: tuple[float, ...]
    roll: tuple[float, ...]
    pitch: tuple[float, ...]
    yaw: tuple[float, ...]

    def rows(self) -> tuple[tuple[float, ...], ...]:
        return self.thrust, self.roll, self.pitch, self.yaw


def effectiveness(geometry: Sequence[RotorGeometry], rho_kg_m3: Sequence[float]
                  ) -> Effectiveness:
    """The effectiveness for rotor densities rho_kg_m3 (one per rotor, motor order)."""
    thrust, roll, pitch, yaw = [], [], [], []
    for g, rho in zip(geometry, rho_kg_m3, strict=True):
        x, y, z, s = g.x_m, g.y_m, g.z_m, g.spin_z
        k = g.k_t_m4 * rho
        if g.axis_frd == UP:  # body up: the terms that are not zero, as they always were
            thrust.append(k)
            roll.append(-y * k)
            pitch.append(x * k)
            yaw.append(-s * g.k_q_m5 * rho)
            continue
        ax, ay, az = g.axis_frd
        q = s * g.k_q_m5 * rho
        thrust.append(-az * k)
        roll.append((y * az - z * ay) * k + q * ax)
        pitch.append((z * ax - x * az) * k + q * ay)
        yaw.append((x * ay - y * ax) * k + q * az)
    return Effectiveness(tuple(thrust), tuple(roll), tuple(pitch), tuple(yaw))
