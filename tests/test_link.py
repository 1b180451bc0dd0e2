"""hauv-sim over real UDP against a test autopilot: Table I, lockstep, bad input, sensors."""

from __future__ import annotations

import math
import os
import random
import socket
import subprocess
import sys
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from hauv.hil import ESC_ARRAY_ID, TRUTH_ARRAY_ID
from tests.helpers.hilpeer import HilPeer, latest_array

pytestmark = pytest.mark.sitl

HOVER = 0.49994  # Table I: 386.5 rad/s = omega_max_air / 2 hovers 2 kg on 8 rotors
MASS_KG, G = 2.0, 9.81
FRAME_US = 2500


def test_hover_command_gives_386_5_rad_s_and_hovers():
    with HilPeer("--speedup", "0", "--start", "5,5,10") as peer:
        frames = peer.fly([HOVER] * 8, 3.0)
    speeds = latest_array(frames, ESC_ARRAY_ID)[:8]
    assert all(abs(w - 386.5) < 0.1 for w in speeds), speeds
    late = [f.get("HIL_STATE_QUATERNION") for f in frames[800:]]
    # hovering: no vertical acceleration (truth zacc -1 g specific force), constant climb rate
    assert all(abs(s.zacc + 1000 * G / 9.80665) <= 3 for s in late)
    assert max(s.vz for s in late) - min(s.vz for s in late) <= 1
    thrust = sum(latest_array(frames, TRUTH_ARRAY_ID)[:8])
    assert thrust == pytest.approx(MASS_KG * G, rel=1e-3)
    # the accelerometer reads -g on body z while hovering (noise and turn-on bias aside)
    acc_z = [f.get("HIL_SENSOR").zacc for f in frames[800:]]
    assert sum(acc_z) / len(acc_z) == pytest.approx(-G, abs=0.15)
    # the battery report agrees with the ESC array: bus current plus avionics, 4 cells
    bat = [f.get("BATTERY_STATUS") for f in frames if f.get("BATTERY_STATUS")][-1]
    esc = latest_array(frames, ESC_ARRAY_ID)
    assert bat.current_battery / 100 == pytest.approx(esc[17] + 0.5, abs=0.1)
    assert [v for v in bat.voltages if v != 65535] == [pytest.approx(esc[16] * 250, abs=2)] * 4
    assert 90 <= bat.battery_remaining <= 100 and bat.current_consumed > 0


def test_full_command_gives_thrust_to_weight_4():
    with HilPeer("--speedup", "0", "--start", "5,5,20") as peer:
        frames = peer.fly([1.0] * 8, 0.8)
    speeds = latest_array(frames, ESC_ARRAY_ID)[:8]
    thrust = sum(latest_array(frames, TRUTH_ARRAY_ID)[:8])
    assert all(abs(w - 773.1) < 2.0 for w in speeds), speeds
    assert thrust / (MASS_KG * G) == pytest.approx(4.0, rel=0.01)


def test_motors_stop_without_the_armed_flag():
    with HilPeer("--speedup", "0", "--start", "5,5,20") as peer:
        frames = peer.fly([1.0] * 8, 0.5, armed=False)
    assert max(latest_array(frames, ESC_ARRAY_ID)[:8]) == 0.0
    # and it falls freely: specific force ~0 in the first instants (drag grows with speed)
    assert abs(frames[40].get("HIL_STATE_QUATERNION").zacc) < 20
    # GPS sees the fall: vd follows the truth within its noise, no horizontal speed
    for f in frames:
        gps, truth = f.get("HIL_GPS"), f.get("HIL_STATE_QUATERNION")
        if gps is not None and truth.vz > 100:
            assert abs(gps.vd - truth.vz) < 25 and gps.vel < 25


def test_lockstep_no_advance_without_reply_and_resend_on_loss():
    with HilPeer("--speedup", "0", "--start", "5,5,10", "--resend", "0.1") as peer:
        first = peer.recv()
        # the first report comes after one physics step: no frame is stamped 0
        assert first.time_usec == FRAME_US
        t0 = time.monotonic()
        repeats = [peer.recv(timeout_s=2.0) for _ in range(3)]
        gaps = time.monotonic() - t0
        # no reply: the same frame comes again about every 100 ms, sim time does not move
        assert all(f.time_usec == FRAME_US for f in repeats)
        assert 0.2 <= gaps <= 1.5
        # replies to each copy of the frame (an autopilot answering every resend): one step only
        for _ in range(4):
            peer.reply(first, [HOVER] * 8)
        nxt = peer.recv()
        assert nxt.time_usec == 2 * FRAME_US
        peer.reply(nxt, [HOVER] * 8)
        cur = peer.recv()
        while cur.time_usec == 2 * FRAME_US:  # a resend raced the reply
            cur = peer.recv()
        assert cur.time_usec == 3 * FRAME_US
        # a stale reply (an earlier frame's time) does not advance the sim
        peer.reply(nxt, [HOVER] * 8)
        again = peer.recv(timeout_s=2.0)
        assert again.time_usec == 3 * FRAME_US
        # an unstamped reply (time 0) counts for the current frame
        peer.reply(again, [HOVER] * 8, time_usec=0)
        assert peer.recv().time_usec == 4 * FRAME_US
    assert "resends=" in peer.stderr
    stale = int(peer.stderr.split("stale=")[1].split()[0])
    assert stale >= 4  # three duplicates of the first reply, one late reply


