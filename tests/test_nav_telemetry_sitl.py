"""What the estimate uses, as a ground station sees it from a running `hauv-sitl` (both
processes, real time): under water, where GPS is gone, a companion on the API port sends a
DVL's messages made from the simulator's truth (ODOMETRY with a body velocity and no position,
DISTANCE_SENSOR down with the range to the floor); `hauv-gcs status`, on an --out port, says
`nav dvl` with the height above the floor while it sends, and `nav dead reckoning` without a
floor once it has stopped; ESTIMATOR_STATUS says the horizontal velocity is aided, then not."""

from __future__ import annotations

import math
import socket
import threading

import pytest
from pymavlink.dialects.v20 import development as mav

from sitl.harness import last_row
from sitl.launcher import free_udp_port
from tests.helpers.gcsmain import gcs_main
from tests.helpers.sitlproc import Sitl, dive_mission
from tests.helpers.udpgcs import Gcs

pytestmark = [pytest.mark.sitl]

NAN = math.nan


@pytest.fixture
def sitl(tmp_path):
    mission = dive_mission(tmp_path)
    port = free_udp_port()
    s = Sitl(tmp_path / "logs", "--mission", str(mission), "--out", f"udp:127.0.0.1:{port}",
             speedup=1.0)
    s.lines.expect(r"uploaded 5 items", 30)
    s.status_url = f"udpin:127.0.0.1:{port}"
    yield s
    s.close()


class Companion:
    """A DVL on the API port, from the truth log's last row: the body velocity at 20 Hz (of
    wall time, unstamped: taken as of its arrival) and the range to the floor below the CG,
    on a thread until stopped."""

    def __init__(self, sitl: Sitl) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", sitl.ports.api))  # as MAVSDK is: where the vehicle sends
        self.sock.settimeout(20.0)
        self.vehicle = self.sock.recvfrom(65535)[1]
        self.truth = next(sitl.log_dir.glob("*-truth.csv"))
        self.mav = mav.MAVLink(None, srcSystem=1, srcComponent=197)
        self.stop = threading.Event()
        self.sent = 0
        self.thread: threading.Thread | None = None

    def start(self) -> None:
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stop.wait(0.05):
            row = last_row(self.truth)
            if row is None:
                continue
            yaw = math.radians(row["yaw_deg"])  # level enough under water: yaw only
            vn, ve = row["vn_m_s"], row["ve_m_s"]
            fwd, right = vn * math.cos(yaw) + ve * math.sin(yaw), -vn * math.sin(yaw) + \
                ve * math.cos(yaw)
            vc = [0.03 ** 2 if i in (0, 6, 11) else NAN for i in range(21)]
            odo = mav.MAVLink_odometry_message(
                0, mav.MAV_FRAME_LOCAL_FRD, mav.MAV_FRAME_BODY_FRD, NAN, NAN, NAN, [NAN] * 4,
                fwd, right, -row["vu_m_s"], NAN, NAN, NAN, [NAN] * 21, vc, 0,
                mav.MAV_ESTIMATOR_TYPE_VIO, 90)
            above_m = row["floor_depth_m"] + row["up_m"]
            rng = mav.MAVLink_distance_sensor_message(
                0, 5, 5000, round(above_m * 100), mav.MAV_DISTANCE_SENSOR_ULTRASOUND, 0,
                mav.MAV_SENSOR_ROTATION_PITCH_270, 4)
            self.sock.sendto(odo.pack(self.mav) + rng.pack(self.mav), self.vehicle)
            self.sent += 1

    def close(self) -> None:
        self.stop.set()
        if self.thread is not None:
            self.thread.join(timeout=5.0)
        self.sock.close()


def nav_line(sitl: Sitl) -> str:
    """hauv-gcs status's nav line (the command run in process, on the --out port)."""
    r = gcs_main("--connect", sitl.status_url, "--timeout", "10", "status")
    assert r.returncode == 0, r.stdout + r.stderr
    return next(line for line in r.stdout.splitlines() if line.startswith("nav "))


def test_hauv_gcs_status_names_the_dvl_while_it_sends_and_dead_reckoning_after(sitl):
    gcs = Gcs(sitl.ports.gcs)
    companion = Companion(sitl)
    try:
        gcs.wait(lambda: "HEARTBEAT" in gcs.last and "ATTITUDE" in gcs.last, 20, "telemetry")
        gcs.wait_armable()
        gcs.command(mav.MAV_CMD_MISSION_START)
        gcs.wait(lambda: (last_row(companion.truth) or {"up_m": 0.0})["up_m"] < -0.9, 60,
                 "the dive")
        assert nav_line(sitl) == "nav dead reckoning"  # GPS gone, nothing else yet
        companion.start()
        gcs.wait(lambda: any("ODOMETRY 1/197 in use" in t for t in gcs.texts), 10,
                 "the DVL in use")
        line = nav_line(sitl)
        row = last_row(companion.truth)
        above_m = row["floor_depth_m"] + row["up_m"]
        prefix, _, rest = line.partition(", ")
        assert prefix == "nav dvl" and rest.endswith(" m above the floor"), line
        assert abs(float(rest.split()[0]) - above_m) < 0.15, (line, above_m)
        gcs.wait(lambda: gcs.last["ESTIMATOR_STATUS"].flags & mav.ESTIMATOR_VELOCITY_HORIZ
                 and gcs.last["ESTIMATOR_STATUS"].flags & mav.ESTIMATOR_POS_VERT_AGL, 5,
                 "ESTIMATOR_STATUS: velocity aided, the floor seen")
        companion.stop.set()
        gcs.wait(lambda: any("ODOMETRY 1/197 dropped" in t for t in gcs.texts), 5, "the drop")
        assert nav_line(sitl) == "nav dead reckoning"
        gcs.wait(lambda: not gcs.last["ESTIMATOR_STATUS"].flags
                 & (mav.ESTIMATOR_VELOCITY_HORIZ | mav.ESTIMATOR_POS_VERT_AGL), 5,
                 "ESTIMATOR_STATUS: nothing aiding")
        assert (last_row(companion.truth) or {"up_m": 0.0})["up_m"] < -0.5  # all under water
        assert companion.sent > 10
    finally:
        companion.close()
        gcs.conn.close()
