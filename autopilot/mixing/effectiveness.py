"""Control effectiveness of each rotor, per unit of omega^2, in the medium it is in now.

thrust along -z body: K_T rho_i; roll torque: -y_i K_T rho_i; pitch torque: x_i K_T rho_i;
yaw torque: -spin_z_i K_Q rho_i (a CCW rotor's reaction yaws the body clockwise, +z FRD).
The density ratio water/air is 816, so the same omega means 816 times the thrust in water:
the matrix is rebuilt every tick from each rotor's density.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from autopilot.mixing.geometry import RotorGeometry


@dataclass(frozen=True, slots=True)
class Effectiveness:
    """Rows of the 4 x n effectiveness matrix (N or N m per rad^2/s^2), motor order."""

    thrust: tuple[float, ...]
    roll: tuple[float, ...]
    pitch: tuple[float, ...]
    yaw: tuple[float, ...]

    def rows(self) -> tuple[tuple[float, ...], ...]:
        return self.thrust, self.roll, self.pitch, self.yaw


def effectiveness(geometry: Sequence[RotorGeometry], k_t_m4: float, k_q_m5: float,
                  rho_kg_m3: Sequence[float]) -> Effectiveness:
    """The effectiveness for rotor densities rho_kg_m3 (one per rotor, motor order)."""
    kt = [k_t_m4 * rho for rho in rho_kg_m3]
    return Effectiveness(
        thrust=tuple(kt),
        roll=tuple(-g.y_m * k for g, k in zip(geometry, kt, strict=True)),
        pitch=tuple(g.x_m * k for g, k in zip(geometry, kt, strict=True)),
        yaw=tuple(-g.spin_z * k_q_m5 * rho for g, rho in zip(geometry, rho_kg_m3, strict=True)),
    )
