"""The link failsafes on the real processes, timed on the wall clock: the simulator link cut
between hauv-sim and hauv-autopilot (lockstep), and a ground station that stops sending its
heartbeat. Each prints the time to detect."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import pytest
from pymavlink.dialects.v20 import development as mav

from sitl.launcher import free_udp_port
from tests.helpers.lossyproxy import LossyProxy
from tests.helpers.sitlproc import end
from tests.helpers.udpgcs import Gcs

pytestmark = pytest.mark.sitl


class Cut(LossyProxy):
    """A loopback relay between the sim (which sends to `port`) and the autopilot's sim port
    that can stop passing the sim's frames (`cut`); it keeps the autopilot's replies (wall
    time, message) as it passes them. Nothing is lost or repeated otherwise."""

    def __init__(self, target: tuple[str, int]) -> None:
        self.cut = False
        self.replies: list[tuple[float, object]] = []
        self._parser = mav.MAVLink(None)
        super().__init__(target, drop=0.0, dup=0.0)

    def _pass(self, sock: socket.socket, data: bytes, to: tuple[str, int]) -> None:
        if sock is self.back:  # the sim's frames, on their way to the autopilot
            if self.cut:
                return
        else:
            now = time.monotonic()
            for m in self._parser.parse_buffer(data) or []:
                if m.get_type() == "HIL_ACTUATOR_CONTROLS":
                    self.replies.append((now, m))
        super()._pass(sock, data, to)


def start(gcs_port: int, *ap_args: str) -> tuple[subprocess.Popen, int]:
    """hauv-autopilot on a free sim port, sending to the test's ground station."""
    sim_port = free_udp_port()
    ap = subprocess.Popen([sys.executable, "-m", "autopilot.cli",
                           "--no-default-outs", "--sim",
                           f"udpin:127.0.0.1:{sim_port}", "--out", f"udp:127.0.0.1:{gcs_port}",
                           *ap_args], stderr=subprocess.DEVNULL)
    return ap, sim_port


def sim_proc(port: int, speedup: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "sim.cli", "--autopilot", f"127.0.0.1:{port}",
                             "--speedup", speedup, "--seed", "5", "--duration", "300"],
                            stderr=subprocess.DEVNULL)


def first_after(items, t0: float, pred):
    return next((t for t, m in items if t >= t0 and pred(m)), None)


def test_sim_link_cut_stops_the_rotors_within_half_a_second_and_flying_resumes():
    gcs_port = free_udp_port()
    gcs = Gcs(gcs_port, keep=("HEARTBEAT", "STATUSTEXT"))
    ap, sim_port = start(gcs_port, "--height", "1.5")
    cut = Cut(("127.0.0.1", sim_port))
    sim = sim_proc(cut.port, "0")
    try:
        gcs.wait(lambda: gcs.up() > 1.4, 60.0, "the climb to 1.5 m")
        gcs.pump(0.3)
        n0 = len(gcs.all["HEARTBEAT"])
        t_cut = time.monotonic()
        cut.cut = True
        lost: list[float] = []

        def watch() -> None:
            for m in gcs.all["STATUSTEXT"]:
                if "simulator link lost" in m.text and not lost:
                    lost.append(time.monotonic())
        gcs.wait(lambda: lost, 3.0, "the simulator link lost", each=watch)
        stop = first_after(cut.replies, t_cut, lambda m: not any(m.controls) and m.mode == 0)
        assert stop is not None, "no stop command to the sim"
        gcs.wait(lambda: gcs.last["HEARTBEAT"].system_status == mav.MAV_STATE_EMERGENCY, 2.0,
                 "EMERGENCY in the heartbeat")
        hb = next(m for m in gcs.all["HEARTBEAT"][n0:]
                  if m.system_status == mav.MAV_STATE_EMERGENCY)
        assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED  # FS_SIM_ACTION 0: stays armed
        gyro = mav.MAV_SYS_STATUS_SENSOR_3D_GYRO  # sent on the wall clock while no frames come
        gcs.wait(lambda: not gcs.last["SYS_STATUS"].onboard_control_sensors_health & gyro, 2.0,
                 "SYS_STATUS with the IMU unhealthy")
        detect_s, stop_s = lost[0] - t_cut, stop - t_cut
        print(f"sim link cut: stop command after {stop_s:.3f} s, STATUSTEXT after "
              f"{detect_s:.3f} s (FS_SIM_TIMEOUT_S 0.3)")
        assert stop_s < 0.5 and detect_s < 0.5
        gcs.pump(0.7)  # a second without the simulator
        cut.cut = False
        gcs.wait(lambda: any("simulator link back" in m.text for m in gcs.all["STATUSTEXT"]),
                 3.0, "the link back")
        t_back = gcs.t()
        gcs.wait(lambda: gcs.t() > t_back + 3.0, 20.0, "3 s of flight after")
        assert gcs.armed() and abs(gcs.up() - 1.5) < 0.3  # the physics waited: flying on
        gcs.wait(lambda: gcs.last["HEARTBEAT"].system_status == mav.MAV_STATE_ACTIVE, 3.0,
                 "ACTIVE again")
    finally:
        for p in (sim, ap):
            end(p)
        cut.close()
        gcs.conn.close()


