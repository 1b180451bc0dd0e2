"""A pymavlink ground station on a UDP port, as QGC or MAVProxy listens (udpin): it keeps the
latest message of each type and every STATUSTEXT, resends commands until acked, and waits on
conditions with timeouts (development dialect, which includes common)."""

import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import development as mav

from hauv import mission as msn
from hauv.modes import mode


class Gcs:
    """keep: message types of which every one is kept in `all` (the rest: the latest only)."""

    def __init__(self, port: int, keep: tuple[str, ...] = ()) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               source_component=190, dialect="development")
        self.last: dict[str, object] = {}
        self.texts: list[str] = []
        self.all: dict[str, list] = {k: [] for k in keep}
        self.ack_s: list[float] = []  # wall time from a command's first send to its ack

    def pump(self, seconds: float = 0.05) -> None:
        end = time.monotonic() + seconds
        while True:
            m = self.conn.recv_match(blocking=True, timeout=max(0.0, end - time.monotonic()))
            if m is None:
                return
            self.last[m.get_type()] = m
            if m.get_type() in self.all:
                self.all[m.get_type()].append(m)
            if m.get_type() == "STATUSTEXT":
                self.texts.append(m.text)
            if time.monotonic() >= end:
                return

    def wait(self, cond, timeout_s: float, what: str, each=None) -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if each:
                each()
            self.pump(0.02)
            try:
                if cond():
                    return
            except (KeyError, AttributeError):
                pass
        raise AssertionError(f"timed out waiting for {what}; last texts: {self.texts[-5:]}")

    def command(self, cmd: int, *p: float, want: int = mav.MAV_RESULT_ACCEPTED) -> None:
        """COMMAND_LONG, resent every 0.5 s until acked (UDP), as a GCS does; the ack's
        result must be `want`."""
        p = [*p, *([0.0] * (7 - len(p)))]
        t0 = time.monotonic()
        for _ in range(20):
            self.last.pop("COMMAND_ACK", None)
            self.conn.mav.command_long_send(1, 1, cmd, 0, *p)
            try:
                self.wait(lambda: self.last["COMMAND_ACK"].command == cmd, 0.5, "ack")
                break
            except AssertionError:
                continue
        self.ack_s.append(time.monotonic() - t0)
        ack = self.last["COMMAND_ACK"]
        assert ack.result == want, (cmd, p[0], ack.result, self.ack_s, self.texts[-3:])

    def set_mode(self, name: str) -> None:
        number = mode(name).number
        self.conn.mav.set_mode_send(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)
        self.wait(lambda: self.last["HEARTBEAT"].custom_mode == number, 5.0, f"mode {name}")

    def up(self) -> float:
        return -self.last["LOCAL_POSITION_NED"].z

    def t(self) -> float:
        return self.last["ATTITUDE"].time_boot_ms / 1000.0

    def sticks(self, seconds_sim: float, x=0, y=0, z=500, r=0) -> None:
        t_end = self.t() + seconds_sim
        self.wait(lambda: self.t() >= t_end, 60.0, "sticks",
                  each=lambda: self.conn.mav.manual_control_send(1, x, y, z, r, 0))

    def wait_armable(self, timeout_s: float = 20.0) -> None:
        """Until SYS_STATUS says the vehicle would arm (its PREARM_CHECK bit healthy, MAVSDK's
        is_armable), as a ground station waits before it arms or starts a mission."""
        self.wait(lambda: self.last["SYS_STATUS"].onboard_control_sensors_health
                  & mav.MAV_SYS_STATUS_PREARM_CHECK, timeout_s, "the pre-arm checks")

    def armed(self) -> bool:
        return bool(self.last["HEARTBEAT"].base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)


def upload(gcs: Gcs, items: list[msn.MissionItem]) -> int:
    """The MAVLink mission upload as a GCS makes it; the MISSION_ACK's type."""
    gcs.last.pop("MISSION_ACK", None)
    gcs.conn.mav.mission_count_send(1, 1, len(items), 0)
    answered: set[int] = set()
    for _ in range(10 * len(items)):
        gcs.wait(lambda: "MISSION_ACK" in gcs.last or (
            "MISSION_REQUEST_INT" in gcs.last
            and gcs.last["MISSION_REQUEST_INT"].seq not in answered), 3, "a request")
        if "MISSION_ACK" in gcs.last:
            return gcs.last["MISSION_ACK"].type
        seq = gcs.last["MISSION_REQUEST_INT"].seq
        it = items[seq]
        gcs.conn.mav.mission_item_int_send(
            1, 1, seq, it.frame, it.command, 0, 1, it.param1, it.param2, it.param3, it.param4,
            round(it.lat_deg * 1e7), round(it.lon_deg * 1e7), it.alt_m, 0)
        answered.add(seq)
    raise AssertionError("the upload never ended")
