"""Under water, a goto arrives and stays (in process, lockstep, the truth checked): the cruise
leg rotates upright by what it coasts, the arrival waits until the vehicle is still and upright,
and the position loop holds it with the tilt that water allows (weight less buoyancy, 0.7 N,
is all that a tilt can turn sideways), slewed, so the turn does not lift it off its depth."""

from __future__ import annotations

import math

import pytest

from tests.helpers.flight import Flight

pytestmark = pytest.mark.sitl

TARGET = (8.0, 0.0, -1.0)  # 5 m from the dive point: a cruise leg (CRUISE_MIN_M 1.5 m)
HOLD_S = 20.0


@pytest.mark.parametrize("seed", [3])  # its gyro bias, 10 mrad/s, is 3 sigma
def test_under_water_a_goto_arrives_still_and_stays(seed):
    f = Flight(seed=seed)
    f.takeoff(1.5)
    f.goto(3.0, 0.0, -1.0)  # dives away from the pad
    f.run(3.0)
    assert f.c.goto(*TARGET, f.ap.state).ok
    assert f.run(60.0, lambda: f.c.behaviour.leg.phase == "cruise")
    assert f.run(60.0, lambda: f.c.behaviour.leg.arrived)
    s = f.sim.body.state
    assert math.hypot(s[3], s[4]) < 0.12 and abs(s[5]) < 0.12, s[3:6]  # still, by the truth
    there = f.pos
    worst_pos = worst_depth = 0.0
    end = f.t + HOLD_S
    while f.t < end:
        f.step()
        worst_pos = max(worst_pos, math.hypot(f.pos[0] - there[0], f.pos[1] - there[1]))
        worst_depth = max(worst_depth, abs(f.height - TARGET[2]))
    assert worst_pos <= 0.5, worst_pos  # it stays where it arrived ...
    assert worst_depth <= 0.1, worst_depth  # ... at its depth
    off = math.hypot(f.pos[0] - TARGET[0], f.pos[1] - TARGET[1])
    assert off <= f.ap.v["WP_RADIUS_W_M"], off  # and there: dead reckoning's error only
