"""Floor keeping (autopilot.modes.floor), pure: while the DVL says how far the floor is, no mode
sends the vehicle within FLOOR_CLEAR_M of it, a mission leg below that is flown at it and goes
on once there, and without a range nothing changes; a mission deeper than the charted floor is
refused at the upload, naming its item."""

import math

import pytest

from autopilot.commander import Commander
from autopilot.control.horizontal import HorizontalGains, PositionController
from autopilot.control.vertical import HeightController, VerticalGains
from autopilot.loop import load_values
from autopilot.mixing.allocation import Saturation
from autopilot.modes import floor
from autopilot.modes.auto import MissionRunner
from autopilot.modes.leg import CRUISE, Leg, LegParams
from autopilot.modes.nav import Nav, PilotInput, VehicleState
from autopilot.outer import outer_loops
from hauv import mission as msn

V = load_values()
P = floor.FloorParams.from_values(V)  # FLOOR_CLEAR_M 0.5, the naviator's DVL and feet
SITE = msn.site_from_values(V)


def st(h=-1.5, floor_m=None, n=5.0, e=5.0, t=10.0, climb=0.0, pitch=0.0, vel=(0.0, 0.0)):
    return VehicleState(t, (n, e), vel, h, climb, 0.0, pitch, True, 0.0, floor_m)


# the limit itself
def test_the_limit_carries_the_dvl_range_to_the_feet():
    lim = floor.limit_of(st(h=-1.5, floor_m=1.0), P)
    # DVL 0.13 m under the CG, 1.0 m over the floor; feet 0.23 m under the CG: 0.90 m clear
    assert lim.clearance_m == pytest.approx(0.90)
    assert lim.floor_depth_m == pytest.approx(2.63)
    assert lim.height_m == pytest.approx(-1.5 - (0.90 - 0.5))  # the CG down to 1.90 m
    tilted = floor.limit_of(st(h=-1.5, floor_m=1.0, pitch=math.radians(-30.0)), P)
    c, s = math.cos(math.radians(30.0)), 0.5  # a foot swings 0.2 sin(30) lower
    assert tilted.clearance_m == pytest.approx(1.0 + 0.13 * c - (0.23 * c + 0.2 * s))
    assert tilted.height_m > lim.height_m  # it may go less deep, tilted


def test_no_range_no_water_or_clearance_zero_no_limit():
    assert floor.limit_of(st(floor_m=None), P) is None
    assert floor.limit_of(st(h=0.4, floor_m=1.0), P) is None  # in the air
    off = floor.FloorParams.from_values({**V, "FLOOR_CLEAR_M": 0.0})
    assert floor.limit_of(st(floor_m=0.1), off) is None


def test_in_water_too_shallow_the_limit_stays_under_the_surface():
    lim = floor.limit_of(st(h=-0.4, floor_m=0.2), P)  # 0.1 m of clearance: 0.4 m too little
    assert lim.height_m == -V["SURFACE_DEPTH_M"]


def test_a_depth_target_below_the_limit_is_raised_and_the_sink_capped():
    s = st(h=-1.5, floor_m=1.0)
    lim = floor.limit_of(s, P)
    out, bit = floor.limit(Nav(pos_ne_m=(1.0, 2.0), height_m=-2.5), s, lim, P)
    assert bit and out.height_m == pytest.approx(-1.9) and out.pos_ne_m == (1.0, 2.0)
    assert out.sink_max_m_s == pytest.approx(math.sqrt(2 * 0.3 * 0.4))  # stops at the limit
    above, bit = floor.limit(Nav(height_m=-1.7), s, lim, P)
    assert not bit and above.height_m == -1.7  # allowed: kept, its descent capped the same
    assert above.sink_max_m_s == pytest.approx(math.sqrt(2 * 0.3 * 0.4))
    slow, _ = floor.limit(Nav(height_m=-1.7, sink_max_m_s=0.1), s, lim, P)
    assert slow.sink_max_m_s == 0.1  # a slower sink (a dive's) is kept


