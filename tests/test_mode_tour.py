"""Every mode of the registry entered and left in one flight, in process on the estimator:
GUIDED, POSHOLD and ALT_HOLD and STABILIZE with the pilot's sticks, DIVE into DEPTH_HOLD,
CRUISE, SURFACE, BREACH into POSHOLD, AUTO, RTL to the pad (LAND: test_closed_loop)."""

import math

import pytest

from autopilot.loop import Autopilot, load_values
from autopilot.modes.nav import PilotInput
from hauv import mission as m
from hauv.modes import MODES
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run

pytestmark = pytest.mark.sitl  # flies the sim and the autopilot


def until(sim, ap, cond, limit_s):
    t0 = sim.time_s
    while not cond() and sim.time_s - t0 < limit_s:
        run(sim, ap, 0.1)
    return cond()


def test_every_mode_entered_and_left_in_one_flight():
    sim = Simulator(load_config(), seed=5)
    ap = Autopilot(load_values())
    c = ap.commander
    run(sim, ap, 1.2)
    up = lambda: -sim.state[2]  # noqa: E731
    seen = []

    def mode(name):
        r = c.set_mode(name, ap.state)
        assert r.ok, r.reason
        seen.append(name)

    def sticks(seconds, **kw):
        t_end = sim.time_s + seconds
        while sim.time_s < t_end:
            c.manual(PilotInput(sim.time_s, **kw))
            run(sim, ap, 0.05)

    assert c.arm(ap.state).ok and c.takeoff(1.5, ap.state).ok
    seen.append("GUIDED")
    assert until(sim, ap, lambda: abs(up() - 1.5) < 0.1, 8.0)
    mode("POSHOLD")
    e0 = sim.state[1]
    sticks(2.0, roll=0.5)  # right stick: fly east
    sticks(3.0)
    assert sim.state[1] - e0 > 0.8 and abs(up() - 1.5) < 0.2
    mode("ALT_HOLD")
    sticks(1.0, throttle=0.9)  # climb
    sticks(2.0)
    assert up() > 1.9
    mode("STABILIZE")
    h0 = up()
    sticks(1.5, throttle=0.5)  # centre: hover thrust, no height loop
    assert abs(up() - h0) < 0.5 and c.armed
    mode("GUIDED")
    assert c.goto(6.0, 0.0, 1.0, ap.state).ok
    assert until(sim, ap, lambda: math.hypot(sim.state[0] - 6.0, sim.state[1]) < 0.5, 12.0)
    mode("DIVE")
    assert until(sim, ap, lambda: c.mode.name == "DEPTH_HOLD", 25.0), "DIVE did not finish"
    seen.append("DEPTH_HOLD")
    assert abs(up() + 1.35) < 0.2
    mode("CRUISE")
    n0 = sim.state[0]
    run(sim, ap, 12.0)
    nose = -math.degrees(math.asin(max(-1.0, min(1.0, -2 * (sim.state[7] * sim.state[9]
                                                          - sim.state[6] * sim.state[8])))))
    assert 65.0 <= nose <= 75.0 and sim.state[0] - n0 > 1.0 and abs(up() + 1.35) < 0.2
    mode("DEPTH_HOLD")
    run(sim, ap, 8.0)
    mode("SURFACE")
    assert until(sim, ap, lambda: abs(up() + 0.3) < 0.1, 12.0)
    mode("BREACH")
    assert until(sim, ap, lambda: c.mode.name == "POSHOLD", 12.0), "BREACH did not finish"
    assert up() > 1.2
    mission = m.validate([m.MissionItem(m.NAV_LOITER_TIME, m.FRAME_MISSION, 1.0)], c.site)
    assert c.set_mission(mission).ok
    mode("AUTO")
    assert until(sim, ap, lambda: c.behaviour.runner.finished, 10.0)
    mode("RTL")
    assert until(sim, ap, lambda: not c.armed, 40.0), "RTL did not land"
    assert math.hypot(sim.state[0], sim.state[1]) < 1.0 and abs(up() - 0.228) < 0.02
    assert set(seen) | {"LAND"} == {mi.name for mi in MODES}