def test_ground_station_silence_returns_home_after_the_timeout():
    gcs_port = free_udp_port()
    gcs = Gcs(gcs_port, keep=("STATUSTEXT",))
    ap, sim_port = start(gcs_port, "--height", "1.5")
    sim = sim_proc(sim_port, "1")

    def heartbeat() -> None:
        gcs.conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    try:
        gcs.wait(lambda: gcs.up() > 1.4, 60.0, "the climb to 1.5 m")
        gcs.conn.mav.param_set_send(1, 1, b"FS_GCS_ENABLE", 1, mav.MAV_PARAM_TYPE_REAL32)
        gcs.wait(lambda: gcs.last["PARAM_VALUE"].param_id == "FS_GCS_ENABLE"
                 and gcs.last["PARAM_VALUE"].param_value == 1, 5.0, "FS_GCS_ENABLE 1")
        last = 0.0
        end_t = time.monotonic() + 3.0
        while time.monotonic() < end_t:  # a ground station's 1 Hz heartbeat, for 3 s
            if time.monotonic() >= last + 1.0:
                heartbeat()
                last = time.monotonic()
            gcs.pump(0.05)
        quiet = last
        rtl = 6  # RTL's custom_mode
        gcs.wait(lambda: gcs.last["HEARTBEAT"].custom_mode == rtl, 10.0, "RTL")
        t_rtl = time.monotonic()
        text = next(m for m in gcs.all["STATUSTEXT"] if "no ground station" in m.text)
        assert text.severity == mav.MAV_SEVERITY_CRITICAL
        detect_s = t_rtl - quiet
        print(f"ground station silent: RTL {detect_s:.2f} s after the last heartbeat "
              "(FS_GCS_TIMEOUT_S 5)")
        assert 5.0 <= detect_s < 5.6  # the RTL itself is flown to the pad in
        # tests/test_failsafe_sitl.py (lockstep, in process)
    finally:
        for p in (sim, ap):
            end(p)
        gcs.conn.close()


def test_a_free_running_sim_flies_the_stop_and_control_resumes(tmp_path):
    """Free-running (--no-lockstep), the sim's physics goes on through the cut: the stop
    command it gets stops the rotors (the truth log) and the vehicle falls; once frames
    return the autopilot drives the rotors again."""
    from sim.truthlog import OMEGA, read, rotor_column, rotor_count
    gcs_port = free_udp_port()
    gcs = Gcs(gcs_port, keep=("STATUSTEXT",))
    ap, sim_port = start(gcs_port, "--height", "3.0")
    cut = Cut(("127.0.0.1", sim_port))
    truth = tmp_path / "truth.csv"
    sim = subprocess.Popen([sys.executable, "-m", "sim.cli", "--autopilot",
                            f"127.0.0.1:{cut.port}", "--no-lockstep", "--seed", "5",
                            "--duration", "300", "--log", str(truth), "--log-rate", "100"],
                           stderr=subprocess.DEVNULL)
    try:
        gcs.wait(lambda: gcs.up() > 2.8, 60.0, "the climb to 3 m")
        gcs.pump(0.5)
        t_cut = gcs.t()
        cut.cut = True
        # stopped after FS_SIM_TIMEOUT_S (wall clock: a loaded machine takes longer to see
        # it), then 0.25 s of the stop flown, falling: about 0.4 m
        gcs.wait(lambda: any("simulator link lost" in m.text for m in gcs.all["STATUSTEXT"]),
                 3.0, "the link lost")
        gcs.pump(0.25)
        cut.cut = False
        gcs.wait(lambda: any("simulator link back" in m.text for m in gcs.all["STATUSTEXT"]),
                 3.0, "the link back")
        gcs.wait(lambda: gcs.t() > t_cut, 3.0, "telemetry after the cut")
        t_back = gcs.t()
        gcs.wait(lambda: gcs.t() > t_back + 1.0, 10.0, "a second of flight after")
        assert gcs.armed()
    finally:
        for p in (sim, ap):
            end(p)
        cut.close()
        gcs.conn.close()
    log = read(truth)
    t = log["t_s"]
    omega = [log[rotor_column(OMEGA, k)] for k in range(rotor_count(log))]
    during = [i for i, x in enumerate(t) if t_cut < x < t_back]
    stopped = [i for i in during if log["armed"][i] == 0
               and max(w[i] for w in omega) < 20.0]
    lowest = min(log["up_m"][i] for i in during)
    after = [i for i, x in enumerate(t) if t_back + 0.2 < x < t_back + 1.0]
    flying = [i for i in after if log["armed"][i] == 1
              and min(w[i] for w in omega) > 100.0]
    print(f"free-running sim: rotors stopped at {len(stopped)} of {len(during)} logged frames "
          f"between the cut and the link back (lowest {lowest:.2f} m), driven again at "
          f"{len(flying)} of {len(after)} in the second after")
    assert stopped, [(t[i], log["armed"][i], omega[0][i]) for i in during[::5]]
    assert flying  # control resumed (FS_SIM_ACTION 0); the fall it must arrest is physics
