"""The crossing timeout on a one-layer vehicle, flown in process: the flat quad's breach.

Its four rotors are in one plane, so they reach the surface together and the interface cut
slows them all at once: nothing lifts the vehicle through, it sinks back and bobs at the
surface (about 1.7 Hz) with no rotor ever split from the others between the media. The
crossing failsafe counts that too, and sends it back down where it came from.
"""

from __future__ import annotations

import pytest

import vehicles
from autopilot import failsafe as fs
from autopilot import paramtable
from autopilot.loop import Autopilot
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run

pytestmark = pytest.mark.sitl  # flies the sim and the autopilot

DEPTH_M = 1.0  # the CG's depth at the start
FOOT_M = 0.23  # leg_foot_z_m: EST_BOOT_DH_M counts from standing on the pad


def under_water(name: str) -> tuple[Simulator, Autopilot]:
    """The vehicle booted level and held still DEPTH_M under water, 5 m off the pad."""
    sim = Simulator(load_config(vehicle_file=name), seed=3, start_ned_m=(5.0, 5.0, DEPTH_M))
    ap = Autopilot(paramtable.load({"EST_BOOT_DH_M": -DEPTH_M - FOOT_M},
                                   vehicle=vehicles.load(name)))
    sim.held = True  # held while it calibrates
    run(sim, ap, 1.2)
    sim.held = False
    return sim, ap


def test_booted_under_water_the_height_is_the_depth():
    sim, ap = under_water("flatquad")
    assert ap.hgt_est.ready and abs(ap.state.height_m + DEPTH_M) < 0.03
    assert not ap.failsafes.active and not ap.commander.prearm_failures()


def test_a_flat_quad_stuck_bobbing_at_the_surface_goes_back_under_water():
    sim, ap = under_water("flatquad")
    c = ap.commander
    said: list[tuple[str, int]] = []
    c.listeners.append(lambda text, sev: said.append((text, sev)))
    assert c.arm(ap.state).ok and c.set_mode("BREACH", ap.state).ok
    track: list[tuple[float, float]] = []  # truth: time, CG height

    def tripped() -> bool:
        track.append((sim.time_s, -sim.state[2]))
        return fs.CROSSING in ap.failsafes.active

    end = sim.time_s + 12.0
    while not tripped() and sim.time_s < end:
        run(sim, ap, 0.01)
    assert c.mode.name == "DIVE", (c.mode.name, said)
    # it bobbed at the surface, never out: every rotor still wet, the CG under the surface
    bobbing = [h for t, h in track if h > -0.5]
    assert max(bobbing) < 0.0
    tops = sum(1 for (_, a), (_, b), (_, n) in zip(track, track[1:], track[2:], strict=False)
               if a < b >= n and b > -0.1)
    assert tops >= 3, tops
    # FS_CROSS_S after the CG came within FS_CROSS_BAND_M of the surface (its estimate)
    band = next(t for t, h in track if h > -ap.v["FS_CROSS_BAND_M"])
    assert 3.9 <= ap.failsafes.active[fs.CROSSING] - band <= 4.3
    text, sev = next((t, s) for t, s in said if t.startswith("Failsafe: surface crossing"))
    assert sev == fs.CRITICAL
    assert text.startswith("Failsafe: surface crossing not done in 4 s (to the air: 4 of 4 "
                           "rotors still wet, the CG at most ")
    assert text.endswith("under the surface): back down into the water")
    # DIVE takes it back down to DIVE_DEPTH_M, where it holds: under water, not bobbing
    lowest: list[float] = []
    end = sim.time_s + 15.0
    while c.mode.name != "DEPTH_HOLD" and sim.time_s < end:
        run(sim, ap, 0.05)
        lowest.append(-sim.state[2])
    assert c.mode.name == "DEPTH_HOLD", c.mode.name
    assert ("Failsafe cleared: the crossing is over", fs.NOTICE) in said
    assert -sim.state[2] < -1.0 and all(ap.wet) and c.armed
    assert not ap.failsafes.active
    went_back = lowest.index(min(lowest))
    assert max(lowest[went_back:] + [-9.0]) < -1.0  # it stays down
