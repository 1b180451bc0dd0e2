"""The UDP port plan of a SITL instance, as PX4 and ArduPilot SITL number theirs.

Instance N (0-99), all on 127.0.0.1:
  simulator  4560 + 10 N   (PX4's simulator port; hauv-autopilot listens)
  GCS        14550 + 10 N  (QGroundControl, MAVProxy; the vehicle sends there)
  API        14540 + N for N < 10, as PX4's MAVSDK ports; 15540 + N from N = 10, past the
             last GCS port (15540), since 14540 + N would be instance (N - 10) / 10's GCS port
             at N = 10, 20, ... (the vehicle sends there)
No port of one instance is any port of another.
"""

from __future__ import annotations

from dataclasses import dataclass

HOST = "127.0.0.1"
SIM_BASE, GCS_BASE, API_BASE = 4560, 14550, 14540
STRIDE = 10
MAX_INSTANCE = 99
API_HIGH_BASE = GCS_BASE + STRIDE * MAX_INSTANCE  # instances 10-99: 15550-15639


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
        n = self.instance
        return API_BASE + n if n < STRIDE else API_HIGH_BASE + n
