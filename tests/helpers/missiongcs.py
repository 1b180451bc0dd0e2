"""A pymavlink ground station for the mission protocol that resends on silence, and missions
whose items say which upload they came from."""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial

from pymavlink import mavutil

MISSION = mavutil.mavlink.MAV_MISSION_TYPE_MISSION
PHASES = ["after MISSION_COUNT", "after the first item", "after the last item", "after the ACK"]
Item = tuple[int, int, int, int, float]  # command, frame, x, y, z as the wire carries them


class MissionGcs:
    """A pymavlink ground station for the mission protocol; it resends on silence."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255,
                                               dialect="development")
        self.mav = self.conn.mav
        self.sent_last = False  # the last upload's last item went out

    def close(self) -> None:
        self.conn.close()

    def _wait(self, types: list[str], resend: Callable[[], None], what: str):
        """The next message of these types; resend() after each 0.3 s of silence (6 s in all)."""
        for _ in range(20):
            m = self.conn.recv_match(type=types, blocking=True, timeout=0.3)
            if m is not None:
                return m
            resend()
        raise AssertionError(f"no {what}")

    def download(self) -> list[Item]:
        ask = partial(self.mav.mission_request_list_send, 1, 1, MISSION)
        ask()
        count = self._wait(["MISSION_COUNT"], ask, "MISSION_COUNT").count
        items = []
        for seq in range(count):
            ask = partial(self.mav.mission_request_int_send, 1, 1, seq, MISSION)
            ask()
            while (m := self._wait(["MISSION_ITEM_INT"], ask, f"item {seq}")).seq != seq:
                pass
            items.append((m.command, m.frame, m.x, m.y, m.z))
        return items

    def upload(self, mission: list[Item], stop: str | None = None) -> bool:
        """Upload; True once ACCEPTED, False if stopped at `stop` (one of PHASES[:3])."""
        self.sent_last = False
        send = partial(self.mav.mission_count_send, 1, 1, len(mission), MISSION)
        send()
        if stop == PHASES[0]:
            return False
        while True:
            m = self._wait(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], send,
                           "an answer to the upload")
            if m.get_type() == "MISSION_ACK":
                if not self.sent_last:
                    continue  # a late repeat of the ACK of the upload before
                assert m.type == mavutil.mavlink.MAV_MISSION_ACCEPTED, m
                return True
            cmd, frame, x, y, z = mission[m.seq]
            send = partial(self.mav.mission_item_int_send, 1, 1, m.seq, frame, cmd, 0, 1, 0.0,
                           0.0, 0.0, math.nan, x, y, z, MISSION)
            send()
            self.sent_last |= m.seq == len(mission) - 1
            if (stop == PHASES[1] and m.seq == 0
                    or stop == PHASES[2] and m.seq == len(mission) - 1):
                return False


def mission_of(u: int, home: tuple[float, float]) -> list[Item]:
    """Upload u's mission: 1 to 5 waypoints (GLOBAL_RELATIVE_ALT_INT); every latitude encodes
    u, each longitude and altitude the item's index."""
    return [(16, 6, round((home[0] + 1e-5 * u) * 1e7), round((home[1] + 1e-5 * i) * 1e7),
             1.0 + 0.5 * i) for i in range(1 + u % 5)]
