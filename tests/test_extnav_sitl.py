"""A companion computer on the API port of a running `hauv-sitl` (both processes, at twice real
time: the companion's 20 Hz of wall time are 10 Hz of the vehicle's, as a DVL's): under water,
where GPS is gone, it sends ODOMETRY (local NED position and velocity) from the simulator's
truth plus noise, 0.8 m north of it (a companion whose frame is off, so that what it moves is
plain); the vehicle's estimate follows it, says the source is in use, and when the companion
stops says it is dropped."""

import math
import socket
import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import development as mav

from sitl.harness import last_row
from tests.helpers.sitlproc import Sitl, dive_mission
from tests.helpers.udpgcs import Gcs

pytestmark = [pytest.mark.sitl]

OFFSET_N_M = 0.8
NAN = math.nan


@pytest.fixture
def sitl(tmp_path):
    mission = dive_mission(tmp_path, loiter_s=50.0)  # as long on the wall clock as 25 s at 1x
    s = Sitl(tmp_path / "logs", "--mission", str(mission), speedup=2.0)
    s.lines.expect(r"uploaded 5 items", 30)
    yield s
    s.close()


def test_a_companion_odometry_moves_the_estimate_and_is_dropped_when_it_stops(sitl):
    gcs = Gcs(sitl.ports.gcs)
    # on the API port as MAVSDK is: bound there, answering where the vehicle sends from
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", sitl.ports.api))
    sock.settimeout(20.0)
    vehicle = sock.recvfrom(65535)[1]
    sock.setblocking(False)
    companion = mav.MAVLink(None, srcSystem=1, srcComponent=197)  # a VIO's component
    truth_csv = next(sitl.log_dir.glob("*-truth.csv"))
    rng = np.random.default_rng(3)
    gcs.wait(lambda: "HEARTBEAT" in gcs.last and "ATTITUDE" in gcs.last, 20, "telemetry")
    gcs.wait_armable()
    gcs.command(mav.MAV_CMD_MISSION_START)
    gcs.wait(lambda: (last_row(truth_csv) or {"up_m": 0.0})["up_m"] < -0.9, 60, "the dive")
    sent = [0]

    def send() -> None:  # 20 Hz of wall time, unstamped (time 0: taken as of its arrival)
        row = last_row(truth_csv)
        if row is None:
            return
        pc = [0.05 ** 2 if i in (0, 6, 11) else NAN for i in range(21)]
        vc = [0.03 ** 2 if i in (0, 6, 11) else NAN for i in range(21)]
        n, e = row["n_m"] + OFFSET_N_M + rng.normal(0, 0.05), row["e_m"] + rng.normal(0, 0.05)
        msg = mav.MAVLink_odometry_message(
            0, mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_LOCAL_NED, n, e, -row["up_m"], [NAN] * 4,
            row["vn_m_s"] + rng.normal(0, 0.03), row["ve_m_s"] + rng.normal(0, 0.03),
            -row["vu_m_s"], NAN, NAN, NAN, pc, vc, 0, mav.MAV_ESTIMATOR_TYPE_VIO, 90)
        sock.sendto(msg.pack(companion), vehicle)
        sent[0] += 1
        time.sleep(0.05)

    gcs.wait(lambda: any("ODOMETRY 1/197 in use" in t for t in gcs.texts), 10,
             "the source in use", each=send)
    errs = []

    def follows() -> bool:
        send()
        row, lp = last_row(truth_csv), gcs.last.get("LOCAL_POSITION_NED")
        if row is None or lp is None:
            return False
        errs.append((lp.x - row["n_m"], lp.y - row["e_m"]))
        return len(errs) > 40 and all(abs(dn - OFFSET_N_M) < 0.25 and abs(de) < 0.25
                                      for dn, de in errs[-20:])

    gcs.wait(follows, 20, "the estimate following the companion")
    # dropped after the gate's time on the sim clock (the text says it; a loaded machine
    # stretches the wall time, so the wait is only a bound)
    gcs.wait(lambda: any("ODOMETRY 1/197 dropped" in t for t in gcs.texts), 10, "the drop")
    said = "".join(gcs.texts)  # a text over 50 bytes comes in chunks
    # its odometry holds a position: twice EV_POS_MAX_AGE_S
    assert "ODOMETRY 1/197 dropped: nothing accepted for 2 s" in said, gcs.texts
    assert (last_row(truth_csv) or {"up_m": 0.0})["up_m"] < -0.5  # all of it under water
    sock.close()
    print(f"sent {sent[0]}, last error north {errs[-1][0]:.2f} m, east {errs[-1][1]:.2f} m")
