"""The failsafe state machine, the pre-arm checks and the GPS gate, pure (time passed in)."""

import math
from dataclasses import replace

import pytest

from autopilot import failsafe as fs
from autopilot import prearm
from autopilot.commander import Commander
from autopilot.estimation.horizontal import HorizontalFilter, HorizontalParams
from autopilot.loop import load_values
from autopilot.messages import GpsFix
from autopilot.modes.nav import VehicleState
from hauv import media
from hauv import mission as m

V = load_values()
AIR = fs.Watch(time_s=0.0, flying=True, in_water=False, height_m=1.5, medium=media.AIR,
               across=None, battery_v=16.0, gcs_silent_s=None, gps_refused_s=0.0,
               estimate_finite=True)
WATER = replace(AIR, in_water=True, height_m=-1.2, medium=media.WATER)


def run(f: fs.Failsafes, w: fs.Watch, seconds: float, dt: float = 0.1, **change) -> list:
    """Trips over `seconds` from w.time_s, with fields changing as given (callables of t)."""
    trips, t = [], w.time_s
    while t < w.time_s + seconds - 1e-9:
        t += dt
        now = replace(w, time_s=t, **{k: fn(t) if callable(fn) else fn
                                      for k, fn in change.items()})
        trips += f.update(now)
    return trips


def values(**kw) -> dict:
    return {**V, **kw}


def test_action_codes_by_medium():
    assert fs.action_mode(0, False) is None
    assert fs.action_mode(1, False) == fs.action_mode(1, True) == "RTL"  # RTL surfaces first
    assert fs.action_mode(2, False) == "LAND" and fs.action_mode(2, True) == "SURFACE"


def test_gcs_loss_in_the_air_returns_after_the_timeout():
    f = fs.Failsafes(values(FS_GCS_ENABLE=1))
    assert run(f, AIR, 5.0, gcs_silent_s=None) == []  # never heard: nothing to lose
    trips = run(f, AIR, 10.0, gcs_silent_s=lambda t: t - 0.0)
    (trip,) = trips
    assert trip.mode == "RTL" and trip.severity == fs.CRITICAL and fs.GCS in f.active
    assert "no ground station for 5 s" in trip.text
    (back,) = f.update(replace(AIR, time_s=20.0, gcs_silent_s=0.2))
    assert back.cleared and fs.GCS not in f.active


def test_gcs_loss_is_off_by_default_and_ignored_on_the_ground():
    assert run(fs.Failsafes(V), AIR, 10.0, gcs_silent_s=lambda t: t) == []
    assert run(fs.Failsafes(values(FS_GCS_ENABLE=1)), replace(AIR, flying=False), 10.0,
               gcs_silent_s=lambda t: t) == []


def test_gcs_loss_under_water_goes_on_and_returns_only_after_surfacing():
    f = fs.Failsafes(values(FS_GCS_ENABLE=1, FS_GCS_ACTION=1, FS_GCS_TIMEOUT_S=5.0))
    (warn,) = run(f, WATER, 30.0, gcs_silent_s=lambda t: t)
    assert warn.mode is None and warn.severity == fs.WARNING and "under water" in warn.text
    surfaced = replace(AIR, time_s=30.0)
    trips = run(f, surfaced, 4.9, gcs_silent_s=lambda t: t)
    assert trips == []  # the radio gets FS_GCS_TIMEOUT_S after surfacing to come back
    (act,) = run(f, replace(surfaced, time_s=34.9), 0.3, gcs_silent_s=lambda t: t)
    assert act.mode == "RTL" and act.severity == fs.CRITICAL


def test_gcs_heard_after_surfacing_means_no_return():
    f = fs.Failsafes(values(FS_GCS_ENABLE=1))
    run(f, WATER, 20.0, gcs_silent_s=lambda t: t)
    trips = run(f, replace(AIR, time_s=20.0), 10.0, gcs_silent_s=lambda t: 0.5)
    assert [t.cleared for t in trips] == [True]


