"""Both real processes over UDP in lockstep: hauv-sim and hauv-autopilot, on the estimator."""

import os
import signal
import socket
import subprocess
import sys

import pytest

from sitl.launcher import free_udp_port

pytestmark = pytest.mark.sitl


def final_up_m(sim_stderr: str) -> float:
    line = next(x for x in sim_stderr.splitlines() if "N,E,U=" in x)
    return float(line.split("N,E,U=")[1].split()[0].split(",")[2])


def fly(height_m: float, seconds: float, truth: bool = False) -> tuple[str, str]:
    port = free_udp_port()
    ap = subprocess.Popen([sys.executable, "-m", "autopilot.cli",
                           "--no-default-outs",
                           "--sim", f"udpin:127.0.0.1:{port}", "--height", str(height_m),
                           *(["--ground-truth"] if truth else [])],
                          stderr=subprocess.PIPE, text=True)
    try:
        sim = subprocess.run([sys.executable, "-m", "sim.cli", "--autopilot", f"127.0.0.1:{port}",
                              "--speedup", "0", "--duration", str(seconds),
                              *(["--truth-rate", "400"] if truth else [])],
                             capture_output=True, text=True, timeout=300)
    finally:
        os.kill(ap.pid, signal.SIGTERM)
        _, ap_err = ap.communicate(timeout=30)
    assert sim.returncode == 0 and ap.returncode == 0, sim.stderr + ap_err
    return sim.stderr, ap_err


@pytest.mark.parametrize("height", [1.5])
def test_takeoff_from_the_pad_and_hold_height_over_udp(height):
    sim_err, ap_err = fly(height, 8.0)
    assert abs(final_up_m(sim_err) - height) < 0.2, sim_err
    assert "bad_datagrams=0" in ap_err and "frames=" in ap_err


def test_ground_truth_option_flies_on_the_sims_truth():
    sim_err, ap_err = fly(1.0, 6.0, truth=True)
    assert abs(final_up_m(sim_err) - 1.0) < 0.1, sim_err
    ap_height = float(ap_err.split("height=")[1].split()[0])
    assert abs(ap_height - final_up_m(sim_err)) < 0.02  # its "estimate" is the truth


def test_autopilot_survives_garbage_and_still_answers():
    import random

    from pymavlink.dialects.v20 import common as mavlink

    port = free_udp_port()
    ap = subprocess.Popen([sys.executable, "-m", "autopilot.cli",
                           "--no-default-outs",
                           "--sim", f"udpin:127.0.0.1:{port}"], stderr=subprocess.PIPE, text=True)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(0.3)
        mav = mavlink.MAVLink(None, 1, 25)
        sensor = mavlink.MAVLink_hil_sensor_message(2500, 0, 0, -9.81, 0, 0, 0, 0.2, 0, 0.4,
                                                    1010.0, 0, 20, 20, 0x1BFF).pack(mav)
        rng = random.Random(3)
        for _ in range(200):
            junk = bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 200)))
            sock.sendto(junk, ("127.0.0.1", port))
            sock.sendto(sensor[: rng.randint(1, len(sensor) - 1)], ("127.0.0.1", port))
        reply = None
        for _ in range(100):  # the autopilot may still be starting: ask until it answers
            sock.sendto(sensor, ("127.0.0.1", port))
            try:
                data = sock.recv(65535)
            except TimeoutError:
                continue
            msgs = mavlink.MAVLink(None, 1, 1).parse_buffer(data) or []
            reply = next((m for m in msgs if m.get_type() == "HIL_ACTUATOR_CONTROLS"), None)
            if reply is not None:
                break
        assert reply is not None and reply.time_usec == 2500
        assert not reply.mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED  # no height asked: disarmed
        assert ap.poll() is None
    finally:
        sock.close()
        os.kill(ap.pid, signal.SIGTERM)
        _, err = ap.communicate(timeout=30)
    assert ap.returncode == 0 and "Traceback" not in err
