"""The README's main job and the paper's five stages: `hauv-sitl --demo` uploads
missions/naviator.yaml over MAVLink and flies it in AUTO with the real hauv-autopilot and
hauv-sim (two processes, UDP, lockstep, on the estimator), writing a tlog (readable by
pymavlink), the truth log, a plot and a summary, exit 0 only because the mission completed.
The stages are measured from its truth log. Then the same mission with the interface cut
disabled."""

import math
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

import missions
from sim.truthlog import (
    DEPTH,
    OMEGA,
    WET,
    crossing_peaks,
    crossings,
    read,
    rotor_column,
    rotor_count,
)
from sitl.launcher import free_udp_port

pytestmark = [pytest.mark.sitl,  # one worker flies the module's SITL for all its tests
              pytest.mark.xdist_group("test_mission_sitl")]

OMEGA_AIR, OMEGA_WATER, BAND_M = 773.1, 23.25, 0.06


def fly_mission(tmp: Path, mission: Path, cut: int, duration_s: float,
                seed: int = 0) -> tuple[dict, str, str]:
    port = free_udp_port()
    overrides = tmp / f"cut{cut}.yaml"
    # without the cut the dive bounces off the water and the crossing timeout would send it
    # back up (ending --auto there); here it only reports, so that both flights fly the same
    # mission to the end of the dive whose peaks are compared
    overrides.write_text(f"CUT_ENABLE: {cut}\n" + ("" if cut else "FS_CROSS_ACTION: 0\n"))
    log = tmp / f"truth_cut{cut}.csv"
    ap = subprocess.Popen([sys.executable, "-m", "autopilot.cli",
                           "--no-default-outs", "--sim",
                           f"udpin:127.0.0.1:{port}", "--mission", str(mission), "--auto",
                           "--params", str(overrides)], stderr=subprocess.PIPE, text=True)
    try:
        sim = subprocess.run([sys.executable, "-m", "sim.cli", "--autopilot",
                              f"127.0.0.1:{port}", "--speedup", "0", "--seed", str(seed),
                              "--duration", str(duration_s), "--stop-on-disarm", "1",
                              "--log", str(log), "--log-rate", "100"],
                             capture_output=True, text=True, timeout=400)
    finally:
        os.kill(ap.pid, signal.SIGTERM)
        _, ap_err = ap.communicate(timeout=30)
    assert sim.returncode == 0 and ap.returncode == 0, sim.stderr + ap_err
    return read(log), sim.stderr, ap_err


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """`hauv-sitl --demo` (seed 0), as the README's quick start runs it: (result, log folder)."""
    out = tmp_path_factory.mktemp("demo")
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "--demo", "--log-dir", str(out)],
                       capture_output=True, text=True, timeout=400)  # it sends to no GCS port
    return r, out


def test_hauv_sitl_demo_flies_the_mission_and_writes_its_logs(demo):
    r, out = demo
    assert r.returncode == 0, r.stdout + r.stderr
    assert "mission: 7/7 items" in r.stdout and "crossings:" in r.stdout
    speed = re.search(r"^speed: ([\d.]+) s of sim time in ([\d.]+) s of wall time, ([\d.]+)x "
                      r"real time", r.stdout, re.M)
    assert speed and abs(float(speed.group(1)) / float(speed.group(2))
                         - float(speed.group(3))) < 0.1, r.stdout
    # and the machine's bare MAVLink floor, measured after the flight, with the flight's share
    floor = re.search(r"^speed: .*, ([\d.]+)x real time \(both processes started, booted, flown "
                      r"and ended\); the machine's bare MAVLink floor ([\d.]+)x: ([\d.]+) of it$",
                      r.stdout, re.M)
    assert floor and float(floor.group(2)) > 1.0, r.stdout
    assert abs(float(floor.group(1)) / float(floor.group(2)) - float(floor.group(3))) < 0.02, \
        r.stdout
    tlog = next(out.glob("*.tlog"))
    log = mavutil.mavlink_connection(str(tlog), dialect="development")
    types, uplink = set(), set()
    while (m := log.recv_match()) is not None:
        (uplink if m.get_srcSystem() == 255 else types).add(m.get_type())
    assert {"HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT", "STATUSTEXT"} <= types
    # both directions, as MAVProxy's tlog: the upload and the start the ground station sent
    assert {"HEARTBEAT", "MISSION_COUNT", "MISSION_ITEM_INT", "COMMAND_LONG"} <= uplink
    # and hauv-gcs's reading of it agrees with the run: complete, both crossings (the
    # vehicle's estimate, binary per rotor, against the truth log's surface band: shorter)
    from gcs import tlogview
    summary = tlogview.summary(tlogview.read(tlog))
    assert "mission: item 7 of 7 (seq 6), complete" in summary, summary
    ours = [float(x) for x in re.findall(r"([\d.]+) s at", summary.split("crossings")[1]
                                         .splitlines()[0])]
    run = [float(x) for x in re.findall(r"([\d.]+) s at", r.stdout.split("crossings:")[1]
                                        .splitlines()[0])]
    assert len(ours) == len(run) == 2 and all(0.0 < a <= b + 0.01 for a, b in zip(ours, run)), \
        (summary, r.stdout)
    assert next(out.glob("*-truth.csv")).stat().st_size > 10_000
    png = next(out.glob("demo-*.png"))  # matplotlib comes with the test extra
    assert png.stat().st_size > 50_000 and f"plot:  {png}" in r.stdout


