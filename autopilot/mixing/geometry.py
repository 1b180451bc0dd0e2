"""The X8 frame as data: where each rotor is and which way it spins (body FRD, motor order).

Built from params/vehicle.yaml's rotor table (PX4 octa_cox = ArduPilot OCTAQUAD X order), arm
length and column gap, the autopilot's own reading of the declarations the simulator also uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import params


@dataclass(frozen=True, slots=True)
class RotorGeometry:
    """One rotor: hub in body FRD (m); spin_z -1 for CCW seen from above (+1 CW); layer."""

    x_m: float
    y_m: float
    z_m: float
    spin_z: float
    upper: bool


def x8_geometry(values: dict[str, Any] | None = None,
                rows: list[dict[str, Any]] | None = None) -> tuple[RotorGeometry, ...]:
    """The rotors in motor order, from declared values (default: params/vehicle.yaml)."""
    if values is None:
        values = {name: d.value for name, d in params.load("vehicle").items()}
    if rows is None:
        rows = params.load_table("vehicle", "rotors")
    d, gap, arm_z = values["arm_length_m"], values["column_gap_m"], values["arm_z_m"]
    out = []
    for row in sorted(rows, key=lambda r: r["index"]):
        a = math.radians(row["arm_angle_deg"])
        upper = row["layer"] == "upper"
        out.append(RotorGeometry(d * math.cos(a), d * math.sin(a),
                                 arm_z - gap / 2 if upper else arm_z + gap / 2,
                                 -1.0 if row["spin"] == "ccw" else 1.0, upper))
    return tuple(out)
