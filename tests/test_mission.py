"""The mission model, its files, and the commander's handling of missions (pure, no sockets)."""

import math

import pytest

import missions
from autopilot.commander import Commander
from autopilot.loop import load_values
from autopilot.modes.nav import VehicleState
from hauv import mission as m
from hauv import missionfile as mf

V = load_values()
SITE = m.site_from_values(V)


def test_the_shipped_demo_mission_loads_with_depths_and_positions():
    mis = mf.load(missions.path("naviator"), SITE)
    cmds = [it.command for it in mis.items]
    assert cmds == [m.NAV_TAKEOFF, m.NAV_WAYPOINT, m.NAV_WAYPOINT, m.NAV_LOITER_TIME,
                    m.NAV_WAYPOINT, m.NAV_WAYPOINT, m.NAV_RETURN_TO_LAUNCH]
    n, e, h = m.local_target(mis.items[2], SITE)
    assert abs(n - 4.0) < 1e-6 and abs(e) < 1e-6 and h == -1.35  # a depth
    assert all(math.isnan(x) for x in m.local_target(mis.items[3], SITE))  # loiter here


def test_yaml_errors_name_the_line_and_the_problem(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("mission:\n  - takeoff: {alt: 1}\n\n  - waypoint: {north: 3, alt: nope}\n")
    with pytest.raises(mf.MissionFileError, match=r"bad.yaml:4: item 1: alt must be a number"):
        mf.load(f, SITE)
    f.write_text("mission:\n  - takeoff: {alt: 1}\n  - flip: {}\n")
    with pytest.raises(mf.MissionFileError, match=r":3: item 1: unknown item 'flip'"):
        mf.load(f, SITE)
    f.write_text("mission:\n  - waypoint: {north: 5, alt: -2.8}\n")  # 0.2 m off the floor
    with pytest.raises(mf.MissionFileError, match=r"item 0: .*depth 2.80 m is below the 2.70"):
        mf.load(f, SITE)
    f.write_text("mission:\n  - waypoint: {north: 1, alt: -1}\n")
    with pytest.raises(mf.MissionFileError, match="item 0: .*over the launch pad"):
        mf.load(f, SITE)
    f.write_text("mission:\n  - waypoint: {north: 5, alt: 1, yaw: .inf}\n")
    with pytest.raises(mf.MissionFileError, match="yaw must be finite"):
        mf.load(f, SITE)
    f.write_text("mission:\n  - waypoint: {north: 5, alt: 1}\n  - speed: {m_s: 1}\n"
                 "  - jump: {to: 1, repeat: -1}\n")
    with pytest.raises(mf.MissionFileError, match="item 2: DO_JUMP back to 1 loops over no"):
        mf.load(f, SITE)
    f.write_text("mission:\n  - jump: {to: 7}\n")
    with pytest.raises(mf.MissionFileError, match="item 0: DO_JUMP to item 7"):
        mf.load(f, SITE)


def test_wpl_round_trip_and_unsupported_command_named(tmp_path):
    mis = mf.load(missions.path("naviator"), SITE)
    text = mf.format_wpl(mis.items, SITE)
    f = tmp_path / "m.waypoints"
    f.write_text(text)
    again = mf.load(f, SITE)
    assert len(again) == len(mis)
    for a, b in zip(again.items, mis.items, strict=True):
        assert a.command == b.command and a.frame == b.frame
        assert abs(a.lat_deg - b.lat_deg) < 1e-8 and abs(a.alt_m - b.alt_m) < 1e-3
    jumpy = m.validate([*mis.items, m.MissionItem(m.DO_JUMP, m.FRAME_MISSION, 1.0, 2.0)], SITE)
    wpl = mf.format_wpl(jumpy.items, SITE)
    assert wpl.splitlines()[-1].split("\t")[4] == "2"  # WPL counts home as item 0
    f.write_text(wpl)
    assert mf.load(f, SITE).items[-1].param1 == 1.0  # and back
    bad = text.replace("\t16\t", "\t31000\t", 2)  # one item becomes an unknown command
    f.write_text(bad)
    with pytest.raises(mf.MissionFileError, match=r"item \d: command 31000 is not supported"):
        mf.load(f, SITE)


def wpl(*rows: str) -> str:
    home = f"0\t1\t0\t16\t0\t0\t0\t0\t{SITE.home_lat_deg:.8f}\t{SITE.home_lon_deg:.8f}\t" \
           f"{SITE.surface_alt_amsl_m:.3f}\t1"
    return "\n".join(["QGC WPL 110", home, *rows]) + "\n"


def test_a_wpl_file_goes_up_as_written_and_the_vehicle_reads_it_once(tmp_path):
    la, lo = m.from_local(5.0, 0.0, SITE)
    f = tmp_path / "m.waypoints"
    f.write_text(wpl("1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t1.2\t1",
                     f"2\t0\t3\t16\t0\t0\t0\t0\t{la:.8f}\t{lo:.8f}\t1.0\t1",
                     f"3\t0\t3\t16\t0\t0\t0\t90\t{la:.8f}\t{lo:.8f}\t-0.8\t1",
                     "4\t0\t2\t177\t2\t1\t0\t0\t0\t0\t0\t1",
                     "5\t0\t2\t20\t0\t0\t0\t0\t0\t0\t0\t1"))
    wire = mf.read_wire(f, SITE)
    assert wire.seq0_current and len(wire.items) == 6 and wire.lines == (2, 3, 4, 5, 6, 7)
    assert wire.items[0].command == m.NAV_WAYPOINT and wire.items[0].frame == m.FRAME_GLOBAL
    assert wire.items[2].param4 == 0.0  # as written, not NaN
    assert wire.items[4].param1 == 2.0  # the DO_JUMP's target as the file numbers it
    flown, slot = wire.flown()
    assert slot and [it.command for it in flown] == [22, 16, 16, 177, 20]
    assert flown[3].param1 == 1.0  # the vehicle counts from its first flown item
    mis = mf.load(f, SITE)
    assert mis.home_slot and mis.items == tuple(flown)
    # param4: NaN and 0 keep the heading, whoever sent them; north is 360
    assert [m.heading_deg(it) for it in flown[1:3]] == [None, 90.0]
    assert m.heading_deg(m.MissionItem(m.NAV_WAYPOINT)) is None  # NaN
    y = tmp_path / "m.yaml"
    y.write_text("mission:\n  - waypoint: {north: 5, alt: 1, yaw: 0}\n"
                 "  - waypoint: {north: 5, alt: 1}\n")
    north, none = mf.parse_yaml(y.read_text(), SITE)
    assert m.heading_deg(north) == 360.0 and m.heading_deg(none) is None
    assert "yaw: 0}" in mf.format_yaml([north, none], SITE).splitlines()[1]
    assert "yaw" not in mf.format_yaml([north, none], SITE).splitlines()[2]


def test_wpl_refusals_name_the_files_line_and_its_own_item_number(tmp_path):
    la, lo = m.from_local(5.0, 0.0, SITE)
    f = tmp_path / "m.waypoints"
    f.write_text(wpl("1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t1.2\t1",
                     f"2\t0\t3\t16\t0\t0\t0\t0\t{la:.8f}\t{lo:.8f}\t-2.9\t1"))
    with pytest.raises(mf.MissionFileError, match=r"m.waypoints:4: item 2: .*depth 2.90 m"):
        mf.load(f, SITE)
    f.write_text(wpl("1\t0\t2\t177\t0\t1\t0\t0\t0\t0\t0\t1"))
    with pytest.raises(mf.MissionFileError, match=r"m.waypoints:3: item 1: DO_JUMP to the home"):
        mf.load(f, SITE)
    f.write_text("QGC WPL 110\n1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t1.2\t1\n")
    with pytest.raises(mf.MissionFileError, match=r":2: sequence number 1, expected 0 \(a WPL"):
        mf.read_wire(f, SITE)


def state(t=10.0, n=5.0, e=5.0, h=1.0) -> VehicleState:
    return VehicleState(t, (n, e), (0.0, 0.0), h, 0.0, 0.0, 0.0, True, 5.0)


def test_commander_refusals_give_reasons_and_change_nothing():
    c = Commander(V)
    st = state()
    c.update(st, ready=False)
    r = c.arm(st)
    assert not r.ok and "estimator" in r.reason and not c.armed
    c.update(st, ready=True)
    assert c.arm(st).ok
    r = c.set_mode("CRUISE", st)  # a water mode in the air
    assert not r.ok and "in the air" in r.reason and c.mode.name == "GUIDED"
    r = c.set_mode("DIVE", state(n=0.2, e=0.0))  # over the pad
    assert not r.ok and "pad" in r.reason
    assert not c.set_mode("AUTO", st).ok  # no mission
    assert not c.set_mode("FLIP", st).ok
    under = state(h=-1.0)
    assert not c.set_mode("STABILIZE", under).ok and c.set_mode("DEPTH_HOLD", under).ok
    assert not c.takeoff(float("nan"), st).ok
    assert c.set_mode("GUIDED", under).ok
    r = c.takeoff(1.5, under)  # from the pool floor: not a takeoff (it flew a fence RTL)
    assert not r.ok and r.reason.startswith("Takeoff: under water (1.00 m deep)")


def test_a_mission_can_not_be_replaced_while_auto_flies_it():
    c = Commander(V)
    st = state()
    c.update(st, ready=True)
    first = mf.load(missions.path("naviator"), SITE)
    assert c.set_mission(first).ok and c.start_mission(st).ok
    c.update(st, ready=True)  # AUTO takes off: flying
    other = m.validate([m.MissionItem(m.NAV_LAND, m.FRAME_MISSION)], SITE)
    assert not c.set_mission(other).ok and c.mission is first


def test_mission_runner_jumps_and_finishes():
    from autopilot.modes.auto import MissionRunner
    from autopilot.modes.leg import LegParams
    items = [m.MissionItem(m.NAV_DELAY, m.FRAME_MISSION, 1.0, -1.0),
             m.MissionItem(m.DO_JUMP, m.FRAME_MISSION, 0.0, 2.0),
             m.MissionItem(m.DO_CHANGE_SPEED, m.FRAME_MISSION, 1.0, 0.5)]
    run = MissionRunner(m.validate(items, SITE), SITE, V, lambda: LegParams.from_values(V))
    t = 0.0
    while not run.finished and t < 20.0:
        run.update(state(t=t))
        t += 0.1
    assert run.finished and run.reached.count(0) == 3  # the delay, then jumped back twice
    assert run._speed == 0.5 and 2.9 < t < 3.8


def test_a_missed_pad_is_retried_then_held():
    from autopilot.modes.land import Lander
    said = []
    lander = Lander(V, 5.0, 5.0, said.append)  # where state() puts the vehicle
    assert lander.update(state(h=0.5)).land  # descending
    assert lander.update(state(t=10.0, h=0.15)).land  # a moment low: the height's noise
    assert lander.update(state(t=10.05, h=0.25)).land
    assert lander.update(state(t=11.0 - V["LAND_MISS_S"], h=0.15)).land
    nav = lander.update(state(t=11.0, h=0.15))  # hull at the water: no deck under the feet
    assert not nav.land and nav.height_m == V["LAND_RETRY_ALT_M"] and "missed" in said[-1]
    assert not lander.update(state(t=12.0, h=1.0)).land  # waits LAND_RETRY_S
    assert lander.update(state(t=11.0 + V["LAND_RETRY_S"] + 0.1, h=1.0)).land  # again
    for k in range(V["LAND_RETRIES"]):
        lander.update(state(t=30.0 + 10 * k, h=0.1))
        lander.update(state(t=30.5 + 10 * k, h=0.1))
        lander.update(state(t=40.0 + 10 * k, h=1.0))
    assert lander.phase == "hold" and "holding" in said[-1]
    assert not lander.update(state(t=99.0, h=1.0)).land


def test_a_return_item_lands_at_home_as_it_is_when_the_item_begins():
    from autopilot.modes.auto import MissionRunner
    from autopilot.modes.leg import LegParams
    items = [m.MissionItem(m.NAV_RETURN_TO_LAUNCH, m.FRAME_MISSION)]
    home = [(0.0, 0.0)]
    run = MissionRunner(m.validate(items, SITE), SITE, V, lambda: LegParams.from_values(V),
                        home_ne_m=lambda: home[0])
    home[0] = (4.0, -2.0)  # moved (DO_SET_HOME) after the runner was made
    run.update(state())
    assert run._leg is not None and run._leg.target[:2] == (4.0, -2.0)