@pytest.fixture(scope="module")
def with_cut(demo):
    """The demo's truth log and its autopilot's log."""
    r, out = demo
    assert r.returncode == 0, r.stdout + r.stderr
    return (read(next(out.glob("*-truth.csv"))), "",
            next(out.glob("*-autopilot.log")).read_text())


def test_the_papers_five_stages_over_udp(with_cut):
    log, _, ap_err = with_cut
    t, up, nose = log["t_s"], log["up_m"], [-p for p in log["pitch_deg"]]
    assert "mission=7/7" in ap_err and "Landed: disarmed" in ap_err, ap_err
    # stages 1 and 5: one crossing down and one up, each within 1.5 s (the paper: under 2 s)
    spans = crossings(log)
    print("crossings:", ", ".join(f"{b - a:.2f} s at {a:.1f} s" for a, b in spans))
    assert len(spans) == 2 and all(b - a <= 1.5 for a, b in spans)
    # and level through each: tilt (the body axis from vertical) within 15 degrees
    tilt = [math.degrees(math.acos(math.cos(math.radians(r)) * math.cos(math.radians(p))))
            for r, p in zip(log["roll_deg"], log["pitch_deg"], strict=True)]
    worst = [max(x for tk, x in zip(t, tilt, strict=True) if a <= tk <= b) for a, b in spans]
    print("tilt through the crossings:", ", ".join(f"{x:.1f} deg" for x in worst))
    assert all(x <= 15.0 for x in worst)
    # depth held at 1.35 m: from first reaching it after the dive (within 2 cm) until the
    # ascent to breach begins
    reached = next(k for k, u in enumerate(up) if u <= -1.35 + 0.02)
    leave = max(k for k, u in enumerate(up) if u <= -1.35 + 0.02)
    held = up[reached:leave + 1]
    print(f"depth while holding: {-max(held):.3f} to {-min(held):.3f} m "
          f"over {t[leave] - t[reached]:.1f} s")
    assert all(abs(-u - 1.35) <= 0.15 for u in held)
    # stages 2-4: the horizontal mode at 65-75 degrees, travelling
    first = next(k for k, p in enumerate(nose) if p >= 65.0)
    last = max(k for k, p in enumerate(nose) if p >= 65.0)
    cruise = nose[first:last + 1]
    moved = log["n_m"][last] - log["n_m"][first]
    print(f"cruise pitch {min(cruise):.1f} to {max(cruise):.1f} deg for {t[last] - t[first]:.1f}"
          f" s, {moved:.2f} m north")
    assert min(cruise) >= 65.0 and max(cruise) <= 75.0 and t[last] - t[first] > 10.0
    assert moved > 3.0
    # back in the air, climbed after the breach, and landed on the pad at the end
    assert max(up[leave:]) > 1.4 and abs(up[-1] - 0.228) < 0.02
    # no rotor beyond its medium's limit outside the band
    over = 0
    for i in range(rotor_count(log)):
        wet, depth, omega = (log[rotor_column(f, i)] for f in (WET, DEPTH, OMEGA))
        for w, d, om in zip(wet, depth, omega):
            if abs(d) > BAND_M and om > (OMEGA_WATER if w >= 1.0 else OMEGA_AIR) * 1.02:
                over += 1
    assert over == 0


def test_the_cut_lowers_the_crossing_peaks(with_cut, tmp_path):
    on_log = with_cut[0]
    off_log, _, _ = fly_mission(tmp_path, missions.path("naviator"), 0, 11.0)  # the dive: 7 s
    on = crossing_peaks(on_log, crossings(on_log)[:1])  # the dive, where the spike is
    off = crossing_peaks(off_log, crossings(off_log)[:1])
    print(f"first crossing: peak current of a wet rotor cut {on[0]:.1f} A, no cut {off[0]:.1f} A;"
          f" of all motors cut {on[1]:.1f} A, no cut {off[1]:.1f} A; peak vertical acceleration"
          f" cut {on[2]:.1f}, no cut {off[2]:.1f} m/s^2")
    # the rotor meeting the water, and the vehicle, take the spike without the cut; all motors
    # together may draw more with it, the dry ones spinning up to carry the cut ones' thrust
    assert off[0] > on[0] and off[2] > on[2]
