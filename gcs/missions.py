"""The mission protocol, as a ground station speaks it to one vehicle (a connected
gcs.client.Vehicle, `v`): upload with its resends, download item by item, clear."""

from __future__ import annotations

import time
from collections.abc import Callable

from pymavlink.dialects.v20 import development as mav

from gcs.errors import GcsError
from hauv import mission as msn


def mission_result_name(result: int) -> str:
    e = mav.enums["MAV_MISSION_RESULT"]
    return e[result].name if result in e else str(result)


class Missions:
    """The mission on the vehicle `v` (gcs.client.Vehicle), sent and read over its link."""

    def __init__(self, v) -> None:
        self.v = v

    def upload(self, items: list[msn.MissionItem] | tuple[msn.MissionItem, ...],
               progress: Callable[[int, int], None] | None = None,
               seq0_current: bool = False) -> None:
        """The mission protocol, seq k the items[k], seq 0 flagged current if asked (a WPL
        file's home line, as MAVProxy sends it); GcsError naming the MAV_MISSION_RESULT and
        the vehicle's reason if refused."""
        seen, n = len(self.v.texts), len(items)
        sent: set[int] = set()
        self.v.last.pop("MISSION_ACK", None)
        self.v.last.pop("MISSION_REQUEST_INT", None)
        self.v.last.pop("MISSION_REQUEST", None)

        def next_request():
            if "MISSION_ACK" in self.v.last:
                return None
            for key in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
                r = self.v.last.pop(key, None)
                if r is not None:
                    return r
            return None

        self.v.wait(lambda: "MISSION_REQUEST_INT" in self.v.last or "MISSION_REQUEST" in self.v.last
                    or "MISSION_ACK" in self.v.last, "the first mission request",
                    each=lambda: self.v.conn.mav.mission_count_send(*self.v.ids, n, 0))
        deadline = time.monotonic() + self.v.timeout_s + 0.05 * n

        def send_item(seq: int) -> None:
            it = items[seq]
            self.v.conn.mav.mission_item_int_send(
                *self.v.ids, seq, it.frame, it.command, int(seq == 0 and seq0_current),
                int(it.autocontinue), it.param1,
                it.param2, it.param3, it.param4, round(it.lat_deg * 1e7),
                round(it.lon_deg * 1e7), it.alt_m, 0)

        last_seq, last_at = None, time.monotonic()
        while "MISSION_ACK" not in self.v.last:
            req = next_request()
            if req is None:
                now = time.monotonic()
                if now > deadline:
                    raise GcsError(f"mission upload timed out on {self.v.url}", 3)
                if now - last_at > self.v.resend_s:  # silence: the item or final ACK was lost
                    if last_seq is None:
                        self.v.conn.mav.mission_count_send(*self.v.ids, n, 0)
                    else:
                        send_item(last_seq)
                    last_at = now
                self.v.pump(0.05, first=True)
                continue
            if not 0 <= req.seq < n:
                continue
            send_item(req.seq)
            last_seq, last_at = req.seq, time.monotonic()
            sent.add(req.seq)
            if progress:
                progress(len(sent), n)
        ack = self.v.last["MISSION_ACK"]
        if ack.type != mav.MAV_MISSION_ACCEPTED:
            self.v.pump(0.1)
            why = [t for t in self.v.texts[seen:] if "Mission" in t or "Signing" in t]
            raise GcsError(f"mission refused: {mission_result_name(ack.type)}"
                           + (f": {why[-1]}" if why else ""))

    def download(self) -> list[msn.MissionItem]:
        """The mission as the wire numbers it (a home slot, if it was uploaded with one,
        included: see hauv.missionfile.split_home)."""
        self.v.last.pop("MISSION_COUNT", None)
        self.v.wait(lambda: "MISSION_COUNT" in self.v.last, "the mission count",
                    each=lambda: self.v.conn.mav.mission_request_list_send(*self.v.ids, 0))
        n = self.v.last["MISSION_COUNT"].count
        got: dict[int, object] = {}

        def take(m) -> None:
            if m.get_type() == "MISSION_ITEM_INT":
                got[m.seq] = m

        self.v.listeners.append(take)
        try:
            for seq in range(n):
                self.v.wait(lambda s=seq: s in got, f"mission item {seq}",
                            each=lambda s=seq: self.v.conn.mav.mission_request_int_send(
                                *self.v.ids, s, 0))
        finally:
            self.v.listeners.remove(take)
        self.v.conn.mav.mission_ack_send(*self.v.ids, mav.MAV_MISSION_ACCEPTED, 0)
        return [msn.MissionItem(m.command, m.frame, m.param1, m.param2, m.param3, m.param4,
                                m.x * 1e-7, m.y * 1e-7, m.z, bool(m.autocontinue))
                for m in (got[s] for s in range(n))]

    def clear(self) -> None:
        self.v.last.pop("MISSION_ACK", None)
        self.v.wait(lambda: "MISSION_ACK" in self.v.last, "the ack of the clear",
                    each=lambda: self.v.conn.mav.mission_clear_all_send(*self.v.ids, 0))
        ack = self.v.last["MISSION_ACK"]
        if ack.type != mav.MAV_MISSION_ACCEPTED:
            self.v.pump(0.1)
            raise GcsError(f"mission clear refused: {mission_result_name(ack.type)}"
                           + (f": {self.v.texts[-1]}" if self.v.texts else ""))
