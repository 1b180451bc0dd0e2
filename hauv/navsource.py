"""The horizontal navigation sources the estimate uses, as every process names them.

NAMED_VALUE_INT "NAVSRC" carries them as bits (the autopilot sets them, autopilot.link.navstatus;
ground stations name them with `words`):

  GPS             a GPS fix fused within the last second
  VELOCITY_AID    an external velocity (a DVL, a companion's odometry) fused lately
  POSITION_AID    an external position (an acoustic fix, a companion's position) fused lately
  DEAD_RECKONING  none of those, and the position is still valid (under water, DR_MAX_S)
  STANDBY         an external aid is checked and held back: GPS has priority

0: no source, and the position is not valid.
"""

from __future__ import annotations

NAME = "NAVSRC"
GPS, VELOCITY_AID, POSITION_AID, DEAD_RECKONING, STANDBY = 1, 2, 4, 8, 16
AIDS = ((GPS, "gps"), (VELOCITY_AID, "dvl"), (POSITION_AID, "acoustic"))


def words(bits: int | None) -> str:
    """The sources in words: "gps", "dvl", "acoustic", "dvl+acoustic", "dead reckoning",
    "none" (no valid position); "?" for None (a vehicle that sends no NAVSRC); an aid held
    on standby adds "(aid on standby)"."""
    if bits is None:
        return "?"
    used = "+".join(name for bit, name in AIDS if bits & bit)
    if not used:
        used = "dead reckoning" if bits & DEAD_RECKONING else "none"
    return used + (" (aid on standby)" if bits & STANDBY else "")