def test_a_sink_demand_is_slowed_near_the_limit_and_climbs_back_below_it():
    near = st(h=-1.85, floor_m=0.65)  # 0.05 m over the limit
    lim = floor.limit_of(near, P)
    assert near.height_m - lim.height_m == pytest.approx(0.05)
    out, bit = floor.limit(Nav(climb_m_s=-1.0), near, lim, P)
    assert bit and out.climb_m_s == pytest.approx(-math.sqrt(2 * 0.3 * 0.05))
    up, _ = floor.limit(Nav(climb_m_s=0.5), near, lim, P)
    assert up.climb_m_s == 0.5  # climbing is never held
    below = st(h=-1.85, floor_m=0.45)  # 0.15 m under it
    out, bit = floor.limit(Nav(climb_m_s=0.0), below, floor.limit_of(below, P), P)
    assert bit and out.climb_m_s == pytest.approx(V["HGT_KP_W"] * 0.15)


def test_the_pilots_collective_is_the_pilots():
    s = st(h=-1.85, floor_m=0.1)
    nav = Nav(tilt_rp_rad=(0.0, 0.0), thrust_frac=0.2)
    assert floor.limit(nav, s, floor.limit_of(s, P), P) == (nav, False)


def test_the_tilt_is_capped_while_the_dvl_sees_the_floor():
    s = st(floor_m=1.0)
    g_h = 0.2
    capped = floor.keep_lock(Nav(pos_ne_m=(9.0, 0.0)), floor.limit_of(s, P), P, g_h)
    assert capped.acc_max_m_s2 == pytest.approx(g_h * math.tan(math.radians(20.0)))
    assert floor.keep_lock(Nav(pos_ne_m=(9.0, 0.0)), None, P, g_h).acc_max_m_s2 is None
    pos = PositionController(HorizontalGains.from_values(V))
    hgt = HeightController(VerticalGains.from_values(V))
    a_n, a_e, _ = outer_loops(pos, hgt, 0.02, capped, s, False, Saturation(), False, 10.0)
    assert math.hypot(a_n, a_e) == pytest.approx(capped.acc_max_m_s2)


# legs
def _fly_leg(leg: Leg, states) -> list[Nav]:
    return [leg.update(s) for s in states]


def test_a_leg_below_the_floor_is_flown_upright_at_the_clearance_and_arrives_there():
    params = LegParams.from_values(V)
    leg = Leg(lambda: params, 10.0, 5.0, -2.5)
    # under water at 5, 5: the floor 2.63 m deep (limit 1.90 m); the leg is 5 m: CRUISE's
    _fly_leg(leg, [st(h=-1.5, floor_m=1.0, t=1.0)])
    assert leg.floored and leg.height_sp_m == pytest.approx(-1.9)
    _fly_leg(leg, [st(h=-1.9, floor_m=0.6, t=2.0 + k) for k in range(5)])
    assert leg.phase != CRUISE and not leg.arrived  # upright: the DVL keeps the floor
    _fly_leg(leg, [st(h=-1.9, floor_m=0.6, n=10.0, t=9.0)])
    assert leg.arrived and leg.target[2] == -2.5  # there, as deep as the floor lets it
    free = Leg(lambda: params, 10.0, 5.0, -2.5)  # the same leg without a range: cruises
    _fly_leg(free, [st(h=-2.5, t=1.0 + k) for k in range(3)])
    assert free.phase == CRUISE and not free.floored


def test_without_a_range_a_leg_flies_as_before():
    params = LegParams.from_values(V)
    off = LegParams.from_values({**V, "FLOOR_CLEAR_M": 0.0})
    states = [st(h=-1.5 - 0.05 * k, n=5.0 + 0.3 * k, t=1.0 + k, climb=-0.05)
              for k in range(30)]
    a, b = Leg(lambda: params, 10.0, 5.0, -2.5), Leg(lambda: off, 10.0, 5.0, -2.5)
    assert _fly_leg(a, states) == _fly_leg(b, states)
    assert not a.floored


