"""One parameter table: a value set over MAVLink is in force at once for every reader, a mission
already flying included; what is made of values is made again only after a set; a refused set
changes nothing; the values set from a ground station are the ones a state dir keeps."""

import math

from autopilot import paramtable
from autopilot.commander import Commander
from autopilot.modes.leg import LegParams
from hauv import mission as m
from tests.helpers.flight import Flight


def waypoint(site: m.Site, north_m: float, east_m: float, height_m: float) -> m.MissionItem:
    lat, lon = m.from_local(north_m, east_m, site)
    return m.MissionItem(m.NAV_WAYPOINT, m.FRAME_GLOBAL_RELATIVE_ALT_INT, lat_deg=lat,
                         lon_deg=lon, alt_m=height_m)


def test_a_waypoint_radius_set_mid_mission_is_flown_at_once():
    """WP_RADIUS_M 0.5 -> 3 m by PARAM_SET on the way to the first waypoint: that waypoint
    and the next are taken about 3 m short, far outside the old radius."""
    f = Flight()
    f.boot()
    site = f.c.site
    first, second = (6.0, 0.0), (6.0, 8.0)
    mission = m.validate([m.MissionItem(m.NAV_TAKEOFF, alt_m=1.5),
                          waypoint(site, *first, 1.5), waypoint(site, *second, 1.5)], site)
    assert f.c.set_mission(mission).ok and f.c.start_mission(f.ap.state).ok
    assert f.run(40.0, lambda: f.c.mission_seq == 1 and f.pos[0] > 1.0)  # under way
    assert f.ap.v["WP_RADIUS_M"] == 0.5
    f.param("WP_RADIUS_M", 3.0)  # as a ground station sends it: PARAM_SET to the GCS link

    def off(target: tuple[float, float]) -> float:
        return math.hypot(f.pos[0] - target[0], f.pos[1] - target[1])
    assert f.run(30.0, lambda: f.c.mission_seq == 2)
    assert 2.0 < off(first) < 3.6, off(first)
    assert f.run(30.0, lambda: f.c.mission_seq == 3)
    assert 2.0 < off(second) < 3.6, off(second)


def test_a_set_reaches_legs_and_a_runner_made_before_it():
    table = paramtable.load()
    c = Commander(table)
    site = c.site
    c.set_mission(m.validate([waypoint(site, 6.0, 0.0, 1.5)], site))
    runner = c.mission_runner()
    assert runner.leg_params().radius_m == 0.5
    assert table.set("WP_RADIUS_M", 2.5) == (True, "")
    assert table.set("CRUISE_PITCH_DEG", 66.0)[0]
    assert runner.leg_params().radius_m == 2.5 and c.mission_runner() is runner
    assert runner.leg_params().cruise_pitch_rad == math.radians(66.0)
    assert c.leg_params() is runner.leg_params()  # one LegParams, made once per set


def test_a_derived_value_is_made_again_only_after_a_set():
    table = paramtable.load()
    made = []

    def build(v):
        made.append(1)
        return LegParams.from_values(v)
    lp = table.derived(build)
    for _ in range(100):
        lp()
    assert len(made) == 1
    told = []
    table.subscribe(told.append)
    assert table.set("WP_HGT_TOL_M", 0.3)[0]
    assert lp().height_tol_m == 0.3 and lp().height_tol_m == 0.3
    assert len(made) == 2 and told == ["WP_HGT_TOL_M"]


def test_a_refused_set_changes_nothing_and_says_why():
    table = paramtable.load()
    told = []
    table.subscribe(told.append)
    before = (table.version, dict(table.values))
    for name, value, why in (("WP_RADIUS_M", 500.0, "outside"), ("ALLOC_ITER", 2.5, "whole"),
                             ("NO_SUCH", 1.0, "no such"), ("RATE_KP", math.nan, "finite"),
                             ("mass_kg", 2.0, "no such")):  # the vehicle's: not a GCS's
        ok, reason = table.set(name, value)
        assert not ok and why in reason, (name, reason)
    assert (table.version, dict(table.values)) == before and told == []


def test_the_sets_from_a_ground_station_are_what_a_state_dir_keeps():
    table = paramtable.load({"CUT_BAND_M": 0.1, "water_depth_m": 3.0}, {"RATE_KP": 10.0})
    assert table.values["CUT_BAND_M"] == 0.1 and table.values["water_depth_m"] == 3.0
    assert table.changed() == {"RATE_KP": 10.0}  # a file's values stay in the file
    assert table.set("CUT_BAND_M", 0.12)[0]
    assert table.changed() == {"RATE_KP": 10.0, "CUT_BAND_M": 0.12}
    d = table.decls["CUT_BAND_M"]
    assert d.value == 0.12 and d.source == "set" and "water_depth_m" not in table.decls
    assert table.names[table.index("CUT_BAND_M")] == "CUT_BAND_M" and len(table) == len(
        table.decls)
