"""The media a rotor or the vehicle can be in, as every process names them.

A rotor is in AIR or WATER; the vehicle is in AIR (no rotor wet), CROSSING (some wet) or WATER
(all wet). MEDIUM_NUMBER is the value of the NAMED_VALUE_INT "MEDIUM" telemetry.
"""

from __future__ import annotations

AIR, CROSSING, WATER = "air", "crossing", "water"
MEDIUM_NUMBER = {AIR: 0, CROSSING: 1, WATER: 2}
MEDIUM_NAME = {n: name for name, n in MEDIUM_NUMBER.items()}


def of_rotors(wet: list[bool] | tuple[bool, ...]) -> str:
    """The vehicle's medium from its rotors' wet states."""
    return WATER if all(wet) else (CROSSING if any(wet) else AIR)
