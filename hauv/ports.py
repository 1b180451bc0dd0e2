"""The UDP port plan of a SITL instance, as PX4 and ArduPilot SITL number theirs.

Instance N (0-99) listens for its simulator on 4560 + 10 N (PX4's simulator port) and sends to
ground stations (QGroundControl, MAVProxy) on 14550 + 10 N and to APIs (MAVSDK) on
14540 + 10 N, all on 127.0.0.1.
"""

from __future__ import annotations

from dataclasses import dataclass

HOST = "127.0.0.1"
SIM_BASE, GCS_BASE, API_BASE = 4560, 14550, 14540
STRIDE = 10
MAX_INSTANCE = 99


@dataclass(frozen=True)
class Ports:
    """The ports of SITL instance `instance`."""

    instance: int = 0

    @property
    def sim(self) -> int:
        return SIM_BASE + STRIDE * self.instance

    @property
    def gcs(self) -> int:
        return GCS_BASE + STRIDE * self.instance

    @property
    def api(self) -> int:
        return API_BASE + STRIDE * self.instance