def test_sigterm_ends_the_sim_promptly_with_its_counters():
    with HilPeer("--speedup", "0", "--start", "5,5,10", "--resend", "5") as peer:
        peer.fly([HOVER] * 8, 0.1)  # then stop answering: the sim waits in lockstep
        t0 = time.monotonic()
        peer.close()
        assert time.monotonic() - t0 < 2.0
    assert peer.proc.returncode == 0
    assert "frames=" in peer.stderr and "Traceback" not in peer.stderr


def test_replies_from_another_socket_count():
    """An autopilot may answer from a different socket than the one it listens on."""
    with HilPeer("--speedup", "0", "--start", "5,5,10") as peer:
        frame = peer.recv()
        other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            other.bind(("127.0.0.1", 0))
            msg = mavlink.MAVLink_hil_actuator_controls_message(
                frame.time_usec, [HOVER] * 16, 128, 0)
            other.sendto(msg.pack(mavlink.MAVLink(None, 1, 1)), peer.sim_addr)
        finally:
            other.close()
        nxt = peer.recv()
        while nxt.time_usec == frame.time_usec:  # a resend raced the reply
            nxt = peer.recv()
        assert nxt.time_usec == frame.time_usec + FRAME_US


def _garbage(rng: random.Random, valid: bytes) -> list[bytes]:
    out = [bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 300))) for _ in range(20)]
    out += [valid[: rng.randint(1, len(valid) - 1)] for _ in range(10)]  # truncated
    for _ in range(10):  # one flipped byte: bad CRC or bad header
        b = bytearray(valid)
        b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        out.append(bytes(b))
    out.append(b"")
    return out


def test_garbage_is_counted_and_never_fatal():
    rng = random.Random(7)
    with HilPeer("--speedup", "0", "--start", "5,5,10") as peer:
        frame = peer.recv()
        mav = mavlink.MAVLink(None, 1, 1)
        for step in range(40):
            ok = mavlink.MAVLink_hil_actuator_controls_message(
                frame.time_usec, [HOVER] * 16, 128, 0).pack(mav)
            for junk in _garbage(rng, ok)[step % 4::4]:
                peer.send_raw(junk)
            nan = mavlink.MAVLink_hil_actuator_controls_message(
                frame.time_usec, [math.nan] * 16, 128, 0).pack(mav)
            peer.send_raw(nan)
            peer.send_raw(ok)
            # the valid reply still advances the sim by exactly one frame
            nxt = peer.recv()
            while nxt.time_usec == frame.time_usec:  # a resend raced the reply
                nxt = peer.recv()
            assert nxt.time_usec == frame.time_usec + FRAME_US
            frame = nxt
        assert peer.proc.poll() is None
    assert "bad_datagrams=0" not in peer.stderr
    assert "invalid_controls=40" in peer.stderr


def test_pressure_and_gps_in_air_and_under_water():
    from sim.model import load_config
    from sim.sensors import isa_pressure_hpa

    vals = load_config().values
    p_surface = isa_pressure_hpa(vals["surface_alt_amsl_m"], vals["sea_level_pressure_hpa"])
    with HilPeer("--speedup", "0", "--start", "5,5,10") as peer:
        air = peer.fly([0.0] * 8, 0.5, armed=False)
    with HilPeer("--speedup", "0", "--start", "5,5,-1.5") as peer:
        water = peer.fly([0.0] * 8, 0.5, armed=False)
    sensor_alt = 10.0 - vals["baro_z_m"]
    assert air[0].get("HIL_SENSOR").abs_pressure == pytest.approx(
        isa_pressure_hpa(vals["surface_alt_amsl_m"] + sensor_alt,
                         vals["sea_level_pressure_hpa"]), abs=0.06)
    depth = 1.5 + vals["baro_z_m"]
    expect = p_surface + vals["rho_water_kg_m3"] * G * depth / 100.0
    assert water[0].get("HIL_SENSOR").abs_pressure == pytest.approx(expect, abs=0.06)
    gps_air = [f.get("HIL_GPS") for f in air if f.get("HIL_GPS")]
    gps_water = [f.get("HIL_GPS") for f in water if f.get("HIL_GPS")]
    assert len(gps_air) == len(gps_water) == 6  # 10 Hz over 0.5 s, under water too
    assert all(g.fix_type == 3 and g.satellites_visible > 0 for g in gps_air)
    assert all(g.fix_type == 1 and g.lat == 0 and g.lon == 0 for g in gps_water)
    assert abs(gps_air[0].alt / 1000 - (vals["surface_alt_amsl_m"] + 10.17)) < 3.0


