"""The autopilot tick flying the simulator core in process (no sockets), on its estimator."""

import math

import pytest

from autopilot.loop import Autopilot, load_values
from hauv.frames import euler_321
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run

pytestmark = pytest.mark.sitl  # flies the sim and the autopilot


def test_takes_off_from_the_pad_and_holds_height_level():
    sim = Simulator(load_config(), seed=11)
    ap = Autopilot(load_values())
    run(sim, ap, 1.2)  # boot: level the attitude filter, calibrate the pressure reference
    assert ap.hgt_est.ready and ap.att_est.initialised
    c = ap.commander
    assert c.arm(ap.state).ok and c.takeoff(1.5, ap.state).ok
    run(sim, ap, 6.0)
    heights, tilts = [], []

    def record(_out):
        heights.append(-sim.state[2])
        roll, pitch, _ = euler_321(*sim.state[6:10])
        tilts.append(max(abs(math.degrees(roll)), abs(math.degrees(pitch))))
    run(sim, ap, 3.0, record)
    assert max(abs(h - 1.5) for h in heights) < 0.15
    assert max(tilts) < 2.0
    # and it holds its place over the pad on GPS (0.3 m of GPS noise, correlated over 20 s)
    assert math.hypot(sim.state[0], sim.state[1]) < 1.0


def dive_and_breach(cut_enable: int) -> dict:
    """Boot held at 1 m over the water, hover, ask for 1 m depth, then 1.5 m altitude."""
    sim = Simulator(load_config(), seed=11, start_ned_m=(5.0, 5.0, -1.0))
    # FS_CROSS_S 0: without the cut the dive is stuck at the surface, and the crossing
    # failsafe would send it back up before the spike is measured
    ap = Autopilot(load_values({"EST_BOOT_DH_M": 1.0 - 0.23, "CUT_ENABLE": cut_enable,
                                "FS_CROSS_S": 0.0}))
    sim.held = True  # booted in the hand: held still while it calibrates
    run(sim, ap, 1.2)
    sim.held = False
    c = ap.commander
    assert c.arm(ap.state).ok and c.takeoff(1.0, ap.state).ok
    run(sim, ap, 2.0)
    r = {"peak_acc": 0.0, "tilt": 0.0, "lowest": 9.0, "over_limit": 0, "crossings": []}
    v = ap.v
    since = [None]

    def record(out):
        # a crossing: from the first rotor touching the surface band to the last leaving it
        wet = sim.rotors().wet
        crossing = any(0.0 < w < 1.0 for w in wet) or (max(wet) >= 1.0 and min(wet) <= 0.0)
        if crossing and since[0] is None:
            since[0] = sim.time_s
        elif not crossing and since[0] is not None:
            r["crossings"].append(sim.time_s - since[0])
            since[0] = None
        r["peak_acc"] = max(r["peak_acc"], abs(sim.accel_ned_m_s2[2]))
        roll, pitch, _ = euler_321(*sim.state[6:10])
        r["tilt"] = max(r["tilt"], abs(math.degrees(roll)), abs(math.degrees(pitch)))
        r["lowest"] = min(r["lowest"], -sim.state[2])
        for w, wet_i, d in zip(sim.motors.omega_rad_s, wet, sim.body.rotor_depths_m(),
                               strict=True):
            limit = v["omega_max_water_rad_s"] if wet_i >= 1.0 else v["omega_max_air_rad_s"]
            if abs(d) > 0.15 and w > limit * 1.02:  # outside the crossing band
                r["over_limit"] += 1
    assert c.goto(math.nan, math.nan, -1.0, ap.state).ok
    run(sim, ap, 7.0, record)
    assert c.goto(math.nan, math.nan, 1.5, ap.state).ok
    run(sim, ap, 5.0, record)
    r["final"] = -sim.state[2]
    return r


def test_dive_through_the_surface_and_breach_back_out_with_the_cut():
    on = dive_and_breach(1)
    assert on["lowest"] < -0.8  # went under (sinking is slow: rotors only push up)
    assert on["final"] > 1.2  # and came back out into the air
    assert on["tilt"] < 10.0  # 8.8 deg breaking the surface; the bench's target is 10
    assert on["over_limit"] == 0
    # one crossing down, one up, each within the paper's two seconds
    print(f"crossings: {', '.join(f'{c:.2f} s' for c in on['crossings'])}")
    assert len(on["crossings"]) == 2 and max(on["crossings"]) <= 2.0
    off = dive_and_breach(0)
    print(f"peak vertical acceleration: cut {on['peak_acc']:.1f}, no cut {off['peak_acc']:.1f}")
    # without the cut the rotors meet the water at air speed: a thrust spike (about 11 g) until
    # their load tells the autopilot they are wet and it slows them to water speeds
    assert off["peak_acc"] > 5 * on["peak_acc"]


def test_takeoff_hold_and_land_back_on_the_pad():
    sim = Simulator(load_config(), seed=12)
    ap = Autopilot(load_values())
    run(sim, ap, 1.2)
    c = ap.commander
    assert c.arm(ap.state).ok and c.takeoff(1.5, ap.state).ok
    run(sim, ap, 6.0)
    assert abs(-sim.state[2] - 1.5) < 0.15
    assert c.set_mode("LAND", ap.state).ok
    t0 = sim.time_s
    while c.armed and sim.time_s - t0 < 12.0:
        run(sim, ap, 0.1)
    assert not c.armed, "no touchdown detected"
    out = run(sim, ap, 1.0)
    assert not out.armed and max(sim.motors.omega_rad_s) < 1.0
    assert abs(sim.state[2] + 0.23) < 0.01  # standing on the deck
    assert math.hypot(sim.state[0], sim.state[1]) < 0.9  # on the 2 m pad, near its centre