def test_battery_low_and_critical_by_medium():
    f = fs.Failsafes(V)
    assert run(f, AIR, 2.9, battery_v=13.9) == []  # under BATT_LOW_V, not yet BATT_LOW_S
    (low,) = run(f, replace(AIR, time_s=2.9), 0.2, battery_v=13.9)
    assert low.kind == fs.BATT_LOW and low.mode == "RTL" and low.severity == fs.WARNING
    crit = run(f, replace(AIR, time_s=3.1), 3.3, battery_v=13.0)
    assert [(t.kind, t.mode, t.severity) for t in crit] == [(fs.BATT_CRT, "LAND", fs.EMERGENCY)]
    assert f.grave
    g = fs.Failsafes(V)
    (under,) = run(g, WATER, 3.1, battery_v=13.9)
    assert under.mode == "RTL"  # which surfaces first: it breaches where it is
    (crit_w,) = run(g, replace(WATER, time_s=3.1), 3.3, battery_v=13.0)
    assert crit_w.mode == "SURFACE"


def test_battery_sag_shorter_than_the_timer_and_no_telemetry_do_nothing():
    f = fs.Failsafes(V)
    assert run(f, AIR, 20.0, battery_v=lambda t: 13.0 if int(t) % 3 == 0 else 16.0) == []
    assert run(f, AIR, 20.0, battery_v=math.nan) == []


def test_battery_failsafe_clears_only_on_the_ground_with_a_good_battery():
    f = fs.Failsafes(V)
    run(f, AIR, 4.0, battery_v=13.9)
    assert run(f, replace(AIR, time_s=4.0), 2.0, battery_v=16.0) == []  # still flying
    (cleared,) = run(f, replace(AIR, time_s=6.0, flying=False), 0.2, battery_v=16.0)
    assert cleared.cleared and not f.active


def test_fences_trip_once_and_clear_inside_the_margin():
    f = fs.Failsafes(values(FENCE_ALT_M=5.0, FENCE_MARGIN_M=0.3))
    trips = run(f, AIR, 6.0, height_m=lambda t: t)
    assert [(t.kind, t.mode) for t in trips] == [(fs.FENCE_ALT, "RTL")]
    assert run(f, replace(AIR, time_s=6.0), 1.0, height_m=4.8) == []  # inside, not by margin
    (cleared,) = run(f, replace(AIR, time_s=7.0), 0.2, height_m=4.6)
    assert cleared.cleared
    g = fs.Failsafes(values(FENCE_DEPTH_M=2.0, FENCE_ACTION=2))
    (deep,) = run(g, WATER, 1.0, height_m=-2.1)
    assert deep.kind == fs.FENCE_DEPTH and deep.mode == "SURFACE" and "2.10 m" in deep.text
    assert run(fs.Failsafes(values(FENCE_ENABLE=0)), WATER, 1.0, height_m=-9.0) == []


NAVIATOR_WET = (True,) * 8
NAVIATOR_DRY = (False,) * 8
SPLIT = (False,) * 4 + (True,) * 4  # the upper layer out, the lower one still in


def breach(t0: float, rise_m_s: float, split_s: float) -> dict:
    """A breach from DIVE_DEPTH_M: the CG rising at rise_m_s from t0, the rotors split for
    split_s once the upper layer reaches the surface (CG 0.09 m under it), then every one dry
    (the loop's across None: no rotor left where the mode is not going)."""
    def h(t):
        return -1.35 + rise_m_s * (t - t0)

    def phase(t):
        up = (h(t) + 0.09) / rise_m_s  # s since the upper layer came out
        return 0 if up < 0.0 else (1 if up < split_s else 2)

    return {"height_m": h, "in_water": lambda t: h(t) < 0.0,
            "medium": lambda t: (media.WATER, media.CROSSING, media.AIR)[phase(t)],
            "across": lambda t: media.AIR if phase(t) < 2 else None,
            "wet": lambda t: (NAVIATOR_WET, SPLIT, NAVIATOR_DRY)[phase(t)]}