def test_a_mission_leg_at_the_clearance_is_said_reached_and_the_mission_goes_on():
    items = [msn.MissionItem(msn.NAV_WAYPOINT, lat_deg=lat, lon_deg=lon, alt_m=alt)
             for lat, lon, alt in ((*msn.from_local(10.0, 5.0, SITE), -2.5),
                                   (*msn.from_local(10.0, 5.0, SITE), -1.0))]
    said = []
    r = MissionRunner(msn.Mission(tuple(items)), SITE, V, lambda: LegParams.from_values(V),
                      say=said.append)
    r.update(st(h=-1.9, floor_m=0.6, n=10.0, t=1.0))  # there, still, as deep as it may
    assert r.flown_seq == 0 and r.seq == 1
    assert said == ["Mission: item 0 reached 0.60 m above its depth, held off the floor "
                    "(FLOOR_CLEAR_M); on to the next"]


# the commander: every mode's demand, and what it says
def _commander(**values) -> tuple[Commander, list[tuple[str, int]]]:
    c = Commander({**V, **values})
    told: list[tuple[str, int]] = []
    c.listeners.append(lambda text, sev: told.append((text, sev)))
    c.update(st(h=0.23), ready=True)
    assert c.arm(st(h=0.23)).ok and c.takeoff(1.0, st(h=0.23)).ok
    c.update(st(h=0.23), ready=True)
    return c, told


def test_depth_hold_stops_the_sticks_descent_at_the_clearance_and_says_so_once():
    c, told = _commander()
    assert c.set_mode("DEPTH_HOLD", st(h=-1.5)).ok
    c.manual(PilotInput(10.0, throttle=0.0))  # full down
    navs = [c.update(st(h=-1.88, floor_m=0.62, t=10.0 + 0.1 * k), ready=True)
            for k in range(5)]
    assert all(n.climb_m_s == pytest.approx(-math.sqrt(2 * 0.3 * 0.02)) for n in navs)
    floors = [t for t, _ in told if t.startswith("Floor:")]
    assert floors == ["Floor: DEPTH_HOLD's descent stopped at 1.90 m, FLOOR_CLEAR_M 0.5 m "
                      "over the floor the DVL sees 2.63 m down"]
    assert [s for t, s in told if t.startswith("Floor:")] == [4]  # MAV_SEVERITY_WARNING


def test_a_guided_target_below_the_clearance_is_held_at_it_and_said():
    c, told = _commander()
    assert c.goto(6.0, 5.0, -2.2, st(h=-1.5)).ok
    nav = c.update(st(h=-1.5, floor_m=1.0), ready=True)
    assert nav.height_m == pytest.approx(-1.9) and nav.acc_max_m_s2 is not None
    assert any(t.startswith("Floor: the GUIDED target's depth 2.20 m stopped at 1.90 m")
               for t, _ in told), told


def test_a_dive_onto_the_floor_hands_over_at_the_clearance():
    c, told = _commander()
    assert c.dive(2.5, st(h=-0.5)).ok
    c.update(st(h=-0.5, floor_m=2.0, t=11.0), ready=True)
    for k in range(3):  # at the limit, still: the dive is done there
        c.update(st(h=-1.9, floor_m=0.6, t=12.0 + k), ready=True)
    assert c.mode.name == "DEPTH_HOLD"
    assert any("DIVE: at depth: as deep as FLOOR_CLEAR_M lets it" in t for t, _ in told)
    assert c.behaviour.hold_h == pytest.approx(-1.9)


