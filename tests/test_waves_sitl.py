"""Flights in waves (Hs 0.2 m, Tp 3 s): the paper's five stages as the sweep flies a run (sim,
autopilot and MAVLink links in lockstep, in process), with its truth log and plot; and the
DIVE, SURFACE and BREACH modes, in process on the estimator. The autopilot is not told of the
waves: it meets them through its pressure sensor and its rotors' loads."""

from __future__ import annotations

import math

import pytest

import missions
from autopilot.loop import Autopilot, load_values
from sim.model import load_config
from sim.plot import main as plot_main
from sim.plot import plot
from sim.simulator import Simulator
from sim.truthlog import TruthLog, read
from sitl.sweep.campaign import RunSpec, Vary, fly
from tests.helpers.flight import frame

pytestmark = pytest.mark.sitl

WAVES = {"wave_hs_m": 0.2, "wave_tp_s": 3.0}


def test_the_five_stages_in_waves_with_the_log_and_plot(tmp_path):
    """Seed 0 run 11 of the waves campaign (CAMPAIGNS.md G): a crest met the lower layer on
    one side first and the vehicle hung nose down 25 degrees for 1.6 s at the surface; now
    (the surface placed by the rotors' loads, a rotor let go by the cut held to the water's
    speed at first) about 1.2 s and 5 degrees."""
    log = TruthLog(tmp_path / "truth.csv", 8)
    vary = tuple(Vary(n, x, x, "world") for n, x in WAVES.items())
    try:
        row = fly(RunSpec(missions.path("naviator").read_text(), "naviator.yaml", 0, 11, vary),
                  watch=log.step)
    finally:
        log.close()
    f = row.figures
    assert row.completed, row.reason
    assert [c.kind for c in f.crossings] == ["dive", "breach"], f.crossings
    print("crossings:", ", ".join(f"{c.kind} {c.end_s - c.start_s:.2f} s, {c.tilt_deg:.1f} deg"
                                  for c in f.crossings), f"rotor limit ratio "
          f"{f.rotor_limit_ratio:.3f}, a dry rotor held slow at most {f.dry_held_s:.2f} s")
    for c in f.crossings:
        assert c.end_s - c.start_s <= 2.0, c
    assert f.rotor_limit_ratio <= 1.0
    truth = read(tmp_path / "truth.csv")
    surface = truth["surface_up_m"]
    assert max(surface) - min(surface) > 0.2  # the local surface moves under the vehicle
    png = tmp_path / "truth.png"
    plot(truth, png, "five stages in Hs 0.2 m, Tp 3 s")
    assert png.stat().st_size > 10_000
    dive = f.crossings[0]  # hauv-sim plot --window: the dive alone
    zoom = tmp_path / "dive.png"
    assert plot_main([str(tmp_path / "truth.csv"), "--window",
                      f"{dive.start_s - 1:.2f}:{dive.end_s + 1:.2f}", "-o", str(zoom)]) == 0
    assert zoom.stat().st_size > 10_000
    for bad in ("9:7", "a:b", "5", "900:901"):
        assert plot_main([str(tmp_path / "truth.csv"), "--window", bad, "-o", str(zoom)]) == 2


def test_dive_surface_and_breach_modes_in_waves():
    sim = Simulator(load_config(overrides=WAVES), seed=5)
    ap = Autopilot(load_values())
    c = ap.commander
    worst = [0.0]

    def run(seconds):
        m = sim.model
        for _ in range(round(seconds * sim.rate_hz)):
            frame(sim, ap)
            r = sim.rotors()
            for w, wet in zip(r.omega_rad_s, r.wet, strict=True):
                if wet <= 0.0 or wet >= 1.0:  # wholly in one medium: its limit holds
                    limit = m.omega_max_water_rad_s if wet >= 1.0 else m.omega_max_air_rad_s
                    worst[0] = max(worst[0], w / limit)

    def until(cond, limit_s):
        t0 = sim.time_s
        while not cond() and sim.time_s - t0 < limit_s:
            run(0.1)
        return cond()

    def mode(name):
        r = c.set_mode(name, ap.state)
        assert r.ok, r.reason

    up = lambda: -sim.state[2]  # noqa: E731
    run(1.2)
    assert c.arm(ap.state).ok and c.takeoff(1.5, ap.state).ok
    assert until(lambda: abs(up() - 1.5) < 0.15, 10.0)
    assert c.goto(6.0, 0.0, 1.0, ap.state).ok
    assert until(lambda: math.hypot(sim.state[0] - 6.0, sim.state[1]) < 0.5, 12.0)
    mode("DIVE")
    assert until(lambda: c.mode.name == "DEPTH_HOLD", 25.0), "DIVE did not finish"
    mode("SURFACE")
    assert until(lambda: abs(up() + 0.3) < 0.15, 12.0), "SURFACE did not rise"
    lo = hi = up()
    for _ in range(100):  # 10 s at the surface, the waves over it
        run(0.1)
        lo, hi = min(lo, up()), max(hi, up())
    assert c.mode.name == "SURFACE" and lo > -0.6 and hi < 0.0, (lo, hi)
    mode("BREACH")
    assert until(lambda: c.mode.name == "POSHOLD", 15.0), "BREACH did not finish"
    assert up() > 1.0
    print(f"SURFACE held the CG {-hi:.2f}-{-lo:.2f} m deep; highest rotor speed over its "
          f"medium's limit {worst[0]:.3f}")
    assert worst[0] <= 1.0


def test_the_autopilot_is_not_told_of_the_sea():
    """The sea's parameters are the world's: no autopilot module reads one (it meets the waves
    through its sensors only)."""
    from pathlib import Path

    import autopilot
    import params
    names = [n for n, d in params.load("world").items() if d.group == "sea"]
    assert "wave_hs_m" in names and "current_n_m_s" in names
    for path in Path(autopilot.__file__).parent.rglob("*.py"):
        text = path.read_text()
        assert not [n for n in names if n in text], path