@pytest.mark.parametrize("across, back", [(media.WATER, "BREACH"), (media.AIR, "DIVE")])
def test_a_stuck_crossing_goes_back_where_it_came_from(across, back):
    f = fs.Failsafes(V)
    diving = across == media.WATER
    start = replace(AIR, height_m=0.1 if diving else -0.1, in_water=not diving, across=across,
                    medium=media.AIR if diving else media.CROSSING, wet=SPLIT)
    # a dive bouncing off the surface, out of the band; a breach hanging on the upper layer
    # with the CG bobbing across the surface: one crossing, whatever the CG does meanwhile
    wave = (lambda t: 0.1 if t % 1.5 < 1.0 else 0.8) if diving else (
        lambda t: -0.1 if t % 1.5 < 1.0 else 0.05)
    trips = run(f, start, 5.0, height_m=wave, in_water=lambda t: wave(t) < 0.0)
    assert [(t.kind, t.mode) for t in trips] == [(fs.CROSSING, back)]
    assert trips[0].text.startswith("Failsafe: surface crossing not done in 4 s (")
    # after the trip the way back is the same crossing: stuck again, it does not trip again
    assert run(f, replace(start, time_s=5.0), 10.0,
               across=media.AIR if diving else media.WATER) == []
    (over,) = run(f, replace(start, time_s=15.0), 1.2, across=None)
    assert over.cleared and fs.CROSSING not in f.active


@pytest.mark.parametrize("pattern", ["in the band", "alternating", "falling back deep"])
def test_a_one_layer_vehicle_bobbing_at_the_surface_goes_back_under_water(pattern):
    # a flat quad's breach: its four rotors cross together, so they are never split between
    # the media; each time they come to the surface the cut slows them all, and the vehicle
    # sinks back (1.7 Hz)
    def h(t):
        return -0.085 - 0.065 * math.cos(2.0 * math.pi * 1.7 * (t - 3.0))

    if pattern == "falling back deep":  # each bob from below the crossing band (0.5 m)
        def h(t):
            return -0.45 - 0.44 * math.cos(math.pi * (t - 3.0))

    def out(t):  # alternating: all four dry for a moment at the top of each bob
        return pattern == "alternating" and h(t) > -0.04

    start = replace(WATER, height_m=-1.2, across=media.AIR, wet=(True,) * 4)
    f = fs.Failsafes(V)
    assert run(f, start, 3.0, height_m=lambda t: -1.2 + 0.2 * t) == []  # rising to it
    bob = replace(start, time_s=3.0)
    trips = run(f, bob, 8.0, dt=0.01, height_m=h, in_water=True,
                across=lambda t: None if out(t) else media.AIR,
                medium=lambda t: media.AIR if out(t) else media.WATER,
                wet=lambda t: (not out(t),) * 4)
    (trip,) = trips
    assert trip.kind == fs.CROSSING and trip.mode == "DIVE" and trip.severity == fs.CRITICAL
    began = 3.47 if pattern == "falling back deep" else 3.01  # the CG in the band
    assert began + 4.0 - 0.01 <= f.active[fs.CROSSING] <= began + 4.0 + 0.01
    if pattern == "in the band":
        assert trip.text == ("Failsafe: surface crossing not done in 4 s (to the air: 4 of 4 "
                             "rotors still wet, the CG at most 0.02 m under the surface): "
                             "back down into the water")
    # DIVE: back under water, every rotor wet where the mode is going: over a second later
    (over,) = run(f, replace(bob, time_s=11.0, height_m=-0.3), 1.2, across=None)
    assert over.cleared


@pytest.mark.parametrize("split_s", [0.4, 0.7, 1.7])
def test_the_naviators_breaches_do_not_trip(split_s):
    # the pool's 0.4-0.7 s with the upper layer out and the lower one still wet, 1.7 s in
    # waves; rising from DIVE_DEPTH_M at 0.7 m/s (from the crossing band, 0.5 m under the
    # surface, 0.6 s more), or slowly, at 0.25 m/s (1.6 s more)
    for rise_m_s in (0.7, 0.25):
        f = fs.Failsafes(V)
        assert run(f, replace(WATER, across=media.AIR), 10.0,
                   **breach(0.0, rise_m_s, split_s)) == []
        assert f._cross is None and not f.active