@pytest.mark.parametrize("mode", ["DEPTH_HOLD", "GUIDED", "CRUISE", "SURFACE", "DIVE"])
def test_without_a_range_every_demand_is_as_with_floor_keeping_off(mode):
    on, _ = _commander()
    off, _ = _commander(FLOOR_CLEAR_M=0.0)
    for c in (on, off):
        assert c.set_mode(mode, st(h=-1.5)).ok
        c.manual(PilotInput(10.0, throttle=0.2))
        if mode == "GUIDED":
            assert c.goto(9.0, 5.0, -2.2, st(h=-1.5)).ok
    states = [st(h=-1.5 - 0.02 * k, t=10.0 + 0.1 * k, climb=-0.2) for k in range(20)]
    assert [on.update(s, True) for s in states] == [off.update(s, True) for s in states]


# the chart: at the upload
def _sloped(**more) -> msn.Site:
    return msn.site_from_values({**V, "floor_slope_deg": 12.0, "floor_downhill_deg": 180.0,
                                 "floor_ref_n_m": 4.0, **more})


def _wp(site: msn.Site, n: float, alt: float) -> msn.MissionItem:
    lat, lon = msn.from_local(n, 0.0, site)
    return msn.MissionItem(msn.NAV_WAYPOINT, lat_deg=lat, lon_deg=lon, alt_m=alt)


def test_the_chart_is_the_declared_floor():
    site = _sloped()
    assert site.sloped and not SITE.sloped
    assert site.floor_depth_m(4.0, 0.0) == pytest.approx(3.0)
    assert site.floor_depth_m(12.0, 0.0) == pytest.approx(3.0 - 8.0 * math.tan(math.radians(12)))
    assert site.floor_depth_m(40.0, 0.0) == 0.0  # the shore
    assert site.depth_allowed_m(-10.0, 0.0) == site.max_depth_m  # deeper: the pool's bound
    assert SITE.depth_allowed_m(100.0, -3.0) == SITE.max_depth_m == V["water_depth_m"] - 0.3


def test_a_leg_deeper_than_the_charted_floor_is_refused_naming_it():
    site = _sloped()
    items = [msn.MissionItem(msn.NAV_TAKEOFF, alt_m=1.0), _wp(site, 4.0, 1.0),
             _wp(site, 4.0, -1.5), _wp(site, 12.0, -1.5)]
    with pytest.raises(msn.MissionError) as e:
        msn.validate(items, site)
    assert e.value.seq == 3 and e.value.field == "z"
    assert str(e.value) == ("item 3: NAV_WAYPOINT: depth 1.50 m is below the charted floor "
                            "there: 1.30 m deep, less 0.3 m")
    assert msn.validate(items, SITE)  # a flat chart: as before
    assert msn.validate(items[:3] + [_wp(site, 12.0, -0.9)], site)  # over it: taken


def test_a_leg_is_refused_where_it_starts_too():
    site = _sloped()
    # from deep water up the slope, then back down at a depth its start has no room for
    items = [_wp(site, 5.0, -1.0), _wp(site, 12.0, -0.9), _wp(site, 4.0, -1.2)]
    assert msn.validate(items[:2], site)
    with pytest.raises(msn.MissionError) as e:
        msn.validate(items, site)
    assert e.value.seq == 2 and "where its leg starts" in str(e.value)


def test_goto_and_dive_deeper_than_the_charted_floor_are_refused():
    values = {**V, "floor_slope_deg": 12.0, "floor_downhill_deg": 180.0, "floor_ref_n_m": 4.0}
    c, _ = _commander(**{k: values[k] for k in ("floor_slope_deg", "floor_downhill_deg",
                                                "floor_ref_n_m")})
    r = c.goto(12.0, 0.0, -1.5, st(h=-1.0))
    assert not r.ok and r.reason == "Goto: below the charted floor there, 1.30 m deep"
    assert c.goto(12.0, 0.0, -0.9, st(h=-1.0)).ok
    r = c.dive(1.5, st(h=-0.5, n=12.0, e=0.0))
    assert not r.ok and "too near the charted floor here, 1.30 m deep" in r.reason