def _cross_surface(cut: bool) -> tuple[float, float, float]:
    """Sink from 0.6 m towards the water at 0.47; return peak current (A), thrust (N), depth."""
    band = 0.06
    with HilPeer("--speedup", "0", "--start", "5,5,0.6") as peer:
        frame = peer.recv()
        peak_i = peak_t = 0.0
        deepest = -1.0
        while frame.time_usec < 2_000_000:
            esc = frame.array(ESC_ARRAY_ID)
            truth = frame.array(TRUTH_ARRAY_ID)
            if frame.time_usec > 300_000:  # after the spin-up (itself current-limited)
                if esc:
                    peak_i = max(peak_i, max(esc[8:16]))
                peak_t = max(peak_t, max(truth[:8]))
            depths = truth[16:24]
            deepest = max(deepest, *depths)
            # cut with a lead: a braking rotor needs ~60 ms to stop, ~6 cm at this sink rate
            cmd = [0.0 if cut and d > -band - 0.09 else 0.47 for d in depths]
            peer.reply(frame, cmd)
            frame = peer.recv()
    return peak_i, peak_t, deepest


def test_motor_spike_entering_water_and_its_absence_with_the_cut():
    i_open, t_open, deep_open = _cross_surface(cut=False)
    i_cut, t_cut, deep_cut = _cross_surface(cut=True)
    assert deep_open > -0.06  # the lower rotors reached the water ...
    assert deep_cut > 0.2  # ... and with the cut the vehicle sank in smoothly
    assert i_open >= 24.9  # the ESC's 25 A limit: a rotor at air speed loaded by water
    assert t_open >= 3 * 2.45  # a thrust transient several times hover: it bounces back out
    assert i_open >= 3 * i_cut
    assert t_cut < 2.45 * 1.2


def test_paced_run_is_never_faster_than_real_time():
    with HilPeer("--speedup", "1", "--start", "5,5,10") as peer:
        t0 = time.monotonic()
        frames = peer.fly([HOVER] * 8, 1.0)
        wall = time.monotonic() - t0
    assert frames[-1].time_usec / 1e6 <= wall * 1.02 + 0.02


def test_idle_speedup_paces_only_while_disarmed():
    """Lockstep with --idle-speedup 0.5: disarmed, sim time runs at most half the wall clock;
    armed, the pace is lockstep's again (far above 0.5x even with this Python peer)."""
    with HilPeer("--speedup", "0", "--idle-speedup", "0.5", "--start", "5,5,10") as peer:
        first = peer.recv()
        t0 = time.monotonic()
        idle = peer.fly([0.0] * 8, 0.25, armed=False, frame=first)
        idle_wall = time.monotonic() - t0
        t1 = time.monotonic()
        armed = peer.fly([HOVER] * 8, 0.5, frame=peer.recv())
        armed_wall = time.monotonic() - t1
    idle_sim = (idle[-1].time_usec - idle[0].time_usec) / 1e6
    armed_sim = (armed[-1].time_usec - armed[0].time_usec) / 1e6
    assert idle_sim <= 0.5 * idle_wall + 0.01
    assert armed_sim > 0.5 * armed_wall


def test_bad_flags_and_bad_param_files_exit_2_with_a_reason(tmp_path):
    env = dict(os.environ)
    bad = subprocess.run([sys.executable, "-m", "sim.cli", "--start", "1,2"],
                         capture_output=True, text=True, timeout=30, env=env)
    assert bad.returncode == 2 and "N,E,U" in bad.stderr
    world = tmp_path / "w.yaml"
    world.write_text("water_depth_m: -4\nno_such_param: 1\n")
    res = subprocess.run([sys.executable, "-m", "sim.cli", "--world", str(world)],
                         capture_output=True, text=True, timeout=30, env=env)
    assert res.returncode == 2
    assert "water_depth_m" in res.stderr and "no_such_param" in res.stderr
    assert "Traceback" not in res.stderr