@pytest.mark.parametrize("split_s", [0.4, 0.7, 1.7])
def test_the_naviators_dives_do_not_trip(split_s):
    # from BREACH_ALT_M at DIVE_SPEED_M_S, then the rotors split for split_s and every one wet
    def h(t):
        return max(1.5 - 1.0 * t, -1.35)

    def phase(t):
        low = t - 1.41  # s since the lower layer went in (its hub 0.09 m under the surface)
        return 0 if low < 0.0 else (1 if low < split_s else 2)

    f = fs.Failsafes(V)
    assert run(f, replace(AIR, across=media.WATER), 10.0, height_m=h,
               in_water=lambda t: h(t) < 0.0,
               medium=lambda t: (media.AIR, media.CROSSING, media.WATER)[phase(t)],
               across=lambda t: media.WATER if phase(t) < 2 else None,
               wet=lambda t: (NAVIATOR_DRY, SPLIT, NAVIATOR_WET)[phase(t)]) == []
    assert f._cross is None and not f.active


def test_waves_washing_over_a_vehicle_that_is_not_crossing_do_not_trip():
    # holding in SURFACE under the waves, a trough uncovers the upper layer (the rotors split,
    # the mode asking for the water they are not all in); hovering low in POSHOLD, crests wet
    # the lower one: the CG is where the mode asks, so neither is a crossing, however long
    f = fs.Failsafes(V)

    def trough(t):
        return t % 3.0 < 1.2

    assert run(f, replace(WATER, height_m=-0.3), 60.0,
               medium=lambda t: media.CROSSING if trough(t) else media.WATER,
               across=lambda t: media.WATER if trough(t) else None,
               height_m=lambda t: -0.3 + 0.1 * math.sin(t)) == []
    assert run(f, replace(AIR, height_m=0.25, time_s=60.0), 60.0,
               medium=media.CROSSING, across=media.AIR, wet=SPLIT) == []
    assert f._cross is None and not f.active


def test_a_crossing_timeout_that_reports_only_or_is_off():
    stuck = replace(WATER, height_m=-0.05, across=media.AIR, wet=(True,) * 4)
    (trip,) = run(fs.Failsafes(values(FS_CROSS_ACTION=0)), stuck, 6.0)
    assert trip.mode is None and trip.text.endswith(": report only")
    assert run(fs.Failsafes(values(FS_CROSS_S=0.0)), stuck, 60.0) == []
    f = fs.Failsafes(values(FS_CROSS_S=10.0))
    (late,) = run(f, stuck, 12.0)
    assert "not done in 10 s" in late.text and 10.1 <= f.active[fs.CROSSING] < 10.25


def test_a_quick_crossing_and_a_pause_at_the_surface_are_fine():
    f = fs.Failsafes(V)
    assert run(f, replace(AIR, height_m=0.1, across=media.WATER), 0.7) == []
    assert run(f, replace(WATER, height_m=-0.3, time_s=0.7), 30.0) == []  # SURFACE holds
    assert run(fs.Failsafes(values(FS_CROSS_S=0.0)), replace(AIR, height_m=0.1,
                                                             across=media.WATER), 20.0) == []


def test_estimator_divergence_lands_or_surfaces():
    f = fs.Failsafes(V)
    (trip,) = run(f, AIR, 2.0, gps_refused_s=lambda t: t)
    assert trip.kind == fs.EKF and trip.mode == "LAND" and "GPS refused" in trip.text
    (back,) = f.update(replace(AIR, time_s=3.0))
    assert back.cleared
    (nan,) = fs.Failsafes(V).update(replace(WATER, estimate_finite=False))
    assert nan.mode == "SURFACE" and "not finite" in nan.text
    (baro,) = run(fs.Failsafes(V), AIR, 2.0, baro_unfused_s=lambda t: t)
    assert baro.mode == "LAND" and "barometer implausible for 1." in baro.text


