"""Every mode entered and left over UDP: the real hauv-autopilot and hauv-sim in lockstep, and a
pymavlink ground station sending what MAVProxy and QGC send (COMMAND_LONG, SET_MODE,
MANUAL_CONTROL, SET_POSITION_TARGET_LOCAL_NED) and checking the autopilot's own telemetry."""

import math
import os
import signal
import subprocess
import sys

import pytest
from pymavlink.dialects.v20 import common as mav

from hauv.modes import MODES, mode
from sim.truthlog import read
from sitl.launcher import free_udp_port
from tests.helpers.udpgcs import Gcs

pytestmark = pytest.mark.sitl


def test_every_mode_entered_and_left_over_udp(tmp_path):
    sim_port, gcs_port = free_udp_port(), free_udp_port()
    mission = tmp_path / "m.yaml"
    mission.write_text("mission:\n  - loiter: {seconds: 1}\n")
    ap = subprocess.Popen([sys.executable, "-m", "autopilot.cli",
                           "--no-default-outs", "--sim",
                           f"udpin:127.0.0.1:{sim_port}", "--out", f"udp:127.0.0.1:{gcs_port}",
                           "--mission", str(mission)], stderr=subprocess.PIPE, text=True)
    sim = None
    outs = {}
    gcs = Gcs(gcs_port)
    seen = []
    try:
        sim = subprocess.Popen([sys.executable, "-m", "sim.cli", "--autopilot",
                                f"127.0.0.1:{sim_port}", "--speedup", "0", "--seed", "4",
                                "--duration", "400", "--log", str(tmp_path / "truth.csv")],
                               stderr=subprocess.PIPE, text=True)
        gcs.wait(lambda: gcs.t() > 1.5, 30.0, "telemetry after boot")
        assert gcs.last["HEARTBEAT"].autopilot == mav.MAV_AUTOPILOT_GENERIC
        gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        gcs.wait(gcs.armed, 5.0, "armed in the heartbeat")
        gcs.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, 1.0)
        seen.append("GUIDED")
        gcs.wait(lambda: abs(gcs.up() - 1.0) < 0.1, 30.0, "takeoff to 1 m")
        gcs.command(mav.MAV_CMD_NAV_LAND)
        seen.append("LAND")
        gcs.wait(lambda: not gcs.armed(), 60.0, "landed and disarmed")
        gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, want=mav.MAV_RESULT_DENIED)  # in LAND
        gcs.set_mode("GUIDED")
        gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        gcs.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 1.5)
        gcs.wait(lambda: abs(gcs.up() - 1.5) < 0.1, 30.0, "takeoff to 1.5 m")
        t0 = gcs.t()
        gcs.wait(lambda: gcs.t() > t0 + 3.0, 30.0, "settling")
        p0 = gcs.last["LOCAL_POSITION_NED"]
        gcs.wait(lambda: gcs.t() > t0 + 7.0, 30.0, "hovering")  # hover: position and height
        p1 = gcs.last["LOCAL_POSITION_NED"]
        # held on GPS whose error wanders 0.2 m in 4 s (0.3 m, correlated over 20 s)
        assert math.hypot(p1.x - p0.x, p1.y - p0.y) < 0.5 and abs(p1.z + 1.5) < 0.1
        for name, stick in (("POSHOLD", dict(y=500)), ("ALT_HOLD", dict(z=900)),
                            ("STABILIZE", dict(z=500))):
            gcs.set_mode(name)
            seen.append(name)
            p0 = gcs.last["LOCAL_POSITION_NED"]
            gcs.sticks(1.5, **stick)
            p1 = gcs.last["LOCAL_POSITION_NED"]
            if name == "POSHOLD":
                assert p1.y - p0.y > 0.3  # right stick: east
            if name == "ALT_HOLD":
                assert p0.z - p1.z > 0.3  # throttle up: climbs
        gcs.set_mode("GUIDED")
        gcs.conn.mav.set_position_target_local_ned_send(0, 1, 1, mav.MAV_FRAME_LOCAL_NED,
                                                        0b110111111000, 6.0, 0.0, -1.0,
                                                        0, 0, 0, 0, 0, 0, 0, 0)
        gcs.wait(lambda: math.hypot(gcs.last["LOCAL_POSITION_NED"].x - 6.0,
                                    gcs.last["LOCAL_POSITION_NED"].y) < 0.5, 60.0, "goto")
        gcs.set_mode("DIVE")
        seen.append("DIVE")
        gcs.wait(lambda: gcs.last["HEARTBEAT"].custom_mode == mode("DEPTH_HOLD").number, 90.0,
                 "DIVE ending in DEPTH_HOLD")
        seen.append("DEPTH_HOLD")
        assert abs(gcs.up() + 1.35) < 0.2
        assert gcs.last["NAMED_VALUE_INT"] is not None
        t0 = gcs.t()
        gcs.wait(lambda: gcs.t() > t0 + 3.0, 30.0, "holding depth")
        assert abs(gcs.up() + 1.35) < 0.15  # DEPTH_HOLD keeps the dive's 1.35 m
        gcs.set_mode("CRUISE")
        seen.append("CRUISE")
        t0 = gcs.t()
        depths = []
        gcs.wait(lambda: gcs.t() > t0 + 10.0, 60.0, "cruising",
                 each=lambda: depths.append(-gcs.up()))
        print(f"depth while cruising: {min(depths):.3f} to {max(depths):.3f} m")
        assert all(abs(d - 1.35) <= 0.15 for d in depths)  # the estimate: held in closed loop
        assert 65.0 <= -math.degrees(gcs.last["ATTITUDE"].pitch) <= 75.0
        gcs.set_mode("DEPTH_HOLD")
        gcs.wait(lambda: abs(gcs.last["ATTITUDE"].pitch) < math.radians(5), 60.0, "upright")
        gcs.set_mode("SURFACE")
        seen.append("SURFACE")
        gcs.wait(lambda: abs(gcs.up() + 0.3) < 0.1, 60.0, "at the surface")
        gcs.set_mode("BREACH")
        seen.append("BREACH")
        gcs.wait(lambda: gcs.last["HEARTBEAT"].custom_mode == mode("POSHOLD").number, 60.0,
                 "BREACH ending in POSHOLD")
        gcs.wait(lambda: abs(gcs.up() - 1.5) < 0.15, 10.0, "POSHOLD at the breach altitude")
        gcs.command(mav.MAV_CMD_MISSION_START)
        seen.append("AUTO")
        gcs.wait(lambda: gcs.last["HEARTBEAT"].custom_mode == mode("AUTO").number, 5.0, "AUTO")
        gcs.command(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)
        seen.append("RTL")
        gcs.wait(lambda: not gcs.armed(), 120.0, "RTL landing on the pad")
        pos = gcs.last["LOCAL_POSITION_NED"]
        assert math.hypot(pos.x, pos.y) < 1.5 and abs(pos.z + 0.23) < 0.1
        # refused with a reason, and the mode kept
        gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                    mode("CRUISE").number, want=mav.MAV_RESULT_DENIED)
        gcs.wait(lambda: "CRUISE: not available in the air" in gcs.texts, 2.0, "the reason")
        gcs.command(31999, want=mav.MAV_RESULT_UNSUPPORTED)
        assert set(seen) == {m.name for m in MODES}
    finally:
        for p in (sim, ap):
            if p is not None and p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
        for p in (sim, ap):
            if p is not None:
                try:
                    outs[p.pid] = p.communicate(timeout=30)[1]
                except subprocess.TimeoutExpired:
                    os.kill(p.pid, signal.SIGKILL)
                    p.communicate()
        print(*outs.values(), sep="\n")
        gcs.conn.close()
    assert ap.returncode == 0
    # the truth agrees: standing on the 2 m pad (a landing that met the water was retried)
    truth = read(tmp_path / "truth.csv")
    assert abs(truth["up_m"][-1] - 0.228) < 0.01
    assert max(abs(truth["n_m"][-1]), abs(truth["e_m"][-1])) < 1.0