def test_sim_link_loss_and_return():
    f = fs.Failsafes(V)
    assert f.sim_link(math.nan, 0.0) is None  # no frame yet: nothing lost
    assert f.sim_link(0.29, 1.0) is None
    lost = f.sim_link(0.31, 1.0)
    assert lost.severity == fs.EMERGENCY and "rotors stopped" in lost.text and f.grave
    assert f.sim_link(2.0, 1.0) is None  # said once
    assert f.sim_link(0.0, 1.0).cleared and not f.active


def test_gps_gate_refuses_a_jump_resets_after_a_while_and_takes_gps_after_a_gap():
    h = HorizontalFilter(HorizontalParams(1.0, gate_m=3.0, reset_s=5.0),
                         origin_deg=(40.0, -74.0))
    deg_per_m = 1.0 / 111_195.0

    def fix(t: float, north_m: float) -> None:
        h.gps(GpsFix(t, True, (0.0, 0.0, 0.0), 40.0 + north_m * deg_per_m, -74.0))

    for k in range(10):
        fix(0.1 * k, 0.0)
    for k in range(10, 40):  # a 20 m glitch for 3 s: refused
        fix(0.1 * k, 20.0)
        assert abs(h.pos_ne_m[0]) < 0.1
    assert h.refused_s(3.9) == pytest.approx(2.9)
    for k in range(40, 62):
        fix(0.1 * k, 20.0)
    assert h.resets == 1 and h.pos_ne_m[0] == pytest.approx(20.0, abs=0.1)
    assert h.refused_s(6.2) == 0.0
    fix(20.0, 30.0)  # after a gap (under water): taken, not refused
    assert h.pos_ne_m[0] == pytest.approx(30.0, abs=0.1) and h.refused_since is None


def test_param_consistency_checks():
    assert prearm.param_failures(V) == []
    bad = prearm.param_failures(values(BATT_CRT_V=14.5, RTL_ALT_M=12.0, DIVE_DEPTH_M=2.4))
    assert any("BATT_CRT_V 14.5 must be below BATT_LOW_V" in b for b in bad)
    assert any("RTL_ALT_M 12 is not inside FENCE_ALT_M" in b for b in bad)
    assert any("DIVE_DEPTH_M 2.4 is not inside FENCE_DEPTH_M" in b for b in bad)
    assert prearm.param_failures(values(FENCE_ENABLE=0, RTL_ALT_M=12.0)) == []


def test_one_fence_rule_for_takeoff_goto_every_mission_item_and_the_arming():
    """Checked when a target arrives, with the reason, and again at the arming (the fences
    may have changed since the upload)."""
    site = m.site_from_values(V)
    lat, lon = m.from_local(4.0, 0.0, site)
    deep = m.Mission((m.MissionItem(m.NAV_TAKEOFF, alt_m=1.5),
                      m.MissionItem(m.NAV_WAYPOINT, m.FRAME_GLOBAL_RELATIVE_ALT_INT,
                                    lat_deg=lat, lon_deg=lon, alt_m=-2.4)))
    c = Commander(V)
    c.ready = True
    why = ("mission item 1: 2.40 m deep, not inside FENCE_DEPTH_M 2.5 m less FENCE_MARGIN_M "
           "(the depth fence)")
    assert prearm.mission_failures(deep, site, V) == [why]
    before = c.mission
    r = c.set_mission(deep)  # refused at the upload, the old mission kept
    assert not r.ok and r.reason == f"Mission: {why}" and c.mission is before
    st = VehicleState(1.0, (0.0, 0.0), (0.0, 0.0), 0.23, 0.0, 0.0, 0.0, True)
    assert c.arm(st).ok
    r = c.takeoff(50.0, st)
    assert not r.ok and r.reason == ("Takeoff: 50.0 m high, not inside FENCE_ALT_M 10 m less "
                                     "FENCE_MARGIN_M (the altitude fence)")
    assert c.guided_target is None or c.guided_target[2] != 50.0
    r = c.goto(4.0, 0.0, 9.9, st)
    assert not r.ok and "not inside FENCE_ALT_M" in r.reason  # within the fence, not its margin
    assert c.takeoff(9.5, st).ok and c.disarm(st).ok
    # uploaded inside the fences, then the fence moved: the arming refuses it
    c.v = dict(V, FENCE_DEPTH_M=3.0)
    assert c.set_mission(deep).ok
    c.v = V
    r = c.start_mission(st)
    assert not r.ok and r.reason == f"Arm: {why}" and not c.armed


def test_a_failsafe_mode_is_not_replaced_by_a_weaker_one():
    c = Commander(V)
    c.ready = True
    st = VehicleState(1.0, (3.0, 0.0), (0.0, 0.0), 1.5, 0.0, 0.0, 0.0, True)
    assert c.arm(st).ok and c.takeoff(1.5, st).ok
    c.update(st, True)
    c.failsafe(fs.Trip(fs.BATT_CRT, "Failsafe: battery critical", fs.EMERGENCY, "LAND"), st)
    c.failsafe(fs.Trip(fs.GCS, "Failsafe: no ground station", fs.CRITICAL, "RTL"), st)
    assert c.mode.name == "LAND" and c.fs_mode == "LAND"
    assert c.events[-1] == "Failsafe: no ground station"  # said, all the same


def flying_commander(mode_name: str = "GUIDED"):
    c = Commander(V)
    c.ready = True
    st = VehicleState(1.0, (3.0, 0.0), (0.0, 0.0), 1.5, 0.0, 0.0, 0.0, True)
    assert c.arm(st).ok and c.takeoff(1.5, st).ok
    c.update(st, True)
    if mode_name != "GUIDED":
        assert c.set_mode(mode_name, st).ok
    return c, st


def test_a_landing_is_not_climbed_out_of_for_an_rtl():
    c, st = flying_commander("LAND")  # the pilot's landing
    c.failsafe(fs.Trip(fs.BATT_LOW, "Failsafe: battery low", fs.WARNING, "RTL"), st)
    assert c.mode.name == "LAND"


def test_estimator_divergence_during_a_landing_makes_it_level():
    c, st = flying_commander("LAND")
    assert not c.behaviour.level
    c.failsafe(fs.Trip(fs.EKF, "Failsafe: estimator diverged", fs.CRITICAL, "LAND"), st)
    assert c.mode.name == "LAND" and c.behaviour.level and c.behaviour.lander.target is None


def test_a_stuck_breach_on_a_failsafe_rtl_ends_at_the_surface():
    c, st = flying_commander()
    c.failsafe(fs.Trip(fs.BATT_LOW, "Failsafe: battery low", fs.WARNING, "RTL"), st)
    c.failsafe(fs.Trip(fs.CROSSING, "Failsafe: crossing", fs.CRITICAL, "DIVE"), st)
    assert c.mode.name == "SURFACE" and c.fs_mode == "SURFACE"
    d, st = flying_commander()  # the pilot's own breach: back down, to try again
    d.failsafe(fs.Trip(fs.CROSSING, "Failsafe: crossing", fs.CRITICAL, "DIVE"), st)
    assert d.mode.name == "DIVE"


def test_a_guided_target_beyond_a_fence_or_5_km_is_refused():
    c, st = flying_commander()
    for args, why in (((1e30, 0.0, 1.5), "beyond 5000 m"), ((3.0, 0.0, 10.5), "altitude fence"),
                      ((3.0, 0.0, -2.6), "depth fence")):
        r = c.goto(*args, st)
        assert not r.ok and why in r.reason, r
    assert c.goto(3.0, 0.0, 9.0, st).ok and c.guided_target == (3.0, 0.0, 9.0)
